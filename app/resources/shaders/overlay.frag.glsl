VARYING vec2 v_uv;
uniform sampler2D u_texture;
void main() {
    FRAG_COLOUR = TEXTURE(u_texture, v_uv);
}
