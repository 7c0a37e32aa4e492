ATTR vec3 a_pos;
ATTR vec3 a_normal;
ATTR vec3 a_colour;
uniform mat4 u_mvp;
uniform mat4 u_view;
VARYING vec3 v_normal;
VARYING vec3 v_colour;
VARYING vec3 v_view_pos;
void main() {
    gl_Position = u_mvp * vec4(a_pos, 1.0);
    v_normal = mat3(u_view) * a_normal;
    v_view_pos = (u_view * vec4(a_pos, 1.0)).xyz;
    v_colour = a_colour;
}
