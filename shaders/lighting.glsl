// The one lighting model every method shares (SPEC §3):
//   I = Cm ka + sum_lights Il (kd Cm d + ks Cs s)
// Lights are ordered directional first, then point. Only what the variant defines is
// declared: a matte variant has no specular uniform, an orthographic one no eye position.
#ifndef N_DIR
#define N_DIR 0
#endif
#ifndef N_POINT
#define N_POINT 0
#endif
#define N_LIGHTS (N_DIR + N_POINT)
#define HALF_EPS 1e-6

uniform vec3 u_color;
uniform float u_ambient;
uniform float u_diffuse;
#if N_LIGHTS > 0
uniform vec3 u_light_radiance[N_LIGHTS];
#endif
#ifdef SHADE_NORMAL
// walia-singh takes its L and H from the per-triangle control values instead
#if N_DIR > 0
uniform vec3 u_light_dir[N_DIR];
#endif
#if N_POINT > 0
uniform vec3 u_light_pos[N_POINT];
#endif
#endif

#ifdef SPECULAR
uniform vec3 u_specular_color;
uniform float u_specular;
#ifdef SPECULAR_LUT
uniform sampler2D u_lut;
uniform float u_lut_size;
#else
uniform float u_shininess;
#endif
#endif

#ifdef NEEDS_EYE
#ifdef FINITE_VIEWER
uniform vec3 u_eye;
#else
uniform vec3 u_view_dir;
#endif
#endif

vec3 safe_normalize(vec3 v) {
    float l = length(v);
    return l > 0.0 ? v / l : vec3(0.0);
}

#ifdef SPECULAR
// x in [0, 1], n > 0: the only place pow is called.
float spec_pow(float x) {
#ifdef SPECULAR_LUT
    return texture(u_lut, vec2((x * (u_lut_size - 1.0) + 0.5) / u_lut_size, 0.5)).r;
#else
    return pow(x, u_shininess);
#endif
}
#endif

#ifdef NEEDS_EYE
vec3 to_eye(vec3 p) {
#ifdef FINITE_VIEWER
    return safe_normalize(u_eye - p);
#else
    return u_view_dir;
#endif
}
#endif

#if N_LIGHTS > 0 && defined(SHADE_NORMAL)
vec3 to_light(int i, vec3 p) {
#if N_POINT > 0
#if N_DIR > 0
    if (i < N_DIR) return u_light_dir[i];
#endif
    return safe_normalize(u_light_pos[i - N_DIR] - p);
#else
    return u_light_dir[i];
#endif
}
#endif

// Lighting with a normal N at point p: flat, gouraud, phong, lee-jen and reference.
// d = clamp(N.L, 0, 1) is max(0, N.L) for a unit N; the clamp also makes lee-jen without
// its final normalization match walia-singh's clamp exactly.
#ifdef SHADE_NORMAL
vec3 shade_normal(vec3 N, vec3 p) {
    vec3 I = u_color * u_ambient;
#if N_LIGHTS > 0
#ifdef SPECULAR
    vec3 V = to_eye(p);
#endif
    for (int i = 0; i < N_LIGHTS; ++i) {
        vec3 L = to_light(i, p);
        float d = clamp(dot(N, L), 0.0, 1.0);
        vec3 c = u_diffuse * d * u_color;
#ifdef SPECULAR
        vec3 h = L + V;
        float hl = length(h);
        if (d > 0.0 && hl > HALF_EPS) {
            c += u_specular * spec_pow(clamp(dot(N, h / hl), 0.0, 1.0)) * u_specular_color;
        }
#endif
        I += u_light_radiance[i] * c;
    }
#endif
    return I;
}
#endif
