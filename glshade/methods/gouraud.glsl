// gouraud: lit at the vertices with the vertex normals, the colour interpolated (SPEC §3).
// With a per-pixel material colour (MATERIAL_COLOR) the vertices carry the diffuse sum with
// Cm = 1 and the specular sum apart, and the pixel's Cm multiplies the first.
#ifdef MATERIAL_COLOR
smooth VARYING vec3 v_diffuse;
#ifdef SPECULAR
smooth VARYING vec3 v_specular;
#endif
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) {
    v_diffuse = shade_diffuse(in_normal, position) * W;
#ifdef SPECULAR
    v_specular = shade_specular(in_normal, position) * W;
#endif
}
#elif defined FRAGMENT_SHADER
// A pixel centre that the rasterizer's vertex snapping (1/256 px on llvmpipe) leaves just
// outside its triangle extrapolates the interpolated colour; it is kept at or above the
// ambient term Cm ka that every vertex carries (the lighting model's lower bound).
vec3 method_shade(vec3 b, vec3 p, float inv_w) {
    vec3 I = material_color() * max(v_diffuse * inv_w, vec3(u_ambient));
#ifdef SPECULAR
    I += max(v_specular * inv_w, vec3(0.0));
#endif
    return I;
}
#endif
#else
smooth VARYING vec3 v_color;
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_color = shade_normal(in_normal, position) * W; }
#elif defined FRAGMENT_SHADER
// A pixel centre that the rasterizer's vertex snapping (1/256 px on llvmpipe) leaves just
// outside its triangle extrapolates the interpolated colour; it is kept at or above the
// ambient term Cm ka that every vertex carries (the lighting model's lower bound).
vec3 method_shade(vec3 b, vec3 p, float inv_w) {
    return max(v_color * inv_w, material_color() * u_ambient);
}
#endif
#endif
