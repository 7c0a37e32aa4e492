// Lights are fixed to the camera (key from upper left, fill from the right),
// so the figure reads well from any orbit; the ambient term is a sky/ground
// hemisphere around world up.
VARYING vec3 v_normal;
VARYING vec3 v_colour;
VARYING vec3 v_view_pos;
uniform vec3 u_up_view;
uniform vec3 u_tint;
void main() {
    vec3 n = normalize(v_normal);
    vec3 e = normalize(-v_view_pos);
    if (dot(n, e) < 0.0) n = -n;
    vec3 key = normalize(vec3(-0.45, 0.75, 0.55));
    vec3 fill = normalize(vec3(0.7, 0.15, 0.45));
    float diffuse = 0.72 * max(dot(n, key), 0.0) + 0.22 * max(dot(n, fill), 0.0);
    float hemi = mix(0.20, 0.42, 0.5 + 0.5 * dot(n, u_up_view));
    float spec = 0.28 * pow(max(dot(n, normalize(key + e)), 0.0), 28.0);
    float rim = 0.18 * pow(1.0 - max(dot(n, e), 0.0), 3.0);
    vec3 c = v_colour * (hemi + diffuse) + vec3(spec + rim);
    FRAG_COLOUR = vec4(c * u_tint, 1.0);
}
