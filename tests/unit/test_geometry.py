"""Numpy setup against SPEC §1-§2: normals, keypoint normals, control values (no GL)."""

import numpy as np
import pytest
from helpers import EXAMPLES

from glshade import builtin, load_mesh
from glshade.geometry.controls import bernstein_points, control_values, evaluate
from glshade.geometry.keypoints import (
    arch_test,
    hermite_midpoint,
    keypoint_normals,
    keypoint_positions,
    linear_midpoint,
    midpoint_normals,
)
from glshade.geometry.normals import corner_normals, face_normals
from glshade.geometry.weld import weld


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_face_normals_unit_area_and_degenerate_mask():
    tri = np.array(
        [
            [[0, 0, 0], [2, 0, 0], [0, 3, 0]],  # right triangle in z = 0: area 2 * 3 / 2
            [[1, 0, 0], [0, 1, 0], [0, 0, 1]],  # the unit corners: normal (1,1,1)/sqrt3
            [[0, 0, 1], [0, 1, 0], [1, 0, 0]],  # the same, wound the other way
            [[3, 1, 2], [5, 1, 2], [3, 1, 6]],  # in the plane y = 1, wound towards -y
            [[0, 0, 0], [1, 1, 1], [2, 2, 2]],  # collinear
            [[1, 2, 3], [1, 2, 3], [4, 5, 6]],  # two corners at one point
            [[1, 1, 1], [1, 1, 1], [1, 1, 1]],  # a point
        ],
        float,
    )
    n, area, valid = face_normals(tri)
    s3 = 1 / np.sqrt(3)
    expected = [
        [0, 0, 1],
        [s3, s3, s3],
        [-s3, -s3, -s3],
        [0, -1, 0],
        [0, 0, 0],
        [0, 0, 0],
        [0, 0, 0],
    ]
    np.testing.assert_allclose(n, expected, atol=1e-15)
    # areas by hand: legs 2 and 3; an equilateral triangle of side sqrt2 (sqrt3/4 * 2);
    # legs 2 and 4 in y = 1
    np.testing.assert_allclose(area, [3.0, np.sqrt(3) / 2, np.sqrt(3) / 2, 4.0, 0, 0, 0])
    assert valid.tolist() == [True, True, True, True, False, False, False]


def test_cube_corner_mean_normal_is_the_diagonal():
    import trimesh

    box = trimesh.creation.box()
    cn, _ = corner_normals(box.vertices, box.faces, "mean")
    # every corner of a box touches 3 sides; mean of unit face normals (with 1 or 2
    # triangles per side) is not the diagonal, but the angle-weighted one is (each side
    # contributes pi/2 in total)
    an, _ = corner_normals(box.vertices, box.faces, "angle")
    expected = _unit(np.sign(box.vertices[box.faces]))
    np.testing.assert_allclose(an, expected, atol=1e-12)
    assert np.all(np.isfinite(cn)) and np.allclose(np.linalg.norm(cn, axis=2), 1)


def test_mean_area_angle_weights_differ_as_their_formulas_say():
    # vertex 0 is shared by a big triangle in z = 0 (normal +z, area 8, a right angle at
    # vertex 0) and a small tilted one: edges (-1, -1, 1) and (0, -1, 0) from vertex 0, so
    # normal (1, 0, 1)/sqrt2, area |(1, 0, 1)|/2 = sqrt2/2, angle arccos(1/sqrt3)
    v = np.array([[0, 0, 0], [4, 0, 0], [0, 4, 0], [0, -1, 0], [-1, -1, 1.0]])
    f = np.array([[0, 1, 2], [0, 4, 3]])
    up, tilted = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 1.0]) / np.sqrt(2)
    weights = {
        "mean": (1.0, 1.0),
        "area": (8.0, np.sqrt(2) / 2),
        "angle": (np.pi / 2, np.arccos(1 / np.sqrt(3))),
    }
    got = {}
    for mode, (w0, w1) in weights.items():
        cn, _ = corner_normals(v, f, mode)
        np.testing.assert_allclose(cn[0, 0], _unit(w0 * up + w1 * tilted), atol=1e-12)
        np.testing.assert_allclose(cn[1, 0], cn[0, 0])  # one vertex, one normal
        np.testing.assert_allclose(cn[0, 1], up, atol=1e-12)  # vertex 1: the big face's only
        got[mode] = cn[0, 0]
    # the three rules really differ here (by degrees, not rounding)
    for a, b in (("mean", "area"), ("mean", "angle"), ("area", "angle")):
        assert np.degrees(np.arccos(np.clip(got[a] @ got[b], -1, 1))) > 1.0, (a, b)


def test_welding_makes_split_seams_smooth():
    m = builtin("sphere")
    # split every face corner into its own vertex (like an OBJ with UV seams everywhere)
    v = m.vertices[m.faces].reshape(-1, 3)
    f = np.arange(len(v)).reshape(-1, 3)
    a, _ = corner_normals(m.vertices, m.faces)
    b, _ = corner_normals(v, f)
    np.testing.assert_allclose(a, b, atol=1e-14)
    assert weld(v, f).max() + 1 == len(np.unique(m.faces))


def test_zero_area_faces_take_no_part_and_fallbacks_are_finite():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 2, 2], [2, 2, 2], [3, 3, 3.0]])
    f = np.array([[0, 1, 2], [0, 1, 1], [3, 4, 5]])  # a real face, a repeated-index one, a line
    cn, face = corner_normals(v, f)
    np.testing.assert_allclose(cn[0], [[0, 0, 1]] * 3)
    np.testing.assert_allclose(cn[1], [[0, 0, 1]] * 3)  # borrows its vertices' normals
    assert np.all(np.isfinite(cn)) and np.all(np.isfinite(face))
    np.testing.assert_allclose(np.linalg.norm(cn, axis=2), 1)


def test_two_sided_sheet_falls_back_to_the_face_normal():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]])
    f = np.array([[0, 1, 2], [0, 2, 1]])  # same triangle, both windings: sums cancel
    cn, face = corner_normals(v, f)
    np.testing.assert_allclose(cn[0], [[0, 0, 1]] * 3)
    np.testing.assert_allclose(cn[1], [[0, 0, -1]] * 3)


def test_zigzag_interior_vertex_normals_are_exactly_up():
    m = builtin("zigzag")
    cn, _ = corner_normals(m.vertices, m.faces, "mean")
    x = m.vertices[m.faces][..., 0]
    interior = np.abs(x) < 1.5
    assert interior.sum() > 0
    assert np.array_equal(cn[interior], np.tile([0.0, 0.0, 1.0], (interior.sum(), 1)))


def _sine_edge():
    x = np.array([-1.0, 1.0])
    p = np.stack([x, 0 * x, np.sin(x)], axis=1)
    n = _unit(np.stack([-np.cos(x), 0 * x, np.ones(2)], axis=1))
    return p, n


def test_hermite_midpoint_on_sine_matches_the_spec_numbers():
    p, n = _sine_edge()
    e = p[1] - p[0]
    assert not arch_test(n[0], n[1], e)  # serpentine
    m, ok = hermite_midpoint(n[0], n[1], e)
    assert ok
    np.testing.assert_allclose(m, [-0.715, 0, 0.699], atol=6e-4)
    lin, _ = linear_midpoint(n[0], n[1])
    np.testing.assert_allclose(lin, [-0.475, 0, 0.880], atol=6e-4)
    true = _unit([-np.cos(0.0), 0, 1])
    assert np.dot(m, true) > np.dot(lin, true)


def test_hermite_equals_linear_on_a_circle_arc():
    t = np.linspace(0.1, 2.5, 7)
    for a, b in zip(t[:-1], t[1:], strict=True):
        p = np.array([[np.cos(a), np.sin(a), 0], [np.cos(b), np.sin(b), 0]])
        m, ok = hermite_midpoint(p[0], p[1], p[1] - p[0])
        lin, _ = linear_midpoint(p[0], p[1])
        assert ok and arch_test(p[0], p[1], p[1] - p[0])
        np.testing.assert_allclose(m, lin, atol=1e-12)


def test_arch_test_is_the_papers_and_symmetric():
    rng = np.random.default_rng(1)
    ni, nj = _unit(rng.normal(size=(500, 3))), _unit(rng.normal(size=(500, 3)))
    e = rng.normal(size=(500, 3))
    a, b = np.einsum("ij,ij->i", ni, e), np.einsum("ij,ij->i", nj, -e)
    expected = ((a >= 0) & (b >= 0)) | ((a <= 0) & (b <= 0))
    assert np.array_equal(arch_test(ni, nj, e), expected)
    assert np.array_equal(arch_test(nj, ni, -e), expected)
    # |x| < 1e-9 |E| counts as zero: a tiny negative is "0", so (0, +) is arch-type
    n0 = _unit([1e-12, 0, 1.0])
    assert arch_test(n0, _unit([-1, 0, 1.0]), np.array([-1.0, 0, 0]))


def test_midpoint_normal_is_the_same_from_either_end():
    m = load_mesh(EXAMPLES / "bunny.obj")
    cn, face = corner_normals(m.vertices, m.faces)
    tri = m.vertices[m.faces]
    ni, nj = cn[:, [1, 2, 0]], cn[:, [2, 0, 1]]
    e = tri[:, [2, 0, 1]] - tri[:, [1, 2, 0]]
    h1, _ = hermite_midpoint(ni, nj, e)
    h2, _ = hermite_midpoint(nj, ni, -e)
    np.testing.assert_allclose(h1, h2, atol=1e-14)
    assert np.array_equal(arch_test(ni, nj, e), arch_test(nj, ni, -e))


def test_degenerate_midpoints_fall_back_without_nan():
    tri = np.array([[[0, 0, 0], [1, 0, 0], [1, 0, 0]]], float)  # a zero-length edge
    n = np.array([[[0, 0, 1], [1, 0, 0], [-1, 0, 0]]], float)  # antiparallel n1, n2
    face = np.array([[0, 1, 0.0]])
    for mode in ("adaptive", "linear", "quadratic"):
        mid, _ = midpoint_normals(tri, n, face, mode)
        assert np.all(np.isfinite(mid))
        np.testing.assert_allclose(mid[0, 0], face[0])  # n1 + n2 = 0 -> face normal
        np.testing.assert_allclose(np.linalg.norm(mid, axis=2), 1)


def test_midpoint_modes():
    p, n = _sine_edge()
    tri = np.array([[p[0], p[1], [0, 1, 0]]])
    cn = np.array([[n[0], n[1], [0, 0, 1]]])
    face = np.array([[0, 0, 1.0]])
    lin, s_lin = midpoint_normals(tri, cn, face, "linear")
    quad, s_quad = midpoint_normals(tri, cn, face, "quadratic")
    ad, s_ad = midpoint_normals(tri, cn, face, "adaptive")
    assert not s_lin.any() and s_quad.all()
    assert s_ad[0, 2]  # edge P0P1 is the serpentine sine edge
    np.testing.assert_allclose(ad[0, 2], quad[0, 2])
    np.testing.assert_allclose(lin[0, 2], [-0.4754, 0, 0.8798], atol=1e-4)


KEYPOINT_BARY = np.array(
    [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0.5, 0.5], [0.5, 0, 0.5], [0.5, 0.5, 0]]
)


def test_equation_1_interpolates_all_six_samples():
    rng = np.random.default_rng(2)
    c = rng.normal(size=(100, 6))
    C = control_values(c)
    np.testing.assert_allclose(C[:, 3], 4 * c[:, 3] - c[:, 1] - c[:, 2])
    np.testing.assert_allclose(C[:, 4], 4 * c[:, 4] - c[:, 2] - c[:, 0])
    np.testing.assert_allclose(C[:, 5], 4 * c[:, 5] - c[:, 0] - c[:, 1])
    for k, b in enumerate(KEYPOINT_BARY):
        np.testing.assert_allclose(evaluate(C, np.broadcast_to(b, (100, 3))), c[:, k], atol=1e-12)


def test_equation_1_reproduces_a_quadratic_exactly():
    def f(b):
        return 0.3 + b[..., 0] - 2 * b[..., 1] ** 2 + 0.7 * b[..., 0] * b[..., 2]

    C = control_values(f(KEYPOINT_BARY))
    rng = np.random.default_rng(3)
    b = rng.dirichlet([1, 1, 1], size=1000)
    np.testing.assert_allclose(evaluate(C, b), f(b), atol=1e-12)


def test_bernstein_points_bound_b_over_the_triangle():
    rng = np.random.default_rng(4)
    C = rng.normal(size=(300, 6)) * 3
    P = bernstein_points(C)
    np.testing.assert_allclose(P[:, 3:], C[:, 3:] / 2)
    b = rng.dirichlet([1, 1, 1], size=2000)
    B = evaluate(C[:, None, :], b[None])  # (300, 2000)
    assert np.all(B <= P.max(axis=1, keepdims=True) + 1e-12)
    assert np.all(B >= P.min(axis=1, keepdims=True) - 1e-12)


def test_keypoint_positions_are_vertices_then_edge_midpoints():
    tri = np.array([[[0, 0, 0], [2, 0, 0], [0, 4, 0]]], float)
    kp = keypoint_positions(tri)
    np.testing.assert_allclose(kp[0, 3:], [[1, 2, 0], [0, 2, 0], [1, 0, 0]])


def _midpoints_as_the_spec_says(tri, cn):
    """SPEC §1's edge-midpoint normals written out again from its text: the arch test,
    then linear or the Hermite rule; and a mask of the edges where no fallback applies."""

    def dot(a, b):
        return np.einsum("...k,...k->...", a, b)

    i, j = [1, 2, 0], [2, 0, 1]  # edges (P1,P2), (P2,P0), (P0,P1)
    E = tri[:, j] - tri[:, i]
    ni, nj = cn[:, i], cn[:, j]
    tol = 1e-9 * np.linalg.norm(E, axis=-1)
    a, b = dot(ni, E), dot(nj, -E)
    a, b = np.where(np.abs(a) < tol, 0, a), np.where(np.abs(b) < tol, 0, b)
    arch = ((a >= 0) & (b >= 0)) | ((a <= 0) & (b <= 0))
    s = ni + nj
    Ti = E - dot(E, ni)[..., None] * ni
    Tj = E - dot(E, nj)[..., None] * nj
    D = 1.5 * E - 0.25 * (Ti + Tj)
    Dn = np.linalg.norm(D, axis=-1)
    Dh = D / np.where(Dn > 0, Dn, 1)[..., None]
    m = s - dot(s, Dh)[..., None] * Dh
    plain = (np.linalg.norm(s, axis=-1) > 1e-6) & (Dn > 1e-9) & (dot(E, E) > 0)
    plain &= arch | (np.linalg.norm(m, axis=-1) > 1e-6)
    return np.where(arch[..., None], _unit(s), _unit(m)), plain


@pytest.mark.parametrize("name", ["bunny", "teapot"])
def test_setup_on_real_meshes_is_what_the_spec_says(name):
    """Corner normals: trimesh's own angle-weighted vertex normals; midpoint normals: the
    arch test and the two rules written out from SPEC §1; all finite and unit."""
    import trimesh

    m = load_mesh(EXAMPLES / f"{name}.obj")
    tm = trimesh.Trimesh(m.vertices, m.faces, process=False)
    tm.merge_vertices()  # welded by position, as glshade does, before the normals
    cn, face = corner_normals(tm.vertices, tm.faces, "angle")
    valid = tm.area_faces > 1e-12 * tm.area
    np.testing.assert_allclose(cn[valid], tm.vertex_normals[tm.faces][valid], atol=1e-9)
    kn = keypoint_normals(tm.vertices[tm.faces], cn, face)
    assert kn.shape == (len(tm.faces), 6, 3) and np.all(np.isfinite(kn))
    np.testing.assert_allclose(np.linalg.norm(kn, axis=2), 1, atol=1e-12)
    np.testing.assert_array_equal(kn[:, :3], cn)
    expected, plain = _midpoints_as_the_spec_says(tm.vertices[tm.faces], cn)
    assert plain.mean() > 0.99
    np.testing.assert_allclose(kn[:, 3:][plain], expected[plain], atol=1e-9)
