// flat: one normal per triangle, lit at the centroid (SPEC §3). Per-triangle data
// (tri 0..2) the unit face normal, (tri 3..5) the centroid.
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) {}
#elif defined FRAGMENT_SHADER
vec3 method_normal(vec3 b, vec3 p, float inv_w) { return tri_vec3(0); }
vec3 method_shade(vec3 b, vec3 p, float inv_w) { return shade_normal(tri_vec3(0), tri_vec3(3)); }
#endif
