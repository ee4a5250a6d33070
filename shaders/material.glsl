// The per-pixel material colour Cm (MATERIAL_COLOR, compiled in only for a mesh that has
// vertex colours or a base-colour texture): the material's u_color times the interpolated
// vertex colour (VERTEX_COLOR) times the base-colour texture (BASE_TEXTURE) sampled at the
// interpolated texture coordinates with the file's sampler (glshade/meshes/texture.py):
// REPEAT and CLAMP_TO_EDGE are the GL sampler's own wrap modes; MIRRORED_REPEAT (which
// moderngl does not expose) folds the coordinate here, u -> 1 - |mod(u, 2) - 1|, sampled
// clamped, with the unfolded coordinate's derivatives so the mip level is the same.
// ALPHA_MASK (glTF alphaMode MASK, compiled in only for such materials): a pixel whose
// alpha (u_alpha, the factor's, times the texture's) is below u_alpha_cutoff is discarded.
// Both are interpolated with the barycentrics' own weights and divided by the same sum as
// b (see main in shade.glsl), so they are the b-weighted means of the corner values, in
// perspective and in screen mode alike. Lighting computed in the vertex stage (gouraud)
// sees Cm = 1 and takes the pixel's Cm in its fragment stage.
#if defined(EMISSIVE) && defined(FRAGMENT_SHADER)
// glTF emissiveFactor (EMISSIVE, compiled in only where it is not black): added to the
// method's intensity, I = emissive + Cm ka + sum ..., times the emissive texture where
// the mesh has a base-colour texture (BASE_TEXTURE; a 1x1 white one stands in for a
// mesh without an emissive texture), sampled at the same coordinates with its own
// sampler.
uniform vec3 u_emissive;
#ifdef BASE_TEXTURE
uniform sampler2D u_emissive_map;
uniform vec2 u_emissive_mirror;  // as u_tex_mirror, for the emissive texture's sampler
vec3 g_emissive;
vec3 material_emissive() { return g_emissive; }
#else
vec3 material_emissive() { return u_emissive; }
#endif
#endif
#if defined(ALPHA_BLEND) && defined(FRAGMENT_SHADER)
// glTF alphaMode BLEND (ALPHA_BLEND, compiled in only for such materials): the colour
// output's alpha is u_alpha (the factor's) times the base-colour texture's; the renderer
// blends it over what is drawn (glshade/gpu/bind.py, draw_order).
uniform float u_alpha;
float g_texture_alpha = 1.0;
float material_alpha() { return u_alpha * g_texture_alpha; }
#endif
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
uniform vec2 u_tex_mirror;  // 1 on an axis whose wrap mode is MIRRORED_REPEAT, else 0
#endif
#ifdef ALPHA_MASK
#ifndef ALPHA_BLEND
uniform float u_alpha;
#endif
uniform float u_alpha_cutoff;
#endif
vec3 g_material_color;
vec3 material_color() { return g_material_color; }
#ifdef BASE_TEXTURE
vec4 base_color_sample(vec2 uv) {
    vec2 folded = mix(uv, 1.0 - abs(mod(uv, 2.0) - 1.0), u_tex_mirror);
    return textureGrad(u_base_color, folded, dFdx(uv), dFdy(uv));
}
#endif
// bary_sum: the interpolated barycentrics' sum (b = v_bary.xyz / bary_sum)
void material_fragment(float bary_sum) {
    vec3 c = u_color;
#ifdef VERTEX_COLOR
    c *= v_vertex_color / bary_sum;
#endif
#ifdef BASE_TEXTURE
    vec2 uv = v_uv / bary_sum;
    vec4 t = base_color_sample(uv);
    c *= t.rgb;
#ifdef EMISSIVE
    vec2 folded = mix(uv, 1.0 - abs(mod(uv, 2.0) - 1.0), u_emissive_mirror);
    g_emissive = u_emissive * textureGrad(u_emissive_map, folded, dFdx(uv), dFdy(uv)).rgb;
#endif
#ifdef ALPHA_MASK
    if (u_alpha * t.a < u_alpha_cutoff) discard;
#endif
#ifdef ALPHA_BLEND
    g_texture_alpha = t.a;
#endif
#endif
    g_material_color = c;
}
#endif
#endif
