"""Whether a mesh is a closed, outward-wound surface: the test behind ``cull = "auto"``.

Seen from outside, every ray that meets a closed surface first crosses it where it enters,
and on an outward-wound surface that is a front face (counter-clockwise on screen). Back
faces are then always behind a front face of the same mesh, so culling them cannot change
a pixel, provided the near plane cuts nothing off (:func:`glshade.gpu.bind.cull_back`
checks that per view). This module answers the mesh's half of that question, in numpy:

- *closed*: with vertices at bit-identical positions welded and zero-area corners (a face
  with a repeated vertex) left out, every directed edge occurs exactly once and its
  reverse exactly once — every edge is shared by two faces that traverse it in opposite
  directions (an edge-manifold, consistently wound surface without boundary);
- *outward*: the signed volume enclosed by each connected piece is not negative (a piece
  wound inside out would show its back faces first). Pieces of zero volume — a sheet
  modelled as two coincident layers of opposite winding that meet only at its border —
  pass: whichever side is seen, its front layer covers the pixels of the culled one.
"""

from __future__ import annotations

import math
import weakref
from typing import TYPE_CHECKING

import numpy as np

from glshade.geometry.weld import weld_faces

if TYPE_CHECKING:
    from glshade.meshes.mesh import Mesh

#: A piece whose signed volume is below ``-VOLUME_TOLERANCE`` times the sum of its faces'
#: unsigned volume terms is wound inside out; above it, the rounding of a zero volume (the
#: sum's rounding error is at most about the terms' count times 2.2e-16 of that sum).
VOLUME_TOLERANCE = 1e-8


_CLOSED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_RADIUS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def mesh_closed(mesh: Mesh) -> bool:
    """:func:`closed_outward` of a mesh's vertices and faces, computed once per mesh."""
    got = _CLOSED.get(mesh)
    if got is None:
        got = _CLOSED[mesh] = closed_outward(mesh.vertices, mesh.faces)
    return got


def beyond_near(mesh: Mesh, eye: np.ndarray, forward: np.ndarray, near: float) -> bool:
    """Whether every vertex of ``mesh`` lies farther than ``near`` along the unit
    ``forward`` from ``eye`` (within a relative 1e-9; False where it does not compute).

    Two bounds, each cheap per view, prove it: the mesh's bounding box (its nearest
    corner) and its bounding sphere about the box's centre (the radius, the farthest used
    vertex, computed once per mesh: the sphere the automatic near plane is fitted to).
    Where both fail the answer is False, even if the vertices themselves would pass.
    """
    (lo, hi), f = mesh.bounds.tolist(), [float(x) for x in forward]
    e = [float(x) for x in eye]
    # plain floats, per view and draw: a product past the range is inf, inf - inf NaN
    to_eye = e[0] * f[0] + e[1] * f[1] + e[2] * f[2]
    corner = sum(min(a * b, c * b) for a, b, c in zip(lo, f, hi, strict=True)) - to_eye
    if math.isfinite(corner) and corner > near * (1.0 + 1e-9):
        return True
    radius = _RADIUS.get(mesh)
    if radius is None:
        box = np.asarray(mesh.bounds)
        d = mesh.used_vertices - 0.5 * (box[0] + box[1])
        radius = _RADIUS[mesh] = float(np.sqrt(np.einsum("ij,ij->i", d, d).max()))
    centre = sum(0.5 * (a + c) * b for a, b, c in zip(lo, f, hi, strict=True))
    sphere = centre - to_eye - radius
    return math.isfinite(sphere) and sphere > near * (1.0 + 1e-9)


def closed_outward(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """Whether the triangles bound closed, outward-wound pieces (module docstring).

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64

    Returns
    -------
    bool
        False for an open, non-manifold, inconsistently wound or inside-out mesh, and for
        one with no faces.
    """
    if len(faces) == 0:
        return False
    welded = weld_faces(vertices, faces)
    keep = (welded[:, 0] != welded[:, 1]) & (welded[:, 1] != welded[:, 2])
    keep &= welded[:, 2] != welded[:, 0]
    f = welded[keep]
    if len(f) < 4:  # the fewest faces that close a volume
        return False
    a = f.ravel()
    b = f[:, [1, 2, 0]].ravel()
    n = np.int64(int(f.max()) + 1)
    key = np.sort(a * n + b)
    if bool((key[1:] == key[:-1]).any()):  # a directed edge twice: not consistently wound
        return False
    if not np.array_equal(key, np.sort(b * n + a)):  # an edge without its reverse: open
        return False
    half = a < b  # closed: each edge is here in both directions; one of them joins as well
    piece = _components(int(n), a[half], b[half])[f[:, 0]]
    return _pieces_outward(vertices, faces[keep], piece)


def _components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,) int64 label of each vertex's connected piece of the graph with edges (a, b):
    every tree's root hooks onto the smallest root it has an edge to, then the trees are
    flattened, until no edge joins two trees (each round at least halves the trees of a
    piece, so there are O(log n) rounds)."""
    label = np.arange(n, dtype=np.int64)
    while True:
        la, lb = label[a], label[b]
        low = np.minimum(la, lb)
        joined = label.copy()
        np.minimum.at(joined, la, low)
        np.minimum.at(joined, lb, low)
        while True:  # point every vertex at its tree's root
            up = joined[joined]
            if np.array_equal(up, joined):
                break
            joined = up
        if np.array_equal(joined, label):
            return label
        label = joined


def _pieces_outward(vertices: np.ndarray, faces: np.ndarray, piece: np.ndarray) -> bool:
    """Whether no piece (``piece``: a vertex label per face, below ``len(vertices)``)
    encloses a clearly negative volume."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    # coordinate-major, about the box's centre (the sums stay well scaled)
    cols = np.ascontiguousarray((vertices - 0.5 * (lo + hi)).T)
    x, y, z = cols[0][faces], cols[1][faces], cols[2][faces]
    six_v = x[:, 0] * (y[:, 1] * z[:, 2] - z[:, 1] * y[:, 2])
    six_v -= y[:, 0] * (x[:, 1] * z[:, 2] - z[:, 1] * x[:, 2])
    six_v += z[:, 0] * (x[:, 1] * y[:, 2] - y[:, 1] * x[:, 2])
    volume = np.bincount(piece, weights=six_v)  # six times; 0 for the labels of no piece
    size = np.bincount(piece, weights=np.abs(six_v))
    return bool((volume >= -VOLUME_TOLERANCE * size).all())
