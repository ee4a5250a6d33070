"""Methods from the literature beyond the seed paper: ``pn-triangles`` (Vlachos et al.'s
quadratic normal field) and ``bishop-weimer`` (Bishop & Weimer's Taylor-expanded Phong).

Their formulas are checked on their own (analytic properties: the reflection that makes
the PN edge normal, the order of the Taylor expansion), then the GPU against each
method's float64 numpy evaluation at the same pixel centres, on meshes full of
inflections and with point lights and a perspective eye.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import LIGHTS, ORTHO, PERSP, SHINY

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin, cpu
from glshade.meshes.mesh import Mesh
from glshade.methods import get_method, method_names
from glshade.methods.bishop_weimer import (
    CENTROID,
    KEYPOINTS,
    corner_dots,
    keypoint_samples,
    taylor_at,
    taylor_terms,
)
from glshade.methods.pn_triangles import edge_normal_rows, edge_normals
from glshade.tools.cli import main

MATTE = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.9, specular=0.0)


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _scene(method, mesh, camera=PERSP, material=SHINY, lights=LIGHTS, **render):
    settings = RenderSettings(method=method, size=(64, 64), samples=0, **render)
    return Scene((SceneMesh(mesh, material=material),), lights, camera, settings)


def _gpu_vs_numpy(renderer, scene) -> float:
    """max |GPU - numpy| over the pixels both give to the same triangle (the two
    rasterizers may split an edge pixel differently, and bishop-weimer is discontinuous
    across edges, so a pixel only counts where both saw the same triangle)."""
    res = renderer.render(scene, outputs="color,triangle,mask")
    ref = cpu.render(scene)
    sure = ~ref.ambiguous
    np.testing.assert_array_equal(res.outputs["mask"][sure], ref.covered[sure])
    same = sure & ref.covered & (res.outputs["triangle"] == ref.tri)
    assert same.sum() > 0.9 * (sure & ref.covered).sum() > 500
    assert np.isfinite(res.color).all()
    return float(np.abs(res.color[..., :3] - ref.color[..., :3])[same].max())


def test_both_are_builtin_and_listed():
    names = method_names(builtin=True)
    assert {"pn-triangles", "bishop-weimer"} <= set(names)
    for name in ("pn-triangles", "bishop-weimer"):
        m = get_method(name)
        assert m.origin == "builtin" and m.evaluate is not None


# -- pn-triangles -------------------------------------------------------------------------


def test_pn_edge_normal_is_ni_plus_nj_reflected_across_the_plane_normal_to_the_edge():
    rng = np.random.default_rng(3)
    tris = rng.normal(size=(50, 3, 3))
    n = _unit(rng.normal(size=(50, 3, 3)))
    face = _unit(rng.normal(size=(50, 3)))
    got = edge_normals(tris, n, face)
    for e, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        E = tris[:, j] - tris[:, i]
        s = n[:, i] + n[:, j]
        want = s - 2 * (np.einsum("mk,mk->m", s, _unit(E)))[:, None] * _unit(E)
        np.testing.assert_allclose(got[:, e], _unit(want), atol=1e-12)
        # a reflection: E.n_ij = -E.s / |s|, and the tangential part is kept
        np.testing.assert_allclose(
            np.einsum("mk,mk->m", got[:, e], E),
            -np.einsum("mk,mk->m", s, E) / np.linalg.norm(s, axis=1),
            atol=1e-12,
        )
    # the edge taken from the other end gives the same normal (shared edges agree)
    swapped = edge_normals(tris[:, [0, 2, 1]], n[:, [0, 2, 1]], face)
    np.testing.assert_allclose(swapped[:, 0], got[:, 0], atol=1e-12)


def test_pn_edge_normal_on_a_sphere_is_the_exact_normal_at_the_arc_midpoint():
    # points on the unit sphere with their exact normals: E.(Ni + Nj) = |Pj|² - |Pi|² = 0
    rng = np.random.default_rng(5)
    P = _unit(rng.normal(size=(20, 3, 3)))
    got = edge_normals(P, P, _unit(P.mean(axis=1)))
    for e, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        np.testing.assert_allclose(got[:, e], _unit(P[:, i] + P[:, j]), atol=1e-12)


def test_pn_edge_normal_of_an_s_curve_leans_toward_the_true_normal():
    # z = sin(x) between x = -1 and 1: equal end normals (-cos 1, 0, 1)/|.|, the chord rises
    # with slope sin(1); reflected across the plane normal to the chord
    n = _unit([-np.cos(1.0), 0.0, 1.0])
    E = np.array([2.0, 0.0, 2 * np.sin(1.0)])
    tris = np.array([[[-1, 0, -np.sin(1.0)], [1, 0, np.sin(1.0)], [0, 1, 0]]])
    normals = np.array([[n, n, [0, 0, 1.0]]])
    got = edge_normals(tris, normals, np.array([[0, 0, 1.0]]))[0, 2]  # edge P0P1
    d = _unit(E)
    want = _unit(2 * n - 2 * (2 * n @ d) * d)
    np.testing.assert_allclose(got, want, atol=1e-12)
    # the field at the edge midpoint (N0 + N1 + n_01) / 4 leans toward the true normal
    # there, (-1, 0, 1)/sqrt(2) (slope cos 0 = 1), past the linear rule's (-0.475, 0, 0.880)
    mid = _unit(2 * n + got)
    true = _unit([-1.0, 0.0, 1.0])
    assert np.arccos(mid @ true) < np.arccos(_unit(2 * n) @ true)


def test_pn_setup_rows_equal_the_triangle_major_edge_normals():
    rng = np.random.default_rng(8)
    tris = rng.normal(size=(40, 3, 3))
    tris[0, 1] = tris[0, 0]  # a collapsed edge
    n = _unit(rng.normal(size=(40, 3, 3)))
    n[1, 1] = -n[1, 0]  # opposite normals on an edge
    face = _unit(rng.normal(size=(40, 3)))
    rows = edge_normal_rows(tris.transpose(2, 1, 0), n.transpose(2, 1, 0), face.T)
    np.testing.assert_allclose(rows.transpose(2, 0, 1), edge_normals(tris, n, face), atol=1e-12)


def test_pn_degenerate_edges_stay_finite_and_unit():
    n = _unit(np.array([[[0, 0, 1.0], [0, 0, -1.0], [1, 0, 0]]]))
    tris = np.array([[[0, 0, 0.0], [0, 0, 0.0], [1, 0, 0]]])  # P0 = P1, N0 = -N1
    face = np.array([[0, 1.0, 0]])
    got = edge_normals(tris, n, face)
    assert np.isfinite(got).all()
    np.testing.assert_allclose(np.linalg.norm(got, axis=-1), 1.0)
    np.testing.assert_array_equal(got[0, 2], face[0])  # opposite normals: the face's


@pytest.mark.parametrize("mesh", ["wave", "torus", "zigzag"])
@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
def test_pn_triangles_equals_numpy_at_pixel_centres(glshade_gl, mesh, camera):
    assert _gpu_vs_numpy(glshade_gl, _scene("pn-triangles", builtin(mesh), camera)) < 1e-4


def test_pn_triangles_follows_the_inflections_of_the_wave_better_than_phong(glshade_gl):
    """The wave is all inflections, where the reflected edge normals bend the field the
    way the surface bends and Phong's linear mix cannot: nearer the analytic reference."""
    mesh = builtin("wave")
    err = {}
    ref = glshade_gl.render(_scene("reference", mesh, ORTHO))
    for m in ("phong", "pn-triangles"):
        img = glshade_gl.render(_scene(m, mesh, ORTHO))
        both = img.mask & ref.mask
        err[m] = float(np.sqrt(np.mean((img.color - ref.color)[both][:, :3] ** 2)))
    assert err["pn-triangles"] < err["phong"]


# -- bishop-weimer -----------------------------------------------------------------------


def _phong_cosine(n, D, b):
    N = np.einsum("k,mkc->mc", b, n)
    return np.einsum("mc,mc->m", N, D) / np.linalg.norm(N, axis=1)


def test_bishop_weimer_taylor_is_exact_at_the_centroid_and_third_order_around_it():
    rng = np.random.default_rng(11)
    n = _unit(np.array([0, 0, 1.0]) + 0.5 * rng.normal(size=(40, 3, 3)))
    D = _unit(rng.normal(size=(40, 3)))
    face = _unit(n.mean(axis=1))
    terms = taylor_terms(n, D, face)
    idx = np.arange(40)
    at_c = taylor_at(terms, np.tile(CENTROID, (40, 1)), idx)
    np.testing.assert_allclose(at_c, _phong_cosine(n, D, CENTROID), atol=1e-13)
    u = np.array([0.7, -0.2, -0.5])  # in the plane: sums to 0
    errs = []
    for t in (0.02, 0.01):
        b = CENTROID + t * u
        errs.append(np.abs(taylor_at(terms, np.tile(b, (40, 1)), idx) - _phong_cosine(n, D, b)))
    ratio = errs[0] / errs[1]
    assert np.median(ratio) == pytest.approx(8.0, rel=0.1)  # halving t: error / 8


def test_bishop_weimer_drifts_at_the_corners_where_walia_singh_is_exact():
    rng = np.random.default_rng(2)
    n = _unit(np.array([0, 0, 1.0]) + 0.6 * rng.normal(size=(30, 3, 3)))
    D = _unit(np.array([0.3, 0.2, 1.0]))[None].repeat(30, 0)
    terms = taylor_terms(n, D, _unit(n.mean(axis=1)))
    corner = np.array([1.0, 0, 0])
    drift = np.abs(taylor_at(terms, np.tile(corner, (30, 1)), np.arange(30)) - (n[:, 0] @ D[0]))
    assert drift.max() > 1e-2


def test_bishop_weimer_cancelling_normals_fall_back_to_the_face_normal():
    c, s = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    n = np.array([[[1.0, 0, 0], [c, s, 0], [c, -s, 0]]])  # they sum to 0
    face = np.array([[0, 0, 1.0]])
    f0, g, G = taylor_terms(n, np.array([[0.6, 0, 0.8]]), face)
    np.testing.assert_allclose(f0, [0.8])
    assert not g.any() and not G.any()


def test_bishop_weimer_setup_rows_are_the_expansion_at_the_keypoints():
    """The setup's row form (corner and midpoint offsets folded into a, q, α, β) against
    the matrix form f0 + g.δ + δᵀGδ at the six keypoints, cancelling normals included."""
    rng = np.random.default_rng(4)
    n = _unit(np.array([0, 0, 1.0]) + 0.7 * rng.normal(size=(60, 3, 3)))
    c, s = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    n[0] = [[1.0, 0, 0], [c, s, 0], [c, -s, 0]]
    face = _unit(n.mean(axis=1) + [0, 0, 1e-3])
    for D in (_unit(np.array([0.2, -0.4, 1.0])), _unit(rng.normal(size=(60, 3)))):
        want = taylor_at(taylor_terms(n, D, face), KEYPOINTS)  # (m, 6)
        nt = np.ascontiguousarray(n.transpose(1, 2, 0))
        out = np.empty((6, 60))
        keypoint_samples(nt, corner_dots(nt), D.T if D.ndim == 2 else D, face.T, out)
        np.testing.assert_allclose(out.T, want, rtol=1e-9, atol=1e-9)
        assert out[0, 0] == pytest.approx(face[0] @ (D[0] if D.ndim == 2 else D))


@pytest.mark.parametrize("mesh", ["wave", "torus", "icosphere"])
@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
@pytest.mark.parametrize("material", [SHINY, MATTE], ids=["shiny", "matte"])
def test_bishop_weimer_equals_numpy_at_pixel_centres(glshade_gl, mesh, camera, material):
    scene = _scene("bishop-weimer", builtin(mesh), camera, material)
    assert _gpu_vs_numpy(glshade_gl, scene) < 1e-4


FOUR_LIGHTS = (
    Light(direction=(-1.0, -1.0, -1.0), intensity=0.4),
    Light(direction=(1.0, -0.3, -1.0), intensity=0.3),
    Light("point", position=(0.0, 3.0, 2.0), intensity=0.3),
    Light("point", position=(-2.0, -1.0, 3.0), color=(1.0, 0.5, 0.2)),
)


@pytest.mark.parametrize("mesh", ["torus", "icosphere"])
def test_bishop_weimer_equals_numpy_under_four_lights(glshade_gl, mesh):
    # lights grazing many triangles, where the (d > 0) gate reads a dark triangle (no
    # positive Bernstein point of T_L) as having no highlight, in the shader and in numpy
    scene = _scene("bishop-weimer", builtin(mesh), ORTHO, SHINY, FOUR_LIGHTS)
    assert _gpu_vs_numpy(glshade_gl, scene) < 1e-4


def test_bishop_weimer_screen_barycentrics_equal_numpy(glshade_gl):
    scene = _scene("bishop-weimer", builtin("wave"), PERSP, barycentrics="screen")
    assert _gpu_vs_numpy(glshade_gl, scene) < 1e-4


def test_bishop_weimer_relight_and_camera_move_equal_fresh_renders(glshade_gl):
    r = glshade_gl
    scene = _scene("bishop-weimer", builtin("torus"), PERSP)
    moved = (Light(direction=(1, -0.5, -1)), LIGHTS[1])
    other = Camera("perspective", eye=(2.0, 1.0, 3.0), fov=38)
    with r.prepare(scene) as p:
        r.relight(p, moved)
        r.draw(p)
        relit = r.read(p).color
        r.set_camera(p, other)
        r.draw(p)
        both = r.read(p).color
    fresh = r.render(Scene(scene.meshes, moved, scene.camera, scene.render)).color
    assert np.array_equal(relit, fresh)
    assert np.array_equal(both, r.render(Scene(scene.meshes, moved, other, scene.render)).color)
    assert not np.array_equal(relit, r.render(scene).color)


def test_bishop_weimer_is_phong_on_a_flat_mesh(glshade_gl):
    """Every vertex normal equal (a plane, directional light, orthographic eye): the
    cosines are constant, their expansion too, and the method is phong."""
    zigzag = builtin("zigzag")
    plane = Mesh(zigzag.vertices * [1.0, 1.0, 0.0], zigzag.faces)  # flattened to z = 0
    flat = Scene(
        (SceneMesh(plane, material=SHINY),),
        (Light(direction=(-0.3, -0.2, -1)),),
        ORTHO,
        RenderSettings(method="bishop-weimer", size=(64, 64), samples=0),
    )
    bw = glshade_gl.render(flat)
    phong = glshade_gl.render(flat.with_render(method="phong"))
    both = bw.mask & phong.mask
    assert both.sum() > 500
    assert np.abs(bw.color - phong.color)[both].max() < 1e-5


def test_compare_runs_the_literature_methods_against_reference(tmp_path, capsys):
    out = tmp_path / "grid.png"
    argv = ["compare", "--builtin", "wave", "--size", "48x48", "-o", str(out)]
    argv += ["--methods", "phong,pn-triangles,bishop-weimer,walia-singh", "--against", "reference"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    for m in ("phong", "pn-triangles", "bishop-weimer", "walia-singh"):
        assert f"{m} " in text and "vs reference" in text
    assert out.stat().st_size > 1000
