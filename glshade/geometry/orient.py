"""Consistent face winding, repaired per connected component: mesh -> oriented mesh.

Two faces that share an edge agree when they run along it in opposite directions. Each
face f becomes two nodes, "f as stored" (2f) and "f reversed" (2f + 1); an edge between f
and g joins 2f to the node of g that agrees with it, and 2f + 1 to the other. The
connected components of that doubled graph come in pairs, one per orientation of a
surface; every face takes the orientation in the pair's first component, so all faces of
a surface agree. Then a closed surface is turned so that its signed volume is positive
(normals outwards) and an open one so that most of its area keeps the file's winding. A
mesh whose winding is consistent already is returned as it is (only the edge sort runs),
and so is each consistent surface of a mesh whose other surfaces need repair: an
inside-out but consistent surface is the author's choice, not a defect.

Only manifold edges (exactly two faces after welding) join faces: a non-manifold edge says
nothing reliable about orientation. A non-orientable surface (a Moebius strip: both nodes
of a face in one component) is left as stored. Pure numpy; the components are found by
repeated label minimisation with pointer jumping.

:func:`oriented` is the geometry stage's entry: a scene mesh as it is drawn, welded and
re-wound where it orients (the scene itself stays a description).
"""

from __future__ import annotations

import threading
from dataclasses import replace
from weakref import WeakKeyDictionary

import numpy as np

from glshade.geometry.weld import sorted_runs, weld_labels
from glshade.scene.model import SceneMesh

_lock = threading.Lock()
#: each scene mesh's oriented copy (or itself), so that a scene rendered many times
#: welds and re-winds each mesh once
_oriented: WeakKeyDictionary[SceneMesh, SceneMesh] = WeakKeyDictionary()
#: the weld labels (:func:`~glshade.geometry.weld.weld_labels`) found while orienting,
#: per oriented item: the vertex normals group its vertices the same way
_labels: WeakKeyDictionary[SceneMesh, np.ndarray | None] = WeakKeyDictionary()


def oriented(item: SceneMesh) -> SceneMesh:
    """``item`` as the geometry stage draws it: where it orients
    (:attr:`~glshade.scene.model.SceneMesh.orients`), its faces welded with its
    ``weld`` and their winding made consistent (:func:`orient_faces`).

    Returns ``item`` itself when nothing changes, else a copy whose mesh has the re-wound
    faces (its :meth:`~glshade.scene.model.SceneMesh.report` says "repaired"). The result
    is kept per item, so later calls cost nothing.
    """
    if not item.orients or getattr(item, "_reoriented", False):
        return item
    with _lock:
        got = _oriented.get(item)
    if got is not None:
        return got
    mesh = item.mesh
    assert item.weld is not None, "SceneMesh fills a missing weld (by the mesh's source)"
    labels = weld_labels(mesh.vertices, mesh.faces, item.weld)
    welded = mesh.faces if labels is None else labels[mesh.faces]
    faces = orient_faces(mesh.vertices, mesh.faces, welded)
    out = item
    if faces is not mesh.faces:
        out = replace(item, mesh=replace(mesh, faces=faces), given=item.given)
        object.__setattr__(out, "_reoriented", True)
    with _lock:
        _oriented[item] = out
        _labels[out] = labels
    return out


def welded_faces(item: SceneMesh) -> np.ndarray | None:
    """The faces of ``item`` as :func:`oriented` returned it, welded with its ``weld``
    (:func:`~glshade.geometry.weld.weld_faces`) from the labels found while orienting;
    None when it was not oriented here (nothing to reuse)."""
    with _lock:
        if item not in _labels:
            return None
        labels = _labels[item]
    faces = item.mesh.faces
    return faces if labels is None else labels[faces]


def _components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,) int64 the smallest node of each node's connected component (edges a-b)."""
    labels = np.arange(n, dtype=np.int64)
    if not len(a):
        return labels
    while True:  # hook every edge's larger root onto the smaller, then compress fully
        la, lb = labels[a], labels[b]
        if np.array_equal(la, lb):
            return labels
        low = np.minimum(la, lb)
        np.minimum.at(labels, la, low)
        np.minimum.at(labels, lb, low)
        while True:
            nxt = labels[labels]
            if np.array_equal(nxt, labels):
                break
            labels = nxt


def orient_faces(vertices: np.ndarray, faces: np.ndarray, welded: np.ndarray) -> np.ndarray:
    """Faces with the winding made consistent per connected surface.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    welded : (m, 3) int64
        ``faces`` with vertices at one position sharing an index (the normals' weld), so
        that a seam split in the file still joins its two sides.

    Returns
    -------
    (m, 3) int64
        ``faces`` with some rows reversed (``faces`` itself when nothing changes).
    """
    m = len(faces)
    a = welded.ravel()
    b = np.roll(welded, -1, axis=1).ravel()  # directed edges a -> b, three per face
    n = int(welded.max()) + 1 if m else 1
    keep = a != b  # an edge between one welded vertex and itself joins nothing
    directed = np.sort(a[keep] * n + b[keep])
    if not bool((directed[1:] == directed[:-1]).any()):
        # no directed edge twice: the two faces of every manifold edge run along it in
        # opposite directions, which is all the pairs below would find (one sort, not
        # the stable argsort and the runs)
        return faces
    face = np.repeat(np.arange(m), 3)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo[keep] * n + hi[keep]
    forward = (a < b)[keep]
    face = face[keep]
    order, _, _, starts, counts = sorted_runs(key)
    pair = starts[counts == 2]
    f, g = face[order[pair]], face[order[pair + 1]]
    # the faces agree when they run along the edge in opposite directions
    flip = (forward[order[pair]] == forward[order[pair + 1]]).astype(np.int64)
    if not flip.any():
        return faces  # consistent already: the file's own choice of side is kept
    labels = _components(
        2 * m,
        np.concatenate([2 * f, 2 * f + 1]),
        np.concatenate([2 * g + flip, 2 * g + 1 - flip]),
    )
    kept, turned = labels[0::2], labels[1::2]
    reverse = (turned < kept) & (kept != turned)
    surface = np.minimum(kept, turned)
    # closed surfaces outwards (signed volume), open ones by the stored winding's area
    tri = vertices[faces]
    sign = np.where(reverse, -1.0, 1.0)
    boundary = np.zeros(m, dtype=bool)
    boundary[face[order[starts[counts == 1]]]] = True
    centre = tri.reshape(-1, 3).mean(axis=0)
    p = tri - centre
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])) * sign
    area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    ids, inverse = np.unique(surface, return_inverse=True)
    k = len(ids)
    closed = np.bincount(inverse, boundary, minlength=k) == 0
    vol = np.bincount(inverse, volume, minlength=k)
    kept_area = np.bincount(inverse, area * (sign > 0), minlength=k)
    all_area = np.bincount(inverse, area, minlength=k)
    # a surface with no disagreeing edge is the file's choice (an inward-facing room):
    # only the surfaces that needed repair are turned
    disagree = np.zeros(m, dtype=bool)
    disagree[f[flip == 1]] = True
    disagree[g[flip == 1]] = True
    repaired = np.bincount(inverse, disagree, minlength=k) > 0
    turn = np.where(closed, vol < 0.0, kept_area < 0.5 * all_area) & repaired
    reverse ^= turn[inverse]
    if not reverse.any():
        return faces
    out = faces.copy()
    out[reverse] = out[reverse][:, ::-1]
    return out
