ATTR vec4 a_pos;          // xyz around the origin, kind in w (see floor_lines)
uniform mat4 u_mvp;
uniform vec2 u_offset;    // grid shift, a multiple of the major spacing
uniform vec2 u_centre;
uniform float u_extent;
uniform vec3 u_background;
VARYING vec3 v_colour;
void main() {
    vec3 p = vec3(a_pos.x + u_offset.x, 0.0, a_pos.z + u_offset.y);
    gl_Position = u_mvp * vec4(p, 1.0);
    bool along_z = a_pos.w > 9.5;
    float kind = along_z ? a_pos.w - 10.0 : a_pos.w;
    vec3 c = kind > 0.5 ? vec3(0.44, 0.46, 0.54) : vec3(0.31, 0.33, 0.39);
    if (abs(along_z ? p.x : p.z) < 1e-3)
        c = along_z ? vec3(0.36, 0.47, 0.78) : vec3(0.74, 0.37, 0.37);
    float fade = 1.0 - smoothstep(0.3 * u_extent, 0.95 * u_extent, length(p.xz - u_centre));
    v_colour = mix(u_background, c, fade);
}
