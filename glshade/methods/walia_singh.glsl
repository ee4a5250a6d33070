// walia-singh: bi-quadratic interpolation of intensity (SPEC §2-§3): B_d and B_s from
// per-triangle control values, per light WALIA_STRIDE floats (6 matte: diffuse C200..C110;
// 12 with specular: then the six specular ones), and the culling flags. bishop-weimer uses
// this file too, without flags or GPU_CONTROLS: its control values are those of its Taylor
// expansions (glshade/methods/bishop_weimer.py), evaluated and clamped the same way.
#ifndef WALIA_STRIDE
#error "METHOD_WALIA needs WALIA_STRIDE"
#endif

#ifdef GPU_CONTROLS
// controls = "gpu": the six keypoint normals n0..n5 (floats 0-17 of the source) go up once
// and, with WALIA_POSITIONS (point or spot lights, or a specular term with a perspective
// eye), the corners P0, P1, P2 are read as src_corner(j) (the provoking vertex's position
// and the next two of the position buffer; SRC_CORNERS); the cosines and Equation 1 are formed here from
// the light and eye uniforms (declared by the generated interface), as
// glshade/geometry/controls.py forms them in float64.
#ifdef HIGHLIGHT_CULL
// light i culls its highlight where every specular Bernstein point is below this
// (controls.highlight_root; 3e38 where the whole highlight stays below the budget)
uniform float u_cull_root[N_LIGHTS];
#endif

#if defined(VERTEX_SHADER) || defined(SRC_PER_PIXEL)
// the keypoint normals and positions of this triangle (positions only where used)
void walia_source(out vec3 n[6], out vec3 p[6]) {
    for (int k = 0; k < 6; ++k) n[k] = src_vec3(3 * k);
#ifdef WALIA_POSITIONS
    vec3 P0 = src_corner(0), P1 = src_corner(1), P2 = src_corner(2);
    p[0] = P0; p[1] = P1; p[2] = P2;
    p[3] = 0.5 * (P1 + P2); p[4] = 0.5 * (P2 + P0); p[5] = 0.5 * (P0 + P1);
#else
    for (int k = 0; k < 6; ++k) p[k] = vec3(0.0);
#endif
}
#endif

vec3 walia_to_light(const int i, vec3 p) {
#ifdef N_SPOT  // a spot light's L is a point light's; its cone multiplies per pixel
    if (i >= N_DIR + N_POINT) return safe_normalize(u_spot_pos[max(i - N_DIR - N_POINT, 0)] - p);
#endif
#if N_POINT > 0
    if (i >= N_DIR) return safe_normalize(u_light_pos[max(i - N_DIR, 0)] - p);
#endif
#if N_DIR > 0
    return u_light_dir[min(i, N_DIR - 1)];
#else
    return vec3(0.0);
#endif
}

// Equation 1: (C200, C020, C002) and (C011, C101, C110) from the six samples
void walia_equation_1(float c[6], out vec3 corner, out vec3 edge) {
    corner = vec3(c[0], c[1], c[2]);
    edge = 4.0 * vec3(c[3], c[4], c[5]) - vec3(c[1] + c[2], c[2] + c[0], c[0] + c[1]);
}

// light i's diffuse (dc, de) and specular (sc, se) control values
void walia_controls(const int i, vec3 n[6], vec3 p[6], out vec3 dc, out vec3 de,
                    out vec3 sc, out vec3 se) {
    float cd[6], cs[6];
    for (int k = 0; k < 6; ++k) {
        vec3 L = walia_to_light(i, p[k]);
        cd[k] = dot(n[k], L);
#ifdef SPECULAR
#ifdef FINITE_VIEWER
        vec3 h = L + safe_normalize(u_eye - p[k]);
#else
        vec3 h = L + u_view_dir;
#endif
        float hl = length(h);
        cs[k] = hl > HALF_EPS ? dot(n[k], h) / hl : 0.0;  // H undefined: no highlight
#else
        cs[k] = 0.0;
#endif
    }
    walia_equation_1(cd, dc, de);
    walia_equation_1(cs, sc, se);
}

float walia_max(vec3 v) { return max(max(v.x, v.y), v.z); }

// light i's culling bits, shifted into place (controls.light_cull_bits: the corners
// against the bound, the edge coefficients, twice the Bernstein points, against twice it)
uint walia_bits(const int i, vec3 dc, vec3 de, vec3 sc, vec3 se) {
    uint bits = 0u;
#ifdef DIFFUSE_CULL
    if (walia_max(dc) <= 0.0 && walia_max(de) <= 0.0) bits |= 1u;
#endif
#ifdef HIGHLIGHT_CULL
    float r = u_cull_root[i];
    if (walia_max(sc) < r && walia_max(se) < 2.0 * r) bits |= 2u;
#endif
    return bits << uint(2 * i);
}
#endif

#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) {}
#if defined(GPU_CONTROLS) && !defined(SRC_PER_PIXEL)
void tri_set3(int k, vec3 x) {
    v_tri[k >> 2][k & 3] = x.x;
    v_tri[(k + 1) >> 2][(k + 1) & 3] = x.y;
    v_tri[(k + 2) >> 2][(k + 2) & 3] = x.z;
}
vec3 w_n[6], w_p[6];
uint w_flags;
void walia_store(const int i) {
    vec3 dc, de, sc, se;
    walia_controls(i, w_n, w_p, dc, de, sc, se);
    int base = i * WALIA_STRIDE;
    tri_set3(base, dc);
    tri_set3(base + 3, de);
#ifdef SPECULAR
    tri_set3(base + 6, sc);
    tri_set3(base + 9, se);
#endif
    w_flags |= walia_bits(i, dc, de, sc, se);
}
// the per-triangle values of the numpy path, formed at each vertex (the provoking one's
// reach the fragment stage)
void method_triangle() {
    walia_source(w_n, w_p);
    w_flags = 0u;
$$ for i in range(N_LIGHTS)
    walia_store({{ i }});
$$ endfor
#ifdef USE_FLAGS
    v_flags = w_flags;
#endif
}
#endif
#elif defined FRAGMENT_SHADER
#ifdef SRC_PER_PIXEL
vec3 w_n[6], w_p[6];  // this triangle's source, read once per pixel
#endif
#ifdef N_SPOT
vec3 w_pixel;  // the pixel's position, for the spot factor
#endif
// One light's term. It is called once per light with a constant i (the template loops
// below, unrolled by glshade/gpu/preprocess.py), so that the compiler inlines it with
// constant indices: a GLSL loop over the lights stays rolled in Mesa beyond a few
// iterations (or with `continue`), and its per-triangle inputs are then addressed
// indirectly per pixel (2x to 5x slower on llvmpipe).
#if N_LIGHTS > 0
void walia_light(const int i, uint flags, vec3 sq, vec3 mix, inout vec3 I) {
#ifdef SRC_PER_PIXEL  // controls = "gpu" with more values than the varyings hold
    vec3 dc, de, sc, se;
    walia_controls(i, w_n, w_p, dc, de, sc, se);
    flags = walia_bits(i, dc, de, sc, se);
#else
    int base = i * WALIA_STRIDE;
    vec3 dc = tri_vec3(base), de = tri_vec3(base + 3);
#endif
#ifdef DIFFUSE_CULL
    if (((flags >> uint(2 * i)) & 1u) != 0u) return;  // all diffuse Bernstein points <= 0
#endif
    float d = clamp(biquad(dc, de, sq, mix), 0.0, 1.0);
    vec3 c = u_diffuse * d * material_color();
#ifdef SPECULAR
#ifdef HIGHLIGHT_CULL
    bool culled = ((flags >> uint(2 * i + 1)) & 1u) != 0u;
#else
    const bool culled = false;
#endif
#ifdef DIFFUSE_CULL
    const bool dark = false;  // such a triangle returned above
#else  // d > 0 where B_d is, not where rounding leaves a tiny positive on a triangle whose
    // Bernstein points are all <= 0 (B_d <= 0 all over it: the convex hull property)
    bool dark = max(max(dc.x, max(dc.y, dc.z)), max(de.x, max(de.y, de.z))) <= 0.0;
#endif
    if (d > 0.0 && !dark && !culled) {
#ifndef SRC_PER_PIXEL
        vec3 sc = tri_vec3(base + 6), se = tri_vec3(base + 9);
#endif
        float s = clamp(biquad(sc, se, sq, mix), 0.0, 1.0);
        c += u_specular * specular_term(s) * u_specular_color;
    }
#endif
#ifdef N_SPOT  // the spot factor at the pixel multiplies the Bezier intensities
    c *= light_factor(i, w_pixel);
#endif
#ifdef N_SHADOW  // the light's visibility at the pixel multiplies them too
    c *= shadow_factor(i, vec3(0.0), vec3(0.0));
#endif
    I += u_light_radiance[i] * c;
}
#endif

vec3 method_shade(vec3 b, vec3 p, float inv_w) {
    vec3 sq, mix;
    biquad_basis(b, sq, mix);
    vec3 I = material_color() * u_ambient;
#ifdef N_SPOT
    w_pixel = p;
#endif
#ifdef SRC_PER_PIXEL
    walia_source(w_n, w_p);
#endif
#ifdef USE_FLAGS
    uint flags = tri_flags();
#else
    const uint flags = 0u;
#endif
$$ for i in range(N_LIGHTS)
    walia_light({{ i }}, flags, sq, mix, I);
$$ endfor
    return I;
}
#ifdef SRC_PER_PIXEL
// every light's culling bits at this pixel's triangle (the --explain pass)
uint method_flags() {
    walia_source(w_n, w_p);
    uint flags = 0u;
    vec3 dc, de, sc, se;
$$ for i in range(N_LIGHTS)
    walia_controls({{ i }}, w_n, w_p, dc, de, sc, se);
    flags |= walia_bits({{ i }}, dc, de, sc, se);
$$ endfor
    return flags;
}
#endif
#endif
