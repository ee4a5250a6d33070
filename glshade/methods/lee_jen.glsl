// lee-jen: Equation 1 applied to the six keypoint normals, renormalized (SPEC §3).
// Per-triangle data: the six control vectors C200, C020, C002, C011, C101, C110 (tri 0..17).
// pn-triangles uses this file too: its six coefficients are the vertex normals and the
// PN edge normals (glshade/methods/pn_triangles.py), the quadratic and normalize the same.
//   LEEJEN_UNNORMALIZED  without the final normalization (for tests)
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) {}
#elif defined FRAGMENT_SHADER
vec3 method_normal(vec3 b, vec3 p, float inv_w) {
    vec3 sq, mix;
    biquad_basis(b, sq, mix);
    vec3 N = tri_vec3(0) * sq.x + tri_vec3(3) * sq.y + tri_vec3(6) * sq.z
           + tri_vec3(9) * mix.x + tri_vec3(12) * mix.y + tri_vec3(15) * mix.z;
#ifndef LEEJEN_UNNORMALIZED
    N = safe_normalize(N);
#endif
    return N;
}
vec3 method_shade(vec3 b, vec3 p, float inv_w) { return shade_normal(method_normal(b, p, inv_w), p); }
#endif
