// The per-pixel material colour Cm (MATERIAL_COLOR, compiled in only for a mesh that has
// vertex colours or a base-colour texture): the material's u_color times the interpolated
// vertex colour (VERTEX_COLOR) times the base-colour texture (BASE_TEXTURE) sampled at the
// interpolated texture coordinates, bilinear, clamped to the edge, no mipmaps.
// Both are interpolated with the barycentrics' own weights and divided by the same sum as
// b (see main in shade.glsl), so they are the b-weighted means of the corner values, in
// perspective and in screen mode alike. Lighting computed in the vertex stage (gouraud)
// sees Cm = 1 and takes the pixel's Cm in its fragment stage.
#ifdef MATERIAL_COLOR
#if defined VERTEX_SHADER
#ifdef VERTEX_COLOR
in vec3 in_color;
smooth out vec3 v_vertex_color;
#endif
#ifdef BASE_TEXTURE
in vec2 in_uv;
smooth out vec2 v_uv;
#endif
void material_vertex(float W) {
#ifdef VERTEX_COLOR
    v_vertex_color = in_color * W;
#endif
#ifdef BASE_TEXTURE
    v_uv = in_uv * W;
#endif
}
vec3 material_color() { return vec3(1.0); }
#elif defined FRAGMENT_SHADER
#ifdef VERTEX_COLOR
smooth in vec3 v_vertex_color;
#endif
#ifdef BASE_TEXTURE
smooth in vec2 v_uv;
uniform sampler2D u_base_color;
#endif
vec3 g_material_color;
vec3 material_color() { return g_material_color; }
// bary_sum: the interpolated barycentrics' sum (b = v_bary.xyz / bary_sum)
void material_fragment(float bary_sum) {
    vec3 c = u_color;
#ifdef VERTEX_COLOR
    c *= v_vertex_color / bary_sum;
#endif
#ifdef BASE_TEXTURE
    c *= texture(u_base_color, v_uv / bary_sum).rgb;
#endif
    g_material_color = c;
}
#endif
#endif
