// The render's data outputs besides colour (glshade/gpu/outputs.py), included by shade.glsl
// after the method's GLSL; out_vertex() and out_fragment() are its two hooks. Each output is
// one render target, compiled in only when asked (the value of each define is its
// attachment's location):
//   OUT_DEPTH      z-depth: distance along the optical axis, floatBitsToUint (resolves exact)
//   OUT_DISTANCE   ray length from the eye, floatBitsToUint
//   OUT_NORMAL     the method's unit shading normal: method_normal() where the method has
//                  one (METHOD_NORMAL_FN), else the normalized interpolation of its vertex
//                  normals (OUT_VERTEX_NORMAL: gouraud, walia-singh's corner keypoints), else
//                  the face normal (flat)
//   OUT_ID, OUT_TRIANGLE   mesh index + 1, triangle index + 1
// With MSAA these targets are drawn in a pass of their own without multisampling (every
// value at the pixel centre, never blended); the colour pass writes nothing to them.
#if !defined(OUTPUT_FLAGS)
#if defined(OUT_DEPTH) || defined(OUT_DISTANCE) || (defined(OUT_NORMAL) && !defined(METHOD_NORMAL_FN) && !defined(OUT_VERTEX_NORMAL))
#define OUT_POSITION
#endif
#if defined(OUT_NORMAL) && defined(OUT_VERTEX_NORMAL)
#define OUT_SMOOTH_NORMAL
#endif
#ifdef OUT_POSITION
centroid VARYING vec3 v_out_position;  // p * W, for the depth and face-normal outputs
#endif
#ifdef OUT_SMOOTH_NORMAL
smooth VARYING vec3 v_out_normal;  // the vertex normal * W
#endif

#if defined VERTEX_SHADER
void out_vertex(vec3 position, float W) {
#ifdef OUT_POSITION
    v_out_position = position * W;
#endif
#ifdef OUT_SMOOTH_NORMAL
    v_out_normal = in_normal * W;
#endif
}

#elif defined FRAGMENT_SHADER
#if defined(OUT_DEPTH) || defined(OUT_DISTANCE)
uniform vec3 u_out_eye;      // the shader's frame: (p - offset) / scale
uniform vec3 u_out_forward;  // unit view direction
uniform float u_out_scale;   // back to world units
#endif
#ifdef OUT_DEPTH
layout(location = OUT_DEPTH) out uint f_depth;
#endif
#ifdef OUT_DISTANCE
layout(location = OUT_DISTANCE) out uint f_distance;
#endif
#ifdef OUT_NORMAL
layout(location = OUT_NORMAL) out vec4 f_normal;
uniform mat3 u_out_normal_matrix;  // identity (world) or the view rotation (camera)
#endif
#ifdef OUT_ID
layout(location = OUT_ID) out uint f_id;
uniform uint u_out_id;  // mesh index + 1
#endif
#ifdef OUT_TRIANGLE
layout(location = OUT_TRIANGLE) out uint f_triangle;
uniform int u_out_tri_base;  // the first triangle of this draw call (a chunked draw)
#endif

void out_fragment(vec3 b, vec3 p, float inv_w) {
#ifdef OUT_POSITION
    vec3 q = v_out_position * inv_w;
#endif
#ifdef OUT_DEPTH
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
}
#endif
#else
#if defined VERTEX_SHADER
void out_vertex(vec3 position, float W) {}
#endif
#endif
