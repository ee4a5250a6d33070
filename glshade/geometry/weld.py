"""Welding: which vertices of a mesh count as one position, exactly or within a tolerance.

The vertex normals (:mod:`glshade.geometry.normals`), the orientation repair
(:mod:`glshade.geometry.orient`) and the closed-surface test
(:mod:`glshade.geometry.closed`) group vertices this way; a label per vertex
(:func:`weld_labels`) or faces re-indexed by it (:func:`weld_faces`).
"""

from __future__ import annotations

import numpy as np

from glshade.errors import SceneError


def weld(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces re-indexed so that vertices at the same position share one index.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64

    Returns
    -------
    (m, 3) int64
        Indices into the unique positions (exact equality; OBJ/glTF seams duplicate a
        vertex with bit-identical coordinates, so no tolerance is needed or wanted).
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64) + 0.0  # -0.0 -> +0.0
    rows = v.view(np.dtype((np.void, v.dtype.itemsize * 3))).ravel()
    _, inverse = np.unique(rows, return_inverse=True)
    return inverse.reshape(-1)[faces]


def _position_labels(vertices: np.ndarray) -> np.ndarray | None:
    """(n,) int64 labels of the vertices' positions (one per exact position), or None
    when every vertex has a position of its own (each is its own label).

    Positions are hashed to one uint64 each and sorted: when every hash is distinct, so are
    the positions; otherwise the hash groups are checked against the exact coordinates
    and, on a (never seen) collision, :func:`weld`'s exact row comparison decides.
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64) + 0.0  # -0.0 -> +0.0
    bits = v.view(np.uint64)
    h = bits[:, 0] * np.uint64(0x9E3779B97F4A7C15)
    h ^= h >> np.uint64(29)
    h ^= bits[:, 1]
    h *= np.uint64(0xC2B2AE3D27D4EB4F)
    h ^= h >> np.uint64(31)
    h ^= bits[:, 2]
    h *= np.uint64(0x165667B19E3779F9)
    h ^= h >> np.uint64(32)
    s = np.sort(h)
    if len(s) < 2 or bool((s[1:] != s[:-1]).all()):
        return None
    _, first, inverse = np.unique(h, return_index=True, return_inverse=True)
    if not np.array_equal(v[first[inverse]], v):
        rows = v.view(np.dtype((np.void, v.dtype.itemsize * 3))).ravel()
        _, inverse = np.unique(rows, return_inverse=True)  # as weld() groups them
    return inverse.reshape(-1)


#: The default ``weld``: vertices closer than this fraction of the bounding-box diagonal
#: share a normal (see :func:`weld_faces`).
WELD_DEFAULT = 1e-6


def weld_faces(vertices: np.ndarray, faces: np.ndarray, weld: float | str = "exact") -> np.ndarray:
    """Faces re-indexed so that vertices at (nearly) the same position share one index.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    weld : "exact" or float
        ``"exact"`` or 0: bit-identical positions only. A number r > 0: positions closer
        than ``r`` times the diagonal of the bounding box of the used vertices (Euclidean),
        and chains of them, share an index.

    Returns
    -------
    (m, 3) int64
        Labels of the groups (only the grouping is meaningful): ``faces`` itself when
        every vertex is a group of its own, else ``weld_labels(...)[faces]``.
    """
    labels = weld_labels(vertices, faces, weld)
    return faces if labels is None else labels[faces]


def weld_labels(
    vertices: np.ndarray, faces: np.ndarray, weld: float | str = "exact"
) -> np.ndarray | None:
    """(n,) int64 group label of every vertex for :func:`weld_faces` (the same
    parameters), or None when every vertex is a group of its own. ``faces`` only tells
    which vertices are used (the tolerance's bounding box), so the labels hold for any
    faces with the same vertices in their rows (re-wound ones, for instance)."""
    if isinstance(weld, str) or weld == 0.0:
        return _position_labels(vertices)
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    used = np.zeros(len(v), dtype=bool)
    used[faces.ravel()] = True
    pts = v[used] if not used.all() else v
    # in a frame scaled by a power of two (exact) to |coordinates| <= 1, so that neither
    # the diagonal's squares nor hi - lo overflow at any finite scale (1e200, 1e308)
    _, exponent = np.frexp(float(np.abs(pts).max()))
    v, pts = np.ldexp(v, -int(exponent)), np.ldexp(pts, -int(exponent))
    lo = pts.min(axis=0)
    diag = float(np.linalg.norm(pts.max(axis=0) - lo))
    eps = float(weld) * diag
    if not eps > 0.0:
        return _position_labels(vertices)
    return _near_labels(v, lo, pts.max(axis=0), eps)


#: Grid cells of the tolerance weld are this many tolerances wide: only a vertex within
#: one tolerance of its cell's side (2 / WELD_CELL of them per axis) looks next door.
WELD_CELL = 32.0
#: More candidate pairs than this means the tolerance is coarse for the mesh's detail.
WELD_MAX_PAIRS = 50_000_000


def _near_labels(v: np.ndarray, lo: np.ndarray, hi: np.ndarray, eps: float) -> np.ndarray | None:
    """Group labels (n,) of the vertices joined by distances <= eps (None: no pair).

    Vertices are put into a grid of cells ``WELD_CELL * eps`` wide; pairs closer than eps
    are in the same cell or, for a vertex within eps of a cell side, in a neighbouring
    cell, so only those pairs are measured. Union by repeated label minimisation.
    """
    q = max(WELD_CELL * eps, float((hi - lo).max()) / 2.0**20)  # cell keys fit an int64
    rel = (v - lo) / q
    cell = np.floor(rel).astype(np.int64)
    np.clip(cell, 0, 2**20, out=cell)  # unused vertices outside the bounds
    radix = np.int64(2**21)
    key = (cell[:, 0] * radix + cell[:, 1]) * radix + cell[:, 2]
    order, sk, _, starts, counts = sorted_runs(key)
    firsts, seconds = [], []
    # same cell: every pair of a cell with several vertices
    multi = np.flatnonzero(counts > 1)
    if len(multi):
        members = expand_ranges(starts[multi], counts[multi])
        run = np.repeat(multi, counts[multi])
        a, b = _partners(members, starts[run], counts[run])
        firsts.append(order[a])
        seconds.append(order[b])
    # neighbouring cells, for vertices within eps of a side
    frac = (rel - cell) * q
    near_lo = frac <= eps
    near_hi = (q - frac) <= eps
    cand = np.flatnonzero((near_lo | near_hi).any(axis=1))
    if len(cand):
        nl, nh = near_lo[cand], near_hi[cand]
        ck = key[cand]
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    if dx == dy == dz == 0:
                        continue
                    ok = np.ones(len(cand), dtype=bool)
                    for axis, d in enumerate((dx, dy, dz)):
                        if d < 0:
                            ok &= nl[:, axis]
                        elif d > 0:
                            ok &= nh[:, axis]
                    sel = np.flatnonzero(ok)
                    if not len(sel):
                        continue
                    target = ck[sel] + (dx * radix + dy) * radix + dz
                    at = np.searchsorted(sk, target)
                    hit = at < len(sk)
                    hit[hit] = sk[at[hit]] == target[hit]
                    if not hit.any():
                        continue
                    where = np.searchsorted(starts, at[hit])
                    a, b = _partners(cand[sel[hit]], starts[where], counts[where])
                    firsts.append(a)
                    seconds.append(order[b])
    if not firsts:
        return None
    a = np.concatenate(firsts)
    b = np.concatenate(seconds)
    d = v[a] - v[b]
    close = (np.einsum("ij,ij->i", d, d) <= eps * eps) & (a != b)
    if not close.any():
        return None
    a, b = a[close], b[close]
    labels = np.arange(len(v), dtype=np.int64)
    while True:  # each pass moves every pair's larger label down to the smaller one
        la, lb = labels[a], labels[b]
        low = np.minimum(la, lb)
        if np.array_equal(la, lb):
            break
        np.minimum.at(labels, la, low)
        np.minimum.at(labels, lb, low)
        labels = labels[labels]  # pointer jumping
    while True:
        nxt = labels[labels]
        if np.array_equal(nxt, labels):
            break
        labels = nxt
    return labels


def sorted_runs(
    keys: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``keys`` (k,) sorted stably, and its runs of equal keys.

    Returns
    -------
    order : (k,) int64
        The stable sort's permutation (``keys[order]`` is sorted).
    sorted_keys : (k,)
        ``keys[order]``.
    first : (k,) bool
        Where a run starts in the sorted keys.
    starts, counts : (r,) int64
        Each run's first position in the sorted keys and its length.
    """
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    first = np.empty(len(sk), dtype=bool)
    if len(sk):
        first[0] = True
    np.not_equal(sk[1:], sk[:-1], out=first[1:])
    starts = np.flatnonzero(first)
    return order, sk, first, starts, np.diff(np.append(starts, len(sk)))


def expand_ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """``concatenate([arange(s, s + c) for s, c in zip(starts, counts)])``, vectorized."""
    total = int(counts.sum())
    offsets = np.repeat(np.cumsum(counts) - counts, counts)
    return np.repeat(starts, counts) + (np.arange(total) - offsets)


def _partners(items: np.ndarray, starts: np.ndarray, counts: np.ndarray):
    """Every (item, position) with position in ``starts[i] .. starts[i] + counts[i]``."""
    total = int(counts.sum())
    if total > WELD_MAX_PAIRS:
        raise SceneError(
            f"weld: {total} vertex pairs to compare; the tolerance is too coarse for this "
            'mesh (use a smaller weld, or weld = "exact")'
        )
    return np.repeat(items, counts), expand_ranges(starts, counts)
