// The bi-quadratic function of Equation 1 (SPEC §2). Control order C200, C020, C002,
// C011, C101, C110 against the monomials b0^2, b1^2, b2^2, b1 b2, b2 b0, b0 b1.

// (b0^2, b1^2, b2^2) and (b1 b2, b2 b0, b0 b1)
void biquad_basis(vec3 b, out vec3 sq, out vec3 mix) {
    sq = b * b;
    mix = b.yzx * b.zxy;
}

float biquad(vec3 corner, vec3 edge, vec3 sq, vec3 mix) {
    return dot(corner, sq) + dot(edge, mix);
}
