// The floor: a polar fill fading from the floor colour into the background,
// world-fixed grid lines (0.5 m, major every 2 m, coloured axes) fading with
// distance, and a soft blob shadow under the dancer. All colour work is per
// vertex: per-pixel maths over the floor's large area is what llvmpipe pays for.
ATTR vec4 a_pos;          // unit polar floor: xyz, radius fraction in w
uniform mat4 u_mvp;
uniform vec2 u_centre;
uniform float u_extent;
uniform vec3 u_background;
uniform vec3 u_floor;
VARYING vec3 v_colour;
void main() {
    vec3 p = vec3(a_pos.x * u_extent + u_centre.x, 0.0, a_pos.z * u_extent + u_centre.y);
    gl_Position = u_mvp * vec4(p, 1.0);
    v_colour = mix(u_floor, u_background, smoothstep(0.3, 1.0, a_pos.w));
}
