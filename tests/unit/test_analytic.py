"""Analytic expectations that do not go through the code under test: the exact normals of
the ``wave`` and ``torus`` builtins against their closed forms, and the numpy oracle
(:mod:`glshade.cpu`) against SPEC §2-§3 evaluated by hand (``by_hand``) on scenes whose
every pixel is known. ``tests/gpu/test_analytic_render.py`` holds the GPU to the same
values, so a mistake made alike in the shader and the oracle fails both."""

from __future__ import annotations

import math

import by_hand as bh
import numpy as np
import pytest

from glshade import builtin, cpu
from glshade.geometry.normals import corner_normals

A, K = 0.25, 3.0  # builtin("wave")'s defaults: z = a sin(kx) sin(ky)
R, r = 1.0, 0.35  # builtin("torus")'s defaults: major and minor radius


def _angle(a, b) -> np.ndarray:
    return np.arccos(np.clip(np.sum(bh.unit(a) * bh.unit(b), axis=-1), -1.0, 1.0))


# --- the wave: z = a sin(kx) sin(ky) (SPEC §5) ---------------------------------------------


def test_the_wave_builtin_is_the_height_field_its_analytic_record_names():
    m = builtin("wave")
    assert m.analytic == {"kind": "wave", "amplitude": A, "frequency": K}
    x, y, z = m.vertices.T
    np.testing.assert_allclose(z, A * np.sin(K * x) * np.sin(K * y), atol=1e-15)


# n = (-dz/dx, -dz/dy, 1) / |.|, dz/dx = a k cos(kx) sin(ky), dz/dy = a k sin(kx) cos(ky)
WAVE_POINTS = [
    # kx = pi/4, ky = pi/2: dz/dx = 0.75 cos(pi/4) = 0.75/sqrt(2), dz/dy = 0
    pytest.param((math.pi / 12, math.pi / 6), (-0.75 * math.sqrt(0.5), 0.0, 1.0), id="x-slope"),
    # kx = pi/2, ky = pi/4: dz/dx = 0, dz/dy = 0.75/sqrt(2)
    pytest.param((math.pi / 6, math.pi / 12), (0.0, -0.75 * math.sqrt(0.5), 1.0), id="y-slope"),
    # kx = pi/3, ky = -pi/6: dz/dx = 0.75 (1/2)(-1/2) = -0.1875, dz/dy = 0.75 (3/4) = 0.5625
    pytest.param((math.pi / 9, -math.pi / 18), (0.1875, -0.5625, 1.0), id="both-slopes"),
    # kx = ky = pi/2: a crest, level
    pytest.param((math.pi / 6, math.pi / 6), (0.0, 0.0, 1.0), id="crest"),
]


@pytest.mark.parametrize(("xy", "expected"), WAVE_POINTS)
def test_the_wave_exact_normal_is_its_closed_form(xy, expected):
    x, y = xy
    p = np.array([[x, y, A * math.sin(K * x) * math.sin(K * y)]])
    n = cpu.exact_normal(builtin("wave").analytic, p)
    np.testing.assert_allclose(n[0], bh.unit(expected), atol=1e-15)


def test_the_wave_exact_normal_is_normal_to_the_surface_tangents():
    """Perpendicular to both tangents (1, 0, dz/dx) and (0, 1, dz/dy), the derivatives by
    central differences of the height field itself, and pointing up (+z)."""
    rng = np.random.default_rng(7)
    xy = rng.uniform(-1.0, 1.0, size=(200, 2))

    def z(x, y):
        return A * np.sin(K * x) * np.sin(K * y)

    h = 1e-6
    dzdx = (z(xy[:, 0] + h, xy[:, 1]) - z(xy[:, 0] - h, xy[:, 1])) / (2 * h)
    dzdy = (z(xy[:, 0], xy[:, 1] + h) - z(xy[:, 0], xy[:, 1] - h)) / (2 * h)
    p = np.column_stack([xy, z(xy[:, 0], xy[:, 1])])
    n = cpu.exact_normal({"kind": "wave", "amplitude": A, "frequency": K}, p)
    one, zero = np.ones(len(p)), np.zeros(len(p))
    tx = np.column_stack([one, zero, dzdx])
    ty = np.column_stack([zero, one, dzdy])
    assert np.abs(np.sum(n * tx, axis=1)).max() < 1e-8
    assert np.abs(np.sum(n * ty, axis=1)).max() < 1e-8
    assert (n[:, 2] > 0).all()


# --- the torus: ((R + r cos v) cos u, r sin v, (R + r cos v) sin u) --------------------------


def _torus_point(u, v, t=0.0):
    """The torus point at angles (u, v), moved t along its normal, and that normal
    (cos v cos u, sin v, cos v sin u): the unit vector from the tube's core circle."""
    n = np.stack([np.cos(v) * np.cos(u), np.sin(v), np.cos(v) * np.sin(u)], axis=-1)
    core = np.stack([R * np.cos(u), np.zeros_like(u), R * np.sin(u)], axis=-1)
    return core + (r + t) * n, n


def test_the_torus_builtin_lies_on_the_torus_its_analytic_record_names():
    m = builtin("torus")
    assert m.analytic == {
        "kind": "torus",
        "center": (0.0, 0.0, 0.0),
        "axis": (0.0, 1.0, 0.0),
        "major": R,
        "minor": r,
    }
    x, y, z = m.vertices.T
    np.testing.assert_allclose((np.hypot(x, z) - R) ** 2 + y**2, r**2, atol=1e-14)


TORUS_POINTS = [
    pytest.param((0.0, 0.0), (1.0, 0.0, 0.0), id="outer-equator"),
    pytest.param((math.pi, math.pi), (1.0, 0.0, 0.0), id="inner-equator"),  # towards the axis
    pytest.param((math.pi / 2, math.pi / 2), (0.0, 1.0, 0.0), id="tube-top"),
    pytest.param(
        (math.pi / 4, math.pi / 3),
        (0.5 * math.sqrt(0.5), math.sqrt(3) / 2, 0.5 * math.sqrt(0.5)),
        id="u=pi/4,v=pi/3",
    ),
    pytest.param((-math.pi / 2, -2 * math.pi / 3), (0.0, -math.sqrt(3) / 2, 0.5), id="underside"),
]


@pytest.mark.parametrize("t", [0.0, -0.1 * r, 0.2 * r], ids=["on", "inside", "outside"])
@pytest.mark.parametrize(("uv", "expected"), TORUS_POINTS)
def test_the_torus_exact_normal_is_its_closed_form(uv, expected, t):
    """At the surface point of angles (u, v), and off it along that normal (inside or
    outside the tube, where the interpolated points of a flat-faced mesh lie)."""
    p, n = _torus_point(np.array([uv[0]]), np.array([uv[1]]), t)
    np.testing.assert_allclose(n[0], expected, atol=1e-15)  # the hand values above
    got = cpu.exact_normal(builtin("torus").analytic, p)
    np.testing.assert_allclose(got[0], expected, atol=1e-12)


# --- the meshes' own normals tend to the exact ones -----------------------------------------


@pytest.mark.parametrize(
    ("mesh", "limit"),
    [
        (lambda: builtin("wave", resolution=128), 2e-3),
        (lambda: builtin("torus", segments=192, rings=96), 2e-3),
    ],
    ids=["wave", "torus"],
)
def test_fine_mesh_vertex_normals_tend_to_the_exact_normal(mesh, limit):
    """The angle-weighted vertex normal of a fine tessellation, computed from the
    triangles alone, approaches the exact normal: a sign or axis wrong in the exact
    normal puts them far apart (a flipped dz/dy on the wave: up to 1.1 rad)."""
    m = mesh()
    cn, _ = corner_normals(m.vertices, m.faces, "angle")
    p = m.vertices[m.faces].reshape(-1, 3)
    exact = cpu.exact_normal(m.analytic, p)
    interior = np.ones(len(p), bool)
    if m.analytic["kind"] == "wave":  # border vertices see only one side
        interior = np.all(np.abs(p[:, :2]) < 0.99, axis=1)
    assert _angle(cn.reshape(-1, 3), exact)[interior].max() < limit


# --- the lighting model by hand, on the numpy oracle ---------------------------------------


def _check(case, atol=1e-12):
    found, expected, pixels = case[:3]
    got = cpu.render(found)
    assert pixels.sum() > 300
    assert got.covered[pixels].all()
    err = np.abs(got.color[..., :3] - expected)[pixels]
    assert err.max() <= atol, f"max |oracle - by hand| = {err.max():.3g}"


def test_flat_is_lit_once_at_the_centroid():
    found, expected, pixels = bh.flat_under_a_point_light()
    tri = found.meshes[0].mesh.triangles[0]
    at_corner = bh.model(np.array([0.0, 0.0, 1.0]), tri[0], found.lights, found.meshes[0].material)
    assert np.abs(at_corner - expected[pixels][0]).max() > 0.05  # the case can tell
    _check((found, expected, pixels))


@pytest.mark.parametrize("method", bh.METHODS)
def test_half_intensity_scales_the_diffuse_term_by_half(method):
    _check(bh.half_intensity(method))


@pytest.mark.parametrize("method", bh.METHODS)
def test_no_highlight_where_the_diffuse_term_is_zero(method):
    render = {"diffuse_culling": False} if method == "walia-singh" else {}
    _check(bh.unlit_but_facing_the_half_vector(method, **render))


def test_walia_singh_clamps_after_interpolating_straddling_samples():
    found, expected, pixels, wrong = bh.straddling_specular_samples()
    assert np.abs(wrong - expected)[pixels].max() > 0.02  # the case can tell
    _check((found, expected, pixels))


@pytest.mark.parametrize("method", bh.METHODS)
def test_full_highlight_where_the_normal_is_the_half_vector(method):
    _check(bh.facing_the_half_vector(method))


@pytest.mark.parametrize("method", ["reference", "phong"])
def test_the_highlight_peaks_where_the_normal_is_the_half_vector(method):
    found, peak = bh.sphere_highlight(method, level=2, size=(48, 48))
    got = cpu.render(found)
    bh.assert_peak_at(got.color[..., 0], peak)
