// schlick (SPEC §6): Phong's per-pixel normal with Schlick's rational specular
// x / (n - n x + x) in place of x^n, x = clamp(N.H, 0, 1).
#ifdef SPECULAR
// both stages: the shared lighting functions that call it exist in both
float method_specular(float x) { return x / (u_shininess - u_shininess * x + x); }
#endif
#include "phong_normal.glsl"
