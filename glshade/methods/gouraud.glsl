// gouraud: lit at the vertices with the vertex normals, the colour interpolated (SPEC §3).
smooth VARYING vec3 v_color;
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_color = shade_normal(in_normal, position) * W; }
#elif defined FRAGMENT_SHADER
vec3 method_shade(vec3 b, vec3 p, float inv_w) { return v_color * inv_w; }
#endif
