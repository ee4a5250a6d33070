#version 330 core
// glshade's shading program: main() of each stage and the hooks a method fills. What the
// stages pass (attributes, varyings, uniforms, render targets and the per-triangle data,
// in the one way this variant passes them) is written for the variant by
// glshade/gpu/layout.py (Interface) and included as "interface.glsl"; the method's own
// GLSL (glshade/methods/<name>.glsl, or a registered method's file) is included as
// "method.glsl". See docs/methods.md for the contract and docs/design.md for the flow.
//
// The hooks, in the method's file:
//   vertex stage    void method_vertex(vec3 position, float W)   (required; may be empty)
//                   void method_triangle()   controls = "gpu": v_tri and v_flags from
//                                            src_float(k), per vertex
//   fragment stage  vec3 method_shade(vec3 b, vec3 p, float inv_w)   (required)
//                   vec3 method_normal(vec3 b, vec3 p, float inv_w)  (METHOD_NORMAL_FN)
//                   uint method_flags()      controls = "gpu" formed per pixel: the
//                                            culling flags, for --explain
//   both stages     float method_diffuse(float x), float method_specular(float x)
//                   (METHOD_DIFFUSE, METHOD_SPECULAR: a replaced term of lighting.glsl)
//
// Variant defines (inserted after #version by glshade/gpu/preprocess.py) that the code
// below and the shared files test:
//   METHOD_<NAME>      which method (one; its file is the one included)
//   N_DIR, N_POINT     number of directional / point lights (N_LIGHTS, their sum)
//   N_SHADOW           lights with a shadow map (N_SHADOW_VIEWS their faces), lighting.glsl
//   SPECULAR           any specular term at all (ks > 0)
//   FINITE_VIEWER      perspective camera: V = normalize(eye - p)
//   SCREEN_BARY        screen-space barycentrics (the paper's screen-space areas)
//   SPECULAR_LUT       x^n from a 1D table instead of pow
//   SHADE_NORMAL       the method lights with shade_normal()
//   VERTEX_NORMAL      per-corner unit vertex normals as the attribute in_normal
//   NEEDS_POSITION     the interpolated position p reaches the fragment stage
//   VIEW_VECTOR        the method needs to_eye(p) in every variant (its needs)
//   LIGHTING_MODEL     the method's own lighting model (model.glsl) replaces SPEC §3's
//   TEXCOORDS          the method needs the texture coordinates: surface_uv() (model.glsl)
//   MATERIAL_COLOR     Cm per pixel (material.glsl): VERTEX_COLOR, BASE_TEXTURE
//   HIGHLIGHT_CULL, DIFFUSE_CULL   per-triangle culling flags (walia-singh)
//   OUTPUT_FLAGS       write each pixel's culling flags instead of colour (--explain)
//   DATA_PASS          the single-sampled pass of the data outputs under MSAA: the colour
//                      is not shaded (the compiler drops what only it needed)
//   FLOOR_PASS         a constant colour, nothing shaded: the same geometry's floor
//                      (Renderer.draw(floor=...), glshade bench --only floor)
//   OUT_DEPTH, OUT_DISTANCE, OUT_NORMAL, OUT_ID, OUT_TRIANGLE   extra render targets
//                      (glshade/gpu/outputs.py): z-depth and ray length as uint bits, the
//                      unit shading normal, mesh id + 1, triangle + 1
//   METHOD_NORMAL_FN   the normal output is the method's method_normal; else, with
//                      OUT_VERTEX_NORMAL, the normalized interpolation of the vertex normals
//                      (gouraud, walia-singh), else the face normal
//
// Screen-space (SCREEN_BARY) interpolation is done as smooth(a w) / smooth(w) rather than
// GLSL noperspective: perspective-correct interpolation is unchanged by clipping, so this
// gives the screen-linear value over the *original* triangle even where the frustum clips
// it (noperspective values at clip-generated vertices are not, and Mesa llvmpipe 22.3
// returns NaN for a shader whose only varyings are noperspective on clipped triangles).
// A method's varyings follow the same rule: write a * W in method_vertex, read a * inv_w
// (one declaration serves both stages: smooth VARYING vec3 v_x;).

#include "interface.glsl"
#include "lighting.glsl"
#include "material.glsl"
#include "model.glsl"
#include "biquad.glsl"
#include "method.glsl"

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
#ifdef OUT_POSITION
    v_out_position = in_position * W;
#endif
#ifdef OUT_SMOOTH_NORMAL
    v_out_normal = in_normal * W;
#endif
    tri_pass();
}

#elif defined FRAGMENT_SHADER

void main() {
#ifdef FLOOR_PASS  // the floor a frame stands on (glshade bench --only floor)
    f_color = vec4(1.0);
    return;
#endif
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
    f_flags = uvec2(pixel_flags(), 1u);
    return;
#else
#ifdef NEEDS_POSITION
    vec3 p = v_position * inv_w;
#else
    vec3 p = vec3(0.0);
#endif
#ifdef MATERIAL_COLOR
    material_fragment(v_bary.x + v_bary.y + v_bary.z);  // may discard (alpha cutoff)
#endif
#ifdef DATA_PASS  // the data outputs' own pass under MSAA (gpu/outputs.py): no colour
    f_color = vec4(0.0);
#else
#ifdef N_SHADOW
    shadow_begin(p);  // the pixel and its face normal for the shadow lookups (lighting.glsl)
#endif
    f_color = vec4(method_shade(b, p, inv_w), 1.0);
#ifdef EMISSIVE
    f_color.rgb += material_emissive();  // glTF emissiveFactor (material.glsl)
#endif
#ifdef ALPHA_BLEND
    f_color.a = material_alpha();  // glTF alphaMode BLEND (material.glsl)
#endif
#endif  // DATA_PASS
#ifdef OUT_POSITION
    vec3 q = v_out_position * inv_w;
#endif
#ifdef OUT_DEPTH  // along the optical axis
    f_depth = floatBitsToUint(dot(q - u_out_eye, u_out_forward) * u_out_scale);
#endif
#ifdef OUT_DISTANCE
#ifdef FINITE_VIEWER
    f_distance = floatBitsToUint(length(q - u_out_eye) * u_out_scale);
#else  // an orthographic camera's rays are parallel: the distance from the eye's plane
    f_distance = floatBitsToUint(dot(q - u_out_eye, u_out_forward) * u_out_scale);
#endif
#endif
#ifdef OUT_NORMAL
#ifdef METHOD_NORMAL_FN
    vec3 n = method_normal(b, p, inv_w);
#elif defined(OUT_SMOOTH_NORMAL)
    vec3 n = v_out_normal * inv_w;
#else  // the face normal, outward by the triangle's winding
    vec3 n = cross(dFdx(q), dFdy(q)) * (gl_FrontFacing ? 1.0 : -1.0);
#endif
    f_normal = vec4(normalize(u_out_normal_matrix * n), 1.0);
#endif
#ifdef OUT_ID
    f_id = u_out_id;
#endif
#ifdef OUT_TRIANGLE
    f_triangle = uint(gl_PrimitiveID + u_out_tri_base) + 1u;
#endif
#endif
}

#endif
