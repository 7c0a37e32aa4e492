VARYING vec3 v_colour;
void main() {
    FRAG_COLOUR = vec4(v_colour, 1.0);
}
