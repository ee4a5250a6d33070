// phong: the vertex normals interpolated and renormalized per pixel (SPEC §3), lit by the
// shared lighting model.
#include "phong_normal.glsl"
