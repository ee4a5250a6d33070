// walia-singh: bi-quadratic interpolation of intensity (SPEC §2-§3): B_d and B_s from
// per-triangle control values, per light WALIA_STRIDE floats (6 matte: diffuse C200..C110;
// 12 with specular: then the six specular ones), and the culling flags.
#ifndef WALIA_STRIDE
#error "METHOD_WALIA needs WALIA_STRIDE"
#endif
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) {}
#elif defined FRAGMENT_SHADER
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
    vec3 c = u_diffuse * d * material_color();
#ifdef SPECULAR
#ifdef HIGHLIGHT_CULL
    bool culled = ((flags >> uint(2 * i + 1)) & 1u) != 0u;
#else
    const bool culled = false;
#endif
    if (d > 0.0 && !culled) {
        float s = clamp(biquad(tri_vec3(base + 6), tri_vec3(base + 9), sq, mix), 0.0, 1.0);
        c += u_specular * specular_term(s) * u_specular_color;
    }
#endif
    I += u_light_radiance[i] * c;
}
#endif

vec3 method_shade(vec3 b, vec3 p, float inv_w) {
    vec3 sq, mix;
    biquad_basis(b, sq, mix);
    vec3 I = material_color() * u_ambient;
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
