ATTR vec4 a_pos;          // unit disc: xyz, centre weight in w
uniform mat4 u_mvp;
uniform vec3 u_shadow;    // x, z, radius
VARYING float v_alpha;
void main() {
    vec3 p = vec3(a_pos.x * u_shadow.z + u_shadow.x, 0.0, a_pos.z * u_shadow.z + u_shadow.y);
    gl_Position = u_mvp * vec4(p, 1.0);
    v_alpha = 0.42 * a_pos.w;
}
