// schlick (SPEC §6): Phong's per-pixel normal with Schlick's rational specular
// x / (n - n x + x) in place of x^n, x = clamp(N.H, 0, 1).
smooth VARYING vec3 v_normal;  // n W
#ifdef SPECULAR
// both stages: the shared lighting functions that call it exist in both
float method_specular(float x) { return x / (u_shininess - u_shininess * x + x); }
#endif
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_normal = in_normal * W; }
#elif defined FRAGMENT_SHADER
vec3 method_normal(vec3 b, vec3 p, float inv_w) { return normalize(v_normal); }
vec3 method_shade(vec3 b, vec3 p, float inv_w) { return shade_normal(normalize(v_normal), p); }
#endif
