#version 330 core
// glshade's one shading program. Variant defines (inserted after #version by
// glshade/preprocess.py) choose the method and the effects compiled in:
//   METHOD_FLAT | METHOD_GOURAUD | METHOD_PHONG | METHOD_LEEJEN | METHOD_WALIA | METHOD_REFERENCE
//   N_DIR, N_POINT     number of directional / point lights
//   SPECULAR           any specular term at all (ks > 0)
//   FINITE_VIEWER      perspective camera: V = normalize(eye - p)
//   SCREEN_BARY        screen-space barycentrics (the paper's screen-space areas)
//   SPECULAR_LUT       x^n from a 1D table instead of pow
//   HIGHLIGHT_CULL, DIFFUSE_CULL   per-triangle culling flags (walia-singh)
//   TRI_VEC4S          per-triangle data size in vec4 (flat attributes)
//   TRI_TEXTURE        per-triangle data in a texture (the attributes are too few) ...
//   TRI_VERTEX_FETCH   ... fetched per vertex and passed flat (it fits the varyings);
//                      without it, fetched per pixel at gl_PrimitiveID
//   WALIA_STRIDE       per-light floats of walia-singh data (6 matte, 12 with specular)
//   LEEJEN_UNNORMALIZED  lee-jen without the final normalization (for tests)
//   REF_SPHERE | REF_TORUS | REF_WAVE   the analytic surface of the reference method

#if defined(METHOD_PHONG) || defined(METHOD_LEEJEN) || defined(METHOD_REFERENCE)
#define NORMAL_PER_PIXEL
#endif
#if defined(METHOD_FLAT) || defined(METHOD_GOURAUD) || defined(NORMAL_PER_PIXEL)
#define SHADE_NORMAL
#if defined(SPECULAR)
#define NEEDS_EYE
#endif
#endif
#if defined(NORMAL_PER_PIXEL) && (N_POINT > 0 || (defined(SPECULAR) && defined(FINITE_VIEWER)))
#define NEEDS_POSITION
#endif
#if defined(METHOD_REFERENCE)
#define NEEDS_POSITION
#endif
#if defined(HIGHLIGHT_CULL) || defined(DIFFUSE_CULL)
#define USE_FLAGS
#endif
#ifndef TRI_VEC4S
#define TRI_VEC4S 0
#endif
// Screen-space (SCREEN_BARY) interpolation is done as smooth(a w) / smooth(w) rather than
// GLSL noperspective: perspective-correct interpolation is unchanged by clipping, so this
// gives the screen-linear value over the *original* triangle even where the frustum clips
// it (noperspective values at clip-generated vertices are not, and Mesa llvmpipe 22.3
// returns NaN for a shader whose only varyings are noperspective on clipped triangles).
#ifdef SCREEN_BARY
#define SCREEN_W(w) (w)
#define BARY_T vec4
#else
#define SCREEN_W(w) 1.0
#define BARY_T vec3
#endif

#include "lighting.glsl"
#include "biquad.glsl"

#if defined VERTEX_SHADER

uniform mat4 u_mvp;
in vec3 in_position;
smooth out BARY_T v_bary;  // b * W and (screen) W = clip w
#if defined(METHOD_PHONG) || defined(METHOD_GOURAUD)
in vec3 in_normal;
#endif
#ifdef METHOD_PHONG
smooth out vec3 v_normal;
#endif
#ifdef METHOD_GOURAUD
smooth out vec3 v_color;
#endif
#ifdef NEEDS_POSITION
smooth out vec3 v_position;
#endif
#if TRI_VEC4S > 0 && !defined(TRI_TEXTURE)
in vec4 in_tri[TRI_VEC4S];
#endif
#if defined(USE_FLAGS) && !defined(TRI_TEXTURE)
in uint in_flags;
#endif
#if defined(TRI_TEXTURE) && defined(TRI_VERTEX_FETCH)
// texel i of a 2D texture used as a buffer of TRI_TEX_WIDTH texels per row
#define TEXEL(i) ivec2((i) % TRI_TEX_WIDTH, (i) / TRI_TEX_WIDTH)
#if TRI_VEC4S > 0
uniform sampler2D u_tri;
#endif
#ifdef USE_FLAGS
uniform usampler2D u_flags;
#endif
#endif
#if !defined(TRI_TEXTURE) || defined(TRI_VERTEX_FETCH)
#if TRI_VEC4S > 0
flat out vec4 v_tri[TRI_VEC4S];
#endif
#ifdef USE_FLAGS
flat out uint v_flags;
#endif
#endif

void main() {
    gl_Position = u_mvp * vec4(in_position, 1.0);
    // a non-indexed triangle list: the corner of this vertex is gl_VertexID % 3
    vec3 in_bary = vec3(equal(ivec3(gl_VertexID % 3), ivec3(0, 1, 2)));
    float W = SCREEN_W(gl_Position.w);
#ifdef SCREEN_BARY
    v_bary = vec4(in_bary, 1.0) * W;
#else
    v_bary = in_bary;
#endif
#ifdef METHOD_PHONG
    v_normal = in_normal * W;
#endif
#ifdef METHOD_GOURAUD
    v_color = shade_normal(in_normal, in_position) * W;
#endif
#ifdef NEEDS_POSITION
    v_position = in_position * W;
#endif
#if defined(TRI_TEXTURE) && defined(TRI_VERTEX_FETCH)
    int tri = gl_VertexID / 3;  // a non-indexed triangle list: three vertices a triangle
#if TRI_VEC4S > 0
    for (int k = 0; k < TRI_VEC4S; ++k) v_tri[k] = texelFetch(u_tri, TEXEL(tri * TRI_VEC4S + k), 0);
#endif
#ifdef USE_FLAGS
    v_flags = texelFetch(u_flags, TEXEL(tri), 0).r;
#endif
#elif !defined(TRI_TEXTURE)
#if TRI_VEC4S > 0
    for (int k = 0; k < TRI_VEC4S; ++k) v_tri[k] = in_tri[k];
#endif
#ifdef USE_FLAGS
    v_flags = in_flags;
#endif
#endif
}

#elif defined FRAGMENT_SHADER

smooth in BARY_T v_bary;
#ifdef METHOD_PHONG
smooth in vec3 v_normal;
#endif
#ifdef METHOD_GOURAUD
smooth in vec3 v_color;
#endif
#ifdef NEEDS_POSITION
smooth in vec3 v_position;
#endif
#ifdef OUTPUT_FLAGS
out uvec2 f_flags;  // (culling flags, 1) per pixel, for --explain
#else
out vec4 f_color;
#endif

#if TRI_VEC4S > 0
#if defined(TRI_TEXTURE) && !defined(TRI_VERTEX_FETCH)
// Per-triangle data that outgrew the attribute limits and the varyings: TRI_VEC4S texels
// per triangle in a 2D RGBA32F texture of width TRI_TEX_WIDTH, addressed by gl_PrimitiveID.
uniform sampler2D u_tri;
vec4 tri_vec4(int k) {
    int i = gl_PrimitiveID * TRI_VEC4S + k;
    return texelFetch(u_tri, ivec2(i % TRI_TEX_WIDTH, i / TRI_TEX_WIDTH), 0);
}
#else
flat in vec4 v_tri[TRI_VEC4S];
vec4 tri_vec4(int k) { return v_tri[k]; }
#endif
float tri_float(int k) { return tri_vec4(k >> 2)[k & 3]; }
vec3 tri_vec3(int k) { return vec3(tri_float(k), tri_float(k + 1), tri_float(k + 2)); }
#endif

#ifdef USE_FLAGS
#if defined(TRI_TEXTURE) && !defined(TRI_VERTEX_FETCH)
uniform usampler2D u_flags;
uint tri_flags() {
    int i = gl_PrimitiveID;
    return texelFetch(u_flags, ivec2(i % TRI_TEX_WIDTH, i / TRI_TEX_WIDTH), 0).r;
}
#else
flat in uint v_flags;
uint tri_flags() { return v_flags; }
#endif
#endif

#ifdef METHOD_REFERENCE
uniform vec3 u_offset;  // the setup's recentring: world = position + offset
uniform vec4 u_ref;     // sphere: centre, radius; torus: centre, major; wave: a, k
uniform vec4 u_ref2;    // torus: axis, minor
vec3 exact_normal(vec3 p) {
    vec3 q = p + u_offset;
#if defined(REF_SPHERE)
    return safe_normalize(q - u_ref.xyz);
#elif defined(REF_TORUS)
    vec3 r = q - u_ref.xyz;
    vec3 axis = u_ref2.xyz;
    vec3 core = safe_normalize(r - dot(r, axis) * axis) * u_ref.w;
    return safe_normalize(r - core);
#elif defined(REF_WAVE)
    float a = u_ref.x, k = u_ref.y;
    vec2 g = a * k * vec2(cos(k * q.x) * sin(k * q.y), sin(k * q.x) * cos(k * q.y));
    return normalize(vec3(-g, 1.0));
#else
#error "METHOD_REFERENCE needs REF_SPHERE, REF_TORUS or REF_WAVE"
#endif
}
#endif

#ifdef METHOD_WALIA
#ifndef WALIA_STRIDE
#error "METHOD_WALIA needs WALIA_STRIDE"
#endif
// Bi-quadratic interpolation of intensity: B_d and B_s from per-triangle control values.
// One light's term. It is called once per light with a constant i (below), so that the
// compiler inlines it with constant indices: a loop over the lights stays rolled in Mesa
// beyond a few iterations (or with `continue`), and its per-triangle inputs are then
// addressed indirectly per pixel (2x to 5x slower on llvmpipe).
#if N_LIGHTS > 0
void walia_light(const int i, uint flags, vec3 sq, vec3 mix, inout vec3 I) {
    int base = i * WALIA_STRIDE;
#ifdef DIFFUSE_CULL
    if (((flags >> uint(2 * i)) & 1u) != 0u) return;  // all diffuse Bernstein points <= 0
#endif
    float d = clamp(biquad(tri_vec3(base), tri_vec3(base + 3), sq, mix), 0.0, 1.0);
    vec3 c = u_diffuse * d * u_color;
#ifdef SPECULAR
#ifdef HIGHLIGHT_CULL
    bool culled = ((flags >> uint(2 * i + 1)) & 1u) != 0u;
#else
    const bool culled = false;
#endif
    if (d > 0.0 && !culled) {
        float s = clamp(biquad(tri_vec3(base + 6), tri_vec3(base + 9), sq, mix), 0.0, 1.0);
        c += u_specular * spec_pow(s) * u_specular_color;
    }
#endif
    I += u_light_radiance[i] * c;
}
#endif

vec3 shade_walia(vec3 b) {
    vec3 sq, mix;
    biquad_basis(b, sq, mix);
    vec3 I = u_color * u_ambient;
#ifdef USE_FLAGS
    uint flags = tri_flags();
#else
    const uint flags = 0u;
#endif
#if N_LIGHTS > 0
    walia_light(0, flags, sq, mix, I);
#endif
#if N_LIGHTS > 1
    walia_light(1, flags, sq, mix, I);
#endif
#if N_LIGHTS > 2
    walia_light(2, flags, sq, mix, I);
#endif
#if N_LIGHTS > 3
    walia_light(3, flags, sq, mix, I);
#endif
#if N_LIGHTS > 4
    walia_light(4, flags, sq, mix, I);
#endif
#if N_LIGHTS > 5
    walia_light(5, flags, sq, mix, I);
#endif
#if N_LIGHTS > 6
    walia_light(6, flags, sq, mix, I);
#endif
#if N_LIGHTS > 7
    walia_light(7, flags, sq, mix, I);
#endif
#if N_LIGHTS > 8
    walia_light(8, flags, sq, mix, I);
#endif
#if N_LIGHTS > 9
    walia_light(9, flags, sq, mix, I);
#endif
#if N_LIGHTS > 10
    walia_light(10, flags, sq, mix, I);
#endif
#if N_LIGHTS > 11
    walia_light(11, flags, sq, mix, I);
#endif
#if N_LIGHTS > 12
    walia_light(12, flags, sq, mix, I);
#endif
#if N_LIGHTS > 13
    walia_light(13, flags, sq, mix, I);
#endif
#if N_LIGHTS > 14
    walia_light(14, flags, sq, mix, I);
#endif
#if N_LIGHTS > 15
    walia_light(15, flags, sq, mix, I);
#endif
#if N_LIGHTS > 16
#error "at most 16 lights (two culling bits each in one uint)"
#endif
    return I;
}
#endif

void main() {
#ifdef SCREEN_BARY
    float inv_w = 1.0 / v_bary.w;
#else
    const float inv_w = 1.0;
#endif
    // Divided by their interpolated sum, not only by w: the rasterizer's barycentrics drift
    // from 1 by up to ~1e-2 on sub-pixel triangles (Mesa llvmpipe), and a polynomial in b
    // (walia-singh's intensity) scales with that drift. In screen mode the sum is W.
    vec3 b = v_bary.xyz / (v_bary.x + v_bary.y + v_bary.z);
#ifdef OUTPUT_FLAGS
#ifdef USE_FLAGS
    f_flags = uvec2(tri_flags(), 1u);
#else
    f_flags = uvec2(0u, 1u);
#endif
    return;
#endif
#if defined(METHOD_FLAT)
    // face normal (tri 0..2) and centroid (tri 3..5)
    vec3 I = shade_normal(tri_vec3(0), tri_vec3(3));
#elif defined(METHOD_GOURAUD)
    vec3 I = v_color * inv_w;
#elif defined(METHOD_WALIA)
    vec3 I = shade_walia(b);
#else
#ifdef NEEDS_POSITION
    vec3 p = v_position * inv_w;
#else
    vec3 p = vec3(0.0);
#endif
#if defined(METHOD_PHONG)
    vec3 N = normalize(v_normal);
#elif defined(METHOD_LEEJEN)
    vec3 sq, mix;
    biquad_basis(b, sq, mix);
    vec3 N = tri_vec3(0) * sq.x + tri_vec3(3) * sq.y + tri_vec3(6) * sq.z
           + tri_vec3(9) * mix.x + tri_vec3(12) * mix.y + tri_vec3(15) * mix.z;
#ifndef LEEJEN_UNNORMALIZED
    N = safe_normalize(N);
#endif
#elif defined(METHOD_REFERENCE)
    vec3 N = exact_normal(p);
#else
#error "no METHOD_* defined"
#endif
    vec3 I = shade_normal(N, p);
#endif
#ifndef OUTPUT_FLAGS
    f_color = vec4(I, 1.0);
#endif
}

#endif
