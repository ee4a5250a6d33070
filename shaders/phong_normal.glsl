// Phong's normal interpolation (SPEC §3) for a method that shades the interpolated,
// renormalized vertex normal: its GLSL file includes this one (phong and schlick do). In
// screen mode v_normal carries n W; the normalization removes the W.
smooth VARYING vec3 v_normal;
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_normal = in_normal * W; }
#elif defined FRAGMENT_SHADER
vec3 method_normal(vec3 b, vec3 p, float inv_w) { return normalize(v_normal); }
vec3 method_shade(vec3 b, vec3 p, float inv_w) { return shade_normal(normalize(v_normal), p); }
#endif
