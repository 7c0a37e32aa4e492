VARYING float v_alpha;
void main() {
    FRAG_COLOUR = vec4(0.0, 0.0, 0.0, v_alpha * v_alpha / 0.42);
}
