#version 330 core
// glshade's shading program: the framework every method shares. The method's own GLSL
// (glshade/methods/<name>.glsl, or a registered method's file) is included below as
// "method.glsl"; see glshade/methods/base.py and docs/methods.md for its contract.
// Variant defines (inserted after #version by glshade/gpu/preprocess.py):
//   METHOD_<NAME>      which method (one; its file is the one included)
//   N_DIR, N_POINT     number of directional / point lights
//   SPECULAR           any specular term at all (ks > 0)
//   FINITE_VIEWER      perspective camera: V = normalize(eye - p)
//   SCREEN_BARY        screen-space barycentrics (the paper's screen-space areas)
//   SPECULAR_LUT       x^n from a 1D table instead of pow
//   SHADE_NORMAL       the method lights with shade_normal(): light and eye uniforms
//   VERTEX_NORMAL      per-corner unit vertex normals as the attribute in_normal
//   NEEDS_POSITION     the interpolated position p reaches the fragment stage
//   METHOD_DIFFUSE, METHOD_SPECULAR   the method replaces that term of the lighting model
//   MATERIAL_COLOR     the material colour Cm comes from a vec3 material_color() defined
//                      before lighting.glsl is included (per-pixel colour); else u_color
//   VERTEX_COLOR, BASE_TEXTURE   what makes Cm per pixel (material.glsl): per-corner
//                      colours in_color, texture coordinates in_uv and u_base_color
//   HIGHLIGHT_CULL, DIFFUSE_CULL   per-triangle culling flags (walia-singh)
//   TRI_VEC4S          per-triangle data size in vec4 (flat attributes)
//   TRI_TEXTURE        per-triangle data in a texture (the attributes are too few) ...
//   TRI_VERTEX_FETCH   ... fetched per vertex and passed flat (it fits the varyings);
//                      without it, fetched per pixel at gl_PrimitiveID
//   GPU_CONTROLS, SRC_VEC4S   controls = "gpu": SRC_VEC4S per-triangle source vec4s
//                      (in_src, read with src_float(k)) from which the method's
//                      method_triangle() forms v_tri and v_flags in the vertex stage ...
//   SRC_PER_PIXEL      ... or, when those outgrow the varyings, the source is passed flat
//                      and the method forms its values per pixel (no v_tri, no v_flags)
//   OUTPUT_FLAGS       write each pixel's culling flags instead of colour (--explain)
//   OUT_DEPTH, OUT_DISTANCE, OUT_NORMAL, OUT_ID, OUT_TRIANGLE, OUT_VERTEX_NORMAL,
//   METHOD_NORMAL_FN   the data outputs: see outputs.glsl

#if defined(SHADE_NORMAL) && defined(SPECULAR)
#define NEEDS_EYE
#endif
#if (defined(HIGHLIGHT_CULL) || defined(DIFFUSE_CULL)) && !defined(SRC_PER_PIXEL)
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
// A method's varyings follow the same rule: write a * W in method_vertex, read a * inv_w.
#ifdef SCREEN_BARY
#define SCREEN_W(w) (w)
#define BARY_T vec4
#else
#define SCREEN_W(w) 1.0
#define BARY_T vec3
#endif
// one declaration of a method's varying serves both stages: smooth VARYING vec3 v_x;
#if defined VERTEX_SHADER
#define VARYING out
#else
#define VARYING in
#endif
#include "lighting.glsl"
#include "material.glsl"
#include "biquad.glsl"

#if defined VERTEX_SHADER

uniform mat4 u_mvp;
in vec3 in_position;
smooth out BARY_T v_bary;  // b * W and (screen) W = clip w
#ifdef VERTEX_NORMAL
in vec3 in_normal;
#endif
#ifdef NEEDS_POSITION
smooth out vec3 v_position;
#endif
#ifdef SRC_VEC4S
in vec4 in_src[SRC_VEC4S];  // the provoking vertex's: this triangle's source data
float src_float(int k) { return in_src[k >> 2][k & 3]; }
vec3 src_vec3(int k) { return vec3(src_float(k), src_float(k + 1), src_float(k + 2)); }
#ifdef SRC_PER_PIXEL
flat out vec4 v_src[SRC_VEC4S];
#endif
#else
#if TRI_VEC4S > 0 && !defined(TRI_TEXTURE)
in vec4 in_tri[TRI_VEC4S];
#endif
#if defined(USE_FLAGS) && !defined(TRI_TEXTURE)
in uint in_flags;
#endif
#endif
#if defined(TRI_TEXTURE) && defined(TRI_VERTEX_FETCH)
uniform int u_tri_base;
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

#elif defined FRAGMENT_SHADER

smooth in BARY_T v_bary;
#ifdef NEEDS_POSITION
smooth in vec3 v_position;
#endif
#ifdef OUTPUT_FLAGS
out uvec2 f_flags;  // (culling flags, 1) per pixel, for --explain
#else
layout(location = 0) out vec4 f_color;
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

#if defined(SRC_VEC4S) && defined(SRC_PER_PIXEL)
flat in vec4 v_src[SRC_VEC4S];
float src_float(int k) { return v_src[k >> 2][k & 3]; }
vec3 src_vec3(int k) { return vec3(src_float(k), src_float(k + 1), src_float(k + 2)); }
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

#endif

// the method: method_vertex (vertex stage), method_shade [, method_normal] (fragment)
#include "method.glsl"
// the data outputs: out_vertex (vertex stage), out_fragment (fragment)
#include "outputs.glsl"

#if defined VERTEX_SHADER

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
    method_vertex(in_position, W);
#ifdef MATERIAL_COLOR
    material_vertex(W);
#endif
#ifdef NEEDS_POSITION
    v_position = in_position * W;
#endif
    out_vertex(in_position, W);
#if defined(SRC_VEC4S) && defined(SRC_PER_PIXEL)
    for (int k = 0; k < SRC_VEC4S; ++k) v_src[k] = in_src[k];
#elif defined(SRC_VEC4S)
    method_triangle();  // v_tri and v_flags from in_src (every vertex; the provoking one counts)
#elif defined(TRI_TEXTURE) && defined(TRI_VERTEX_FETCH)
    // a non-indexed triangle list: three vertices a triangle; a draw split to fit the
    // texture height (GL_MAX_TEXTURE_SIZE) starts at triangle u_tri_base of the mesh, and
    // its texture at that triangle (gl_PrimitiveID restarts by itself with each draw call)
    int tri = gl_VertexID / 3 - u_tri_base;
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
#elif defined(SRC_PER_PIXEL) && (defined(HIGHLIGHT_CULL) || defined(DIFFUSE_CULL))
    f_flags = uvec2(method_flags(), 1u);  // formed per pixel by the method
#else
    f_flags = uvec2(0u, 1u);
#endif
    return;
#else
#ifdef NEEDS_POSITION
    vec3 p = v_position * inv_w;
#else
    vec3 p = vec3(0.0);
#endif
#ifdef MATERIAL_COLOR
    material_fragment(v_bary.x + v_bary.y + v_bary.z);
#endif
    f_color = vec4(method_shade(b, p, inv_w), 1.0);
    out_fragment(b, p, inv_w);
#endif
}

#endif
