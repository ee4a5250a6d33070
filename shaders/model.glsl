// A lighting model of the method's own (LIGHTING_MODEL; glshade/methods/lighting.py): the
// method's file "lighting_model.glsl" defines
//   vec3 lighting_model(vec3 N, vec3 L, vec3 V, int light, Material m)
// (light `light`'s reflected radiance per unit of its radiance) and shade_normal,
// shade_diffuse and shade_specular below light with it instead of lighting.glsl's SPEC §3
// terms: I = Cm ka + sum_lights Il * factor * shadow * lighting_model(N, L, V, i, m). Without
// LIGHTING_MODEL none of that is compiled (the included file is then a comment). Last,
// surface_uv() for a method that needs the texture coordinates (TEXCOORDS).
#ifdef LIGHTING_MODEL
// What a lighting model reads of the material (ks = 0 in a matte variant).
struct Material {
    vec3 color;           // Cm (per pixel where vertex colours or a texture vary it)
    float ambient;        // ka
    float diffuse;        // kd
    float specular;       // ks
    float shininess;      // n
    vec3 specular_color;  // Cs
};
Material material_params() {
#ifdef SPECULAR
    return Material(material_color(), u_ambient, u_diffuse, u_specular, u_shininess,
                    u_specular_color);
#else
    return Material(material_color(), u_ambient, u_diffuse, 0.0, 1.0, vec3(0.0));
#endif
}

// SPEC §3's term of one light, for a model that keeps a part of it (e.g. its specular).
vec3 blinn_phong(vec3 N, vec3 L, vec3 V, int light, Material m) {
    float d = diffuse_term(clamp(dot(N, L), 0.0, 1.0));
    vec3 c = m.diffuse * d * m.color;
#ifdef SPECULAR
    vec3 h = L + V;
    float hl = length(h);
    if (d > 0.0 && hl > HALF_EPS) {
        c += m.specular * specular_term(clamp(dot(N, h / hl), 0.0, 1.0)) * m.specular_color;
    }
#endif
    return c;
}

vec3 lighting_model(vec3 N, vec3 L, vec3 V, int light, Material m);  // the method's
#endif
#include "lighting_model.glsl"
#if defined(LIGHTING_MODEL) && defined(SHADE_NORMAL)
// The shared entry points, lit with the method's model.
vec3 model_sum(vec3 N, vec3 p, Material m, float ambient) {
    vec3 I = m.color * ambient;
#if N_LIGHTS > 0
    vec3 V = to_eye(p);
    for (int i = 0; i < N_LIGHTS; ++i) {
        vec3 c = lighting_model(N, to_light(i, p), V, i, m);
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

vec3 shade_normal(vec3 N, vec3 p) {
    Material m = material_params();
    return model_sum(N, p, m, m.ambient);
}

// The two halves: the model with ks = 0 (and the ambient), and with ka = kd = 0.
vec3 shade_diffuse(vec3 N, vec3 p) {
    Material m = material_params();
    m.specular = 0.0;
    return model_sum(N, p, m, m.ambient);
}

vec3 shade_specular(vec3 N, vec3 p) {
    Material m = material_params();
    m.diffuse = 0.0;
    return model_sum(N, p, m, 0.0);
}
#endif
#if defined(TEXCOORDS) && defined(FRAGMENT_SHADER)
// The texture coordinates at the pixel (a method that needs "uv"): the b-weighted mean of
// the corners', divided by the same sum as b (main in shade.glsl).
vec2 surface_uv() { return v_uv / (v_bary.x + v_bary.y + v_bary.z); }
#endif
