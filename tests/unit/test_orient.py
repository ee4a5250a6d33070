"""orient_faces: consistent meshes come back as they are (one sort of the directed edges),
flipped faces are repaired per surface, and edges of three faces join nothing."""

from __future__ import annotations

import numpy as np

from glshade.geometry.orient import orient_faces
from glshade.meshes import builtin


def _sphere():
    mesh = builtin("sphere", segments=24, rings=13)
    from glshade.geometry.weld import weld_faces

    return mesh.vertices, mesh.faces, weld_faces(mesh.vertices, mesh.faces)


def _directed_twice(welded: np.ndarray) -> bool:
    a, b = welded.ravel(), np.roll(welded, -1, axis=1).ravel()
    keep = a != b
    key = np.sort(a[keep] * (int(welded.max()) + 1) + b[keep])
    return bool((key[1:] == key[:-1]).any())


def test_a_consistent_mesh_is_returned_itself():
    v, f, w = _sphere()
    assert not _directed_twice(w)
    assert orient_faces(v, f, w) is f


def test_flipped_faces_are_turned_back_on_a_closed_surface():
    v, f, w = _sphere()
    flip = np.random.default_rng(3).random(len(f)) < 0.1
    assert flip.sum() > 10
    bad, bad_w = f.copy(), w.copy()
    bad[flip], bad_w[flip] = f[flip][:, ::-1], w[flip][:, ::-1]
    assert _directed_twice(bad_w)  # the fast path cannot take it: the pairs decide
    np.testing.assert_array_equal(orient_faces(v, bad, bad_w), f)  # all back, outward


def test_an_edge_of_three_faces_joins_nothing():
    # three triangles on the edge 0-1, two of them running 0 -> 1: no pair of faces, so
    # nothing to agree on; the directed edge 0 -> 1 is there twice, so the full path runs
    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1]], float)
    f = np.array([[0, 1, 2], [0, 1, 3], [1, 0, 4]])
    assert _directed_twice(f)
    assert orient_faces(v, f, f) is f
