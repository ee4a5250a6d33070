// reference: the exact analytic normal of the builtin surface at the interpolated point
// (for the bench's error measurements). One of REF_SPHERE, REF_TORUS, REF_WAVE.
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) {}
#elif defined FRAGMENT_SHADER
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
vec3 method_normal(vec3 b, vec3 p, float inv_w) { return exact_normal(p); }
vec3 method_shade(vec3 b, vec3 p, float inv_w) { return shade_normal(exact_normal(p), p); }
#endif
