// Overlays (the label): a textured quad in normalised device coordinates,
// premultiplied alpha.
ATTR vec4 a_pos;          // x, y in NDC, u, v
VARYING vec2 v_uv;
void main() {
    gl_Position = vec4(a_pos.xy, 0.0, 1.0);
    v_uv = a_pos.zw;
}
