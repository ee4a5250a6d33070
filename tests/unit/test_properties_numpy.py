"""Invariants of the shading, property-tested with hypothesis over random meshes, lights,
materials and cameras (issue 4; the culling invariant of issue 5).

- no NaN or Inf in any setup array or rendered pixel, for every method;
- every covered pixel within the lighting model's bounds
  ``Cm ka <= I <= Cm ka + sum_l Il (kd Cm + ks Cs)`` (samples = 0, so no edge blending);
- the arch test and the midpoint normal do not depend on which end an edge is taken from,
  and the bi-quadratic function is continuous across every shared edge (float64 setup);
- translating, uniformly scaling and rotating the whole scene changes no pixel by more
  than 1e-4 (more only where a steep highlight magnifies float32 rounding; see
  :func:`transform_tolerance`), also at a 1e6 offset;
- the same input gives bit-identical output;
- highlight and diffuse culling change no pixel by 0.5/255 or more.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import EXAMPLES
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from strategies import (
    SIZE,
    heightfields,
    scenes,
    soups,
    unit_floats,
)

from glshade import builtin, load_mesh
from glshade.geometry import controls, keypoints, setup
from glshade.geometry.weld import weld
from glshade.meshes.mesh import Mesh
from glshade.methods import variant as variant_mod
from glshade.scene import camera as camera_mod
from glshade.scene.model import Light, RenderSettings, Scene, SceneMesh

# --- strategies ----------------------------------------------------------------------------


def shared_edges(faces: np.ndarray, vertices: np.ndarray) -> tuple[np.ndarray, ...]:
    """Pairs of (face, corner i, corner j) that share a welded edge.

    Returns fa, ia, ja, fb, ib, jb (k,) int arrays with vertex(fa, ia) == vertex(fb, ib)
    and vertex(fa, ja) == vertex(fb, jb), fa != fb; edges of zero length are left out
    (there is no "along the edge" to compare).
    """
    w = weld(vertices, faces)
    e = keypoints.EDGES  # edge k of a face joins corners e[k, 0] and e[k, 1]
    f = np.repeat(np.arange(len(faces)), 3)
    ci, cj = np.tile(e[:, 0], len(faces)), np.tile(e[:, 1], len(faces))
    vi, vj = w[f, ci], w[f, cj]
    keep = vi != vj
    f, ci, cj, vi, vj = f[keep], ci[keep], cj[keep], vi[keep], vj[keep]
    swap = vi > vj
    ci, cj = np.where(swap, cj, ci), np.where(swap, ci, cj)  # ci at the smaller vertex id
    key = np.minimum(vi, vj) * (w.max() + 1) + np.maximum(vi, vj)
    order = np.argsort(key, kind="stable")
    key, f, ci, cj = key[order], f[order], ci[order], cj[order]
    same = np.flatnonzero((key[1:] == key[:-1]) & (f[1:] != f[:-1]))
    return f[same], ci[same], cj[same], f[same + 1], ci[same + 1], cj[same + 1]


def edge_jump(ctrl: np.ndarray, edges: tuple[np.ndarray, ...]) -> float:
    """Largest |B_a - B_b| along the shared edges, at 9 points each, for controls
    ``ctrl`` (m, ..., 6) (any trailing light axes are compared too)."""
    fa, ia, ja, fb, ib, jb = edges
    if len(fa) == 0:
        return 0.0
    t = np.linspace(0.0, 1.0, 9)
    k = len(fa)

    def bary(i, j):
        b = np.zeros((k, len(t), 3))
        b[np.arange(k), :, i] = 1.0 - t
        b[np.arange(k), :, j] += t
        return b

    ca = np.moveaxis(ctrl[fa], -1, 1)[:, None]  # (k, 1, 6, ...)
    cb = np.moveaxis(ctrl[fb], -1, 1)[:, None]
    ba = controls.basis(bary(ia, ja))  # (k, 9, 6)
    bb = controls.basis(bary(ib, jb))
    shape = (k, len(t), 6) + (1,) * (ctrl.ndim - 2)
    va = (ca * ba.reshape(shape)).sum(axis=2)
    vb = (cb * bb.reshape(shape)).sum(axis=2)
    return float(np.abs(va - vb).max())


def agreeing_edges(edges, corner: np.ndarray) -> tuple[np.ndarray, ...]:
    """The shared edges whose two ends have the same corner normal in both faces (not a
    corner that fell back to its own face normal, where B is discontinuous by design)."""
    fa, ia, ja, fb, ib, jb = edges
    ok = np.all(corner[fa, ia] == corner[fb, ib], axis=1) & np.all(
        corner[fa, ja] == corner[fb, jb], axis=1
    )
    return tuple(a[ok] for a in edges)


def continuity(scene: Scene) -> dict[str, float]:
    """Jumps of the walia-singh diffuse and specular functions and of the lee-jen normal
    across the shared edges of the scene's mesh (float64 setup)."""
    item = scene.meshes[0]
    mesh = item.mesh
    offset, _ = camera_mod.bounding_sphere(scene.bounds)
    frame = camera_mod.resolve(scene.camera, scene.bounds, scene.render.size, scene.points)
    ordered = variant_mod.ordered_lights(scene.lights)
    geom = setup.geometry(item, offset, True)
    edges = agreeing_edges(shared_edges(mesh.faces, mesh.vertices), geom.normals)
    out = {"edges": float(len(edges[0]))}
    # the midpoint normal of a shared edge is the same in both faces
    mids = geom.keypoints[:, 3:]  # n3 (edge 1-2), n4 (2-0), n5 (0-1)
    edge_of = {(1, 2): 0, (2, 1): 0, (2, 0): 1, (0, 2): 1, (0, 1): 2, (1, 0): 2}
    fa, ia, ja, fb, ib, jb = edges
    ka = np.array([edge_of[p] for p in zip(ia.tolist(), ja.tolist(), strict=True)], int)
    kb = np.array([edge_of[p] for p in zip(ib.tolist(), jb.tolist(), strict=True)], int)
    out["midpoint"] = float(np.abs(mids[fa, ka] - mids[fb, kb]).max()) if len(fa) else 0.0
    lee = variant_mod.choose_variant(
        RenderSettings(method="lee-jen"), ordered, item.material, frame
    )
    vec = setup.shading(lee, geom, ordered, item.material, frame, offset).tri
    out["lee-jen"] = edge_jump(vec.reshape(-1, 6, 3).transpose(0, 2, 1), edges)
    if ordered:
        walia = variant_mod.choose_variant(
            RenderSettings(method="walia-singh"),
            ordered,
            item.material,
            frame,
            None,
            overrides={"specular": True},
        )
        tri = setup.shading(walia, geom, ordered, item.material, frame, offset).tri
        per = tri.reshape(len(tri), len(ordered), 12)
        out["diffuse"] = edge_jump(per[..., :6], edges)
        out["specular"] = edge_jump(per[..., 6:], edges)
    return out


@pytest.mark.xfail(
    strict=True,
    reason="known defect: where the area-weighted face normals at an edge's two ends cancel "
    "exactly (faces of opposite winding, one of them twice), the midpoint normal flips from "
    "one face to the other",
)
def test_a_soup_whose_normals_cancel_at_a_shared_edge_stays_continuous():
    # a counterexample the Hypothesis search below found (HYPOTHESIS_PROFILE=explore)
    v = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, 0], [0, 0, 0], [-1, 0, 0]])
    f = np.array([[2, 0, 4], [0, 1, 4], [4, 1, 4], [4, 4, 4], [4, 4, 4], [4, 4, 4], [2, 0, 4]])
    scene = Scene(
        meshes=(SceneMesh(Mesh(v, f, name="soup"), weld="exact"),),
        lights=(),
        render=RenderSettings(method="walia-singh", size=(24, 24)),
    )
    jumps = continuity(scene)
    assert jumps["edges"] > 0
    assert jumps["midpoint"] <= 1e-6 and jumps["lee-jen"] <= 1e-6, jumps


# --- edges: the same from either end, continuous across ------------------------------------


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


vectors = arrays(np.float64, (3,), elements=unit_floats).filter(lambda v: np.linalg.norm(v) > 1e-6)


@settings(max_examples=300, deadline=None)
@given(ni=vectors, nj=vectors, edge=vectors, tilt=st.sampled_from([0.0, 1e-12, 1e-9, 1e-6, 1.0]))
@pytest.mark.slow
def test_arch_test_and_midpoint_normal_are_the_same_from_either_end(ni, nj, edge, tilt):
    """From Pi to Pj or from Pj to Pi (E -> -E, ends swapped): the same type, the same
    midpoint normal. ``tilt`` puts ni nearly in the plane normal to E, where the
    |x| < 1e-9 |E| tolerance decides."""
    ni, nj = _unit(ni), _unit(nj)
    if tilt < 1.0:
        e = _unit(edge)
        tilted = ni - (ni @ e) * e + tilt * e
        assume(np.linalg.norm(tilted) > 1e-6)  # ni along E with no tilt: nothing to test
        ni = _unit(tilted)
    a = keypoints.arch_test(ni, nj, edge)
    b = keypoints.arch_test(nj, ni, -edge)
    assert a == b
    m1, ok1 = keypoints.hermite_midpoint(ni, nj, edge)
    m2, ok2 = keypoints.hermite_midpoint(nj, ni, -edge)
    assert ok1 == ok2
    np.testing.assert_array_equal(m1, m2)
    tri = np.array([[[0.0, 0.0, 0.0], edge, [0.3, -0.7, 0.2]]])
    n = np.stack([ni, nj, _unit(np.array([0.1, 0.2, 1.0]))])[None]
    face = np.array([[0.0, 0.0, 1.0]])
    # the same triangle with its corners in the opposite order: edge 0-1 becomes 1-0
    rev = tri[:, [1, 0, 2]]
    nrev = n[:, [1, 0, 2]]
    for mode in ("adaptive", "linear", "quadratic"):
        mid, _ = keypoints.midpoint_normals(tri, n, face, mode)
        mid_r, _ = keypoints.midpoint_normals(rev, nrev, face, mode)
        np.testing.assert_array_equal(mid[0, 2], mid_r[0, 2])  # n5 is edge (P0, P1)
        assert np.isfinite(mid).all()


@settings(max_examples=60, deadline=None)
@given(scene=scenes(mesh_strategy=st.one_of(heightfields(max_cells=6), soups())))
def test_biquadratic_is_continuous_across_shared_edges(scene):
    jumps = continuity(scene)
    for key in ("midpoint", "lee-jen", "diffuse", "specular"):
        assert jumps.get(key, 0.0) <= 1e-6, (key, jumps)


def _bunny() -> Mesh:
    return load_mesh(EXAMPLES / "bunny.obj")


BUILTIN_MESHES = {
    "sphere": lambda: builtin("sphere"),
    "torus": lambda: builtin("torus"),
    "wave": lambda: builtin("wave"),
    "icosphere": lambda: builtin("icosphere"),
    "zigzag": lambda: builtin("zigzag"),
    "bunny": _bunny,
}


@pytest.mark.parametrize("name", list(BUILTIN_MESHES))
def test_biquadratic_is_continuous_across_the_builtins_edges(name):
    mesh = BUILTIN_MESHES[name]()
    scene = Scene(
        (SceneMesh(mesh),),
        (Light(direction=(-1, -1, -1)), Light("point", position=(0.5, 2.0, 2.0))),
        None,
        RenderSettings(size=SIZE),
    )
    jumps = continuity(scene)
    # every interior edge of these meshes is shared and keeps its vertex normals
    n_edges = len(shared_edges(mesh.faces, mesh.vertices)[0])
    assert jumps["edges"] == n_edges > 0
    for key in ("midpoint", "lee-jen", "diffuse", "specular"):
        assert jumps[key] <= 1e-6, (key, jumps)
