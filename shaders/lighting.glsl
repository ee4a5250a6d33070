// The one lighting model every method shares (SPEC §3):
//   I = Cm ka + sum_lights Il (kd Cm d + ks Cs s)
// Lights are ordered directional first, then point, then spot (N_SPOT, defined only where
// the scene has spot lights: their cone factor light_factor() multiplies a light's diffuse
// and specular terms together, in every method). Only what the variant defines is
// declared: a matte variant has no specular uniform, an orthographic one no eye position
// (NEEDS_EYE: the interface declares the eye for a specular term lit here). With N_SHADOW
// (defined only where a light's shadow map was made) shadow_factor() multiplies a light's
// diffuse and specular terms together too.
// Hooks a method or a material can fill (see docs/methods.md):
//   material_color()   Cm; u_color unless MATERIAL_COLOR (per-pixel colour) is defined
//   method_diffuse(x)  the diffuse term from x = clamp(N.L, 0, 1), with METHOD_DIFFUSE
//   method_specular(x) the specular term from x = clamp(N.H, 0, 1), with METHOD_SPECULAR
#ifndef N_DIR
#define N_DIR 0
#endif
#ifndef N_POINT
#define N_POINT 0
#endif
#ifdef N_SPOT
#define N_LIGHTS (N_DIR + N_POINT + N_SPOT)
#else
#define N_LIGHTS (N_DIR + N_POINT)
#endif
#define HALF_EPS 1e-6

uniform vec3 u_color;
uniform float u_ambient;
#ifdef MATERIAL_COLOR
vec3 material_color();  // defined by the per-pixel colour code
#else
vec3 material_color() { return u_color; }
#endif
#ifdef METHOD_DIFFUSE
float method_diffuse(float x);  // defined in the method's file
#endif
#ifdef METHOD_SPECULAR
float method_specular(float x);  // defined in the method's file
#endif
uniform float u_diffuse;
// the light uniforms (u_light_radiance, u_light_dir, u_light_pos, u_spot_*) and the eye (u_eye or
// u_view_dir) are declared by the generated interface (glshade/gpu/layout.py), as the
// variant needs them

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

vec3 safe_normalize(vec3 v) {
    float l = length(v);
    return l > 0.0 ? v / l : vec3(0.0);
}

#if defined(SPECULAR) && !defined(METHOD_SPECULAR)
// x in [0, 1], n > 0: the only place pow is called.
float spec_pow(float x) {
#ifdef SPECULAR_LUT
    return texture(u_lut, vec2((x * (u_lut_size - 1.0) + 0.5) / u_lut_size, 0.5)).r;
#else
    return pow(x, u_shininess);
#endif
}
#endif

#ifdef SPECULAR
// The specular term of x = clamp(N.H, 0, 1): x^n, or the method's replacement.
float specular_term(float x) {
#ifdef METHOD_SPECULAR
    return method_specular(x);
#else
    return spec_pow(x);
#endif
}
#endif

// The diffuse term of x = clamp(N.L, 0, 1): x, or the method's replacement.
float diffuse_term(float x) {
#ifdef METHOD_DIFFUSE
    return method_diffuse(x);
#else
    return x;
#endif
}

#ifdef NEEDS_EYE
vec3 to_eye(vec3 p) {
#ifdef FINITE_VIEWER
    return safe_normalize(u_eye - p);
#else
    return u_view_dir;
#endif
}
#endif

#ifdef N_SPOT
// Spot light j's factor at p (glshade/scene/spot.py): glTF KHR_lights_punctual's cone
// clamp(cd * scale + offset, 0, 1)^2, cd the cosine between the axis and p - position,
// times 1 / d^2 (world units) where asked and the range window clamp(1 - (d/range)^4, 0, 1).
float spot_factor(int j, vec3 p) {
    vec3 v = p - u_spot_pos[j];
    float d2 = dot(v, v);
    float cd = d2 > 0.0 ? dot(v, u_spot_axis[j]) * inversesqrt(d2) : 0.0;
    float f = clamp(cd * u_spot_cone[j].x + u_spot_cone[j].y, 0.0, 1.0);
    f *= f;
    vec3 fo = u_spot_falloff[j];
    if (fo.y > 0.0) f *= d2 > 0.0 ? fo.z / d2 : 0.0;
    if (fo.x > 0.0) {
        float r2 = d2 * fo.x * fo.x;
        f *= clamp(1.0 - r2 * r2, 0.0, 1.0);
    }
    return f;
}

// What multiplies light i's diffuse and specular terms at p: 1 but for a spot light.
float light_factor(int i, vec3 p) {
    return i < N_DIR + N_POINT ? 1.0 : spot_factor(max(i - N_DIR - N_POINT, 0), p);
}
#endif

#ifdef N_SHADOW
// Shadow maps (glshade/geometry/shadowing.py plans them, glshade/gpu/shadows.py draws and
// binds them): slot k is light u_shadow_slot[k].x's depth map, one face or a 3 x 2 atlas
// of a cube's six; sampled with the hardware compare (linear: a 2 x 2 percentage-closer
// filter per tap) at four taps half a texel off the point: a 3 x 3-texel tent filter. Bias: the shadow pass's
// slope-scaled polygon offset, and the lookup point moved off the surface along its face
// normal by SHADOW_NORMAL_OFFSET texels x max(sin(incidence), SHADOW_MIN_SLOPE) (normal
// offset), so no surface shadows itself up to grazing light, while a surface resting on
// another leaves no gap. The floor: a faceted saddle bends a neighbouring facet towards a
// light it faces, which one texel clears.
#define SHADOW_NORMAL_OFFSET 2.0
#define SHADOW_MIN_SLOPE 0.5
uniform sampler2DShadow u_shadow_map[N_SHADOW];
uniform mat4 u_shadow_mvp[N_SHADOW_VIEWS];  // each face's view-projection, the shader's frame
uniform ivec3 u_shadow_slot[N_SHADOW];  // light index, first view, views (1, or 6 a cube)
uniform vec4 u_shadow_from[N_SHADOW];   // (L, 0) directional, (position, 1) point or spot
uniform float u_shadow_texel[N_SHADOW]; // a texel: frame units, or per unit of distance

#if defined FRAGMENT_SHADER
vec3 sh_p, sh_n;  // the pixel's position and face normal (shadow_begin, in main)
// Called by main() in uniform control flow: the face normal from the derivatives of p.
void shadow_begin(vec3 p) {
    sh_p = p;
    sh_n = safe_normalize(cross(dFdx(p), dFdy(p)));
}
#endif

// The visibility of slot k's light at p (face normal n, either side), in [0, 1].
float shadow_lookup(sampler2DShadow map, int k, vec3 p, vec3 n) {
    vec4 src = u_shadow_from[k];
    vec3 d = src.xyz - p;
    vec3 L = src.w > 0.0 ? safe_normalize(d) : src.xyz;
    float texel = u_shadow_texel[k] * (src.w > 0.0 ? length(d) : 1.0);
    float c = dot(n, L);
    n = c < 0.0 ? -n : n;
    float s = max(sqrt(max(0.0, 1.0 - c * c)), SHADOW_MIN_SLOPE);
    vec3 q = p + n * (SHADOW_NORMAL_OFFSET * texel * s);
    ivec3 slot = u_shadow_slot[k];
    int face = 0;
    if (slot.z == 6) {  // the cube face: the major axis of q - position
        vec3 v = q - src.xyz;
        vec3 a = abs(v);
        if (a.x >= a.y && a.x >= a.z) face = v.x > 0.0 ? 0 : 1;
        else if (a.y >= a.z) face = v.y > 0.0 ? 2 : 3;
        else face = v.z > 0.0 ? 4 : 5;
    }
    vec4 clip = u_shadow_mvp[slot.y + face] * vec4(q, 1.0);
    if (clip.w <= 0.0) return 1.0;  // behind a spot light: its cone leaves it dark anyway
    vec3 uvz = clip.xyz / clip.w * 0.5 + 0.5;
    if (slot.z == 6) uvz.xy = (uvz.xy + vec2(face % 3, face / 3)) / vec2(3.0, 2.0);
    float ref = min(uvz.z, 1.0);
    // four linear-filtered compares half a texel off the centre: a 3 x 3-texel tent
    vec2 h = 0.5 / vec2(textureSize(map, 0));
    float v = textureLod(map, vec3(uvz.xy + vec2(-h.x, -h.y), ref), 0.0);
    v += textureLod(map, vec3(uvz.xy + vec2(h.x, -h.y), ref), 0.0);
    v += textureLod(map, vec3(uvz.xy + vec2(-h.x, h.y), ref), 0.0);
    v += textureLod(map, vec3(uvz.xy + vec2(h.x, h.y), ref), 0.0);
    return 0.25 * v;
}

// What light i's shadow leaves of its diffuse and specular terms: at the pixel in the
// fragment stage (whatever point a method lights at: flat's centroid too), at the vertex
// p with normal N in the vertex stage (gouraud, hybrid's diffuse term); 1 without a map.
float shadow_factor(int i, vec3 p, vec3 N) {
#if defined FRAGMENT_SHADER
    p = sh_p;
    N = sh_n;
#endif
$$ for k in range(N_SHADOW)
    if (i == u_shadow_slot[{{ k }}].x) return shadow_lookup(u_shadow_map[{{ k }}], {{ k }}, p, N);
$$ endfor
    return 1.0;
}
#endif

#if N_LIGHTS > 0 && defined(SHADE_NORMAL)
vec3 to_light(int i, vec3 p) {
#ifdef N_SPOT
    if (i >= N_DIR + N_POINT) return safe_normalize(u_spot_pos[max(i - N_DIR - N_POINT, 0)] - p);
#endif
#if N_DIR + N_POINT > 0
#if N_POINT > 0
#if N_DIR > 0
    if (i < N_DIR) return u_light_dir[i];
#endif
    return safe_normalize(u_light_pos[i - N_DIR] - p);
#else
    return u_light_dir[i];
#endif
#else
    return vec3(0.0);
#endif
}
#endif

// Lighting with a normal N at point p: flat, gouraud, phong, lee-jen and reference.
// d = clamp(N.L, 0, 1) is max(0, N.L) for a unit N; the clamp also makes lee-jen without
// its final normalization match walia-singh's clamp exactly. A method's own lighting
// model (LIGHTING_MODEL) gets these three from model.glsl instead.
#if defined(SHADE_NORMAL) && !defined(LIGHTING_MODEL)
vec3 shade_normal(vec3 N, vec3 p) {
    vec3 I = material_color() * u_ambient;
#if N_LIGHTS > 0
#ifdef SPECULAR
    vec3 V = to_eye(p);
#endif
    for (int i = 0; i < N_LIGHTS; ++i) {
        vec3 L = to_light(i, p);
        float d = diffuse_term(clamp(dot(N, L), 0.0, 1.0));
        vec3 c = u_diffuse * d * material_color();
#ifdef SPECULAR
        vec3 h = L + V;
        float hl = length(h);
        if (d > 0.0 && hl > HALF_EPS) {
            c += u_specular * specular_term(clamp(dot(N, h / hl), 0.0, 1.0)) * u_specular_color;
        }
#endif
#ifdef N_SPOT
        c *= light_factor(i, p);
#endif
#ifdef N_SHADOW
        c *= shadow_factor(i, p, N);
#endif
        I += u_light_radiance[i] * c;
    }
#endif
    return I;
}

// The two halves of shade_normal, for methods that take them at different places
// (hybrid: diffuse per vertex, specular per pixel). shade_diffuse is shade_normal without
// its specular term, operation for operation; shade_specular is its specular sum alone,
// gated by this N's own N.L > 0.
vec3 shade_diffuse(vec3 N, vec3 p) {
    vec3 I = material_color() * u_ambient;
#if N_LIGHTS > 0
    for (int i = 0; i < N_LIGHTS; ++i) {
        vec3 L = to_light(i, p);
        float d = diffuse_term(clamp(dot(N, L), 0.0, 1.0));
        vec3 c = u_diffuse * d * material_color();
#ifdef N_SPOT
        c *= light_factor(i, p);
#endif
#ifdef N_SHADOW
        c *= shadow_factor(i, p, N);
#endif
        I += u_light_radiance[i] * c;
    }
#endif
    return I;
}

#ifdef SPECULAR
vec3 shade_specular(vec3 N, vec3 p) {
    vec3 I = vec3(0.0);
#if N_LIGHTS > 0
    vec3 V = to_eye(p);
    for (int i = 0; i < N_LIGHTS; ++i) {
        vec3 L = to_light(i, p);
        float d = clamp(dot(N, L), 0.0, 1.0);
        vec3 h = L + V;
        float hl = length(h);
        if (d > 0.0 && hl > HALF_EPS) {
#ifdef N_SHADOW
            float v = shadow_factor(i, p, N);
#else
            const float v = 1.0;
#endif
#ifdef N_SPOT
            I += u_light_radiance[i] * (light_factor(i, p) * v)
               * (u_specular * specular_term(clamp(dot(N, h / hl), 0.0, 1.0)) * u_specular_color);
#else
            I += u_light_radiance[i] * v
               * (u_specular * specular_term(clamp(dot(N, h / hl), 0.0, 1.0)) * u_specular_color);
#endif
        }
    }
#endif
    return I;
}
#endif
#endif
