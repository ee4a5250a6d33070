// hybrid (Hast, Barrera & Bengtsson; SPEC §6): Gouraud's ambient + diffuse colour, lit at
// the vertices and interpolated, plus Phong's specular term per pixel from the
// interpolated, renormalized normal (its own N.L > 0 gates it). Without a specular term
// this is gouraud operation for operation (with a per-pixel Cm too).
smooth VARYING vec3 v_diffuse;  // Cm ka + sum Il kd Cm d at the vertices, times W
smooth VARYING vec3 v_normal;   // n W
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) {
    v_diffuse = shade_diffuse(in_normal, position) * W;
    v_normal = in_normal * W;
}
#elif defined FRAGMENT_SHADER
vec3 method_normal(vec3 b, vec3 p, float inv_w) { return normalize(v_normal); }
vec3 method_shade(vec3 b, vec3 p, float inv_w) {
#ifdef MATERIAL_COLOR
    // a per-pixel Cm: the vertex stage lit with Cm = 1 (material.glsl), the pixel's Cm here
    vec3 I = material_color() * max(v_diffuse * inv_w, vec3(u_ambient));
#else
    vec3 I = max(v_diffuse * inv_w, material_color() * u_ambient);  // as gouraud's floor
#endif
#ifdef SPECULAR
    I += shade_specular(normalize(v_normal), p);
#endif
    return I;
}
#endif
