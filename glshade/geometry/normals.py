"""Face and vertex normals (SPEC §1, first bullet): mesh -> normals.

Pure numpy on float64 arrays. Degenerate faces are handled with a same-shape validity mask,
vertex sums are scattered with ``np.bincount``; nothing loops over faces or vertices. Corner
positions are read component-major, block by block (:class:`CornerRows`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glshade.errors import SceneError
from glshade.geometry import parallel
from glshade.meshes.mesh import gather_rows

#: A face is degenerate (zero area) when |cross| <= AREA_EPS * (sum of squared edge lengths).
#: Relative, so it means the same at 1e-6 and at 1e6 scale; a sliver of aspect 1e6 has
#: |cross| / sum(e^2) ~ 3e-7 and stays valid.
AREA_EPS = 1e-14
#: A vertex normal sum shorter than NORMAL_EPS x (sum of weights) has cancelled out (a
#: two-sided sheet, a knife edge): the corner falls back to its face normal.
NORMAL_EPS = 1e-9
#: The normal given to a corner of a degenerate face whose vertex has no usable face either.
FALLBACK_NORMAL = np.array([0.0, 0.0, 1.0])


class CornerRows(parallel.BlockRows):
    """The corner positions of m triangles component-major, block by block
    (:class:`~glshade.geometry.parallel.BlockRows` of (3, 3, k)
    ``[component, corner, triangle]``)."""

    @classmethod
    def gather(
        cls, vertices: np.ndarray, faces: np.ndarray, offset: np.ndarray | None = None
    ) -> CornerRows:
        """``vertices[faces] - offset``, gathered block by block on the setup's threads
        (the same values as subtracting after the gather: one subtraction per coordinate)."""
        v = np.asarray(vertices, dtype=np.float64)
        if offset is not None:
            v = v - offset
        rows = np.ascontiguousarray(v.T)  # (3, n): a few MB for any mesh we draw
        out = cls.empty(len(faces), 3)

        def block(sl: slice) -> None:
            got = out.blocks[(sl.start, sl.stop)]
            for k in range(3):  # corners and components, never triangles
                index = np.ascontiguousarray(faces[sl, k])
                for c in range(3):
                    np.take(rows[c], index, out=got[c, k])

        parallel.for_blocks(len(faces), block)
        return out

    @classmethod
    def of(cls, triangles: np.ndarray) -> CornerRows:
        """The rows of (m, 3, 3) corner positions (one transposed copy a block)."""
        triangles = np.asarray(triangles, dtype=np.float64)
        blocks = {
            (sl.start, sl.stop): np.ascontiguousarray(triangles[sl].transpose(2, 1, 0))
            for sl in parallel.slices(len(triangles))
        }
        return cls(blocks, len(triangles))

    def triangles(self) -> np.ndarray:
        """(m, 3, 3) float64 corner positions, triangle-major (a new array)."""
        return self.stacked()


def face_normals(
    triangles: np.ndarray | CornerRows,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit face normals, areas and a validity mask.

    Parameters
    ----------
    triangles : (m, 3, 3) float64, or CornerRows
        Corner positions.

    Returns
    -------
    normals : (m, 3) float64
        Unit normal ``(P1 - P0) x (P2 - P0)`` normalized; zero where the face is degenerate.
        The transposed view of a C-contiguous (3, m) array (``normals.T`` is contiguous).
    areas : (m,) float64
        Triangle areas (0 where degenerate).
    valid : (m,) bool
        False for zero-area faces (see :data:`AREA_EPS`).
    """
    corners = triangles if isinstance(triangles, CornerRows) else None
    if corners is None:
        triangles = np.asarray(triangles, dtype=np.float64)
    m = corners.count if corners is not None else len(triangles)
    rows = np.empty((3, m))  # component-major; the (m, 3) result is its transposed view
    normals = rows.T
    areas = np.empty(m)
    valid = np.empty(m, dtype=bool)

    def block(sl: slice) -> None:
        # component-major rows [component, corner, triangle]: every operation runs over the
        # block's triangles contiguously (the (k, 3) layout's length-3 inner loops are slow)
        if corners is not None:
            p = corners.block(sl)
        else:
            p = np.ascontiguousarray(triangles[sl].transpose(2, 1, 0))
        e1 = p[:, 1] - p[:, 0]
        e2 = p[:, 2] - p[:, 0]
        e3 = p[:, 2] - p[:, 1]
        cross = np.empty_like(e1)
        for c in range(3):  # (e1 x e2)_c, as np.cross forms it
            a, b = (c + 1) % 3, (c + 2) % 3
            np.subtract(e1[a] * e2[b], e1[b] * e2[a], out=cross[c])
        length = np.sqrt(dot_rows(cross, cross))
        scale = dot_rows(e1, e1)
        scale += dot_rows(e2, e2)
        scale += dot_rows(e3, e3)
        ok = length > AREA_EPS * scale
        ok &= np.isfinite(length)
        out = rows[:, sl]
        if ok.all():
            np.multiply(cross, 1.0 / length, out=out)
            np.multiply(length, 0.5, out=areas[sl])
        else:
            safe = np.where(ok, length, 1.0)
            out[...] = np.where(ok, cross / safe, 0.0)
            areas[sl] = np.where(ok, 0.5 * length, 0.0)
        valid[sl] = ok

    parallel.for_blocks(m, block)
    return normals, areas, valid


def dot_rows(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Dot products of component-major vectors: (3, ...) with (3, ...) -> (...) (into
    ``out`` when given); one einsum (about 1.3x faster here than three products and two
    sums)."""
    sub = "abcdefgh"[: a.ndim - 1]
    return np.einsum(f"z{sub},z{sub}->{sub}", a, b, out=out)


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


def _position_groups(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces re-indexed so that vertices at the same position share one index, like
    :func:`weld` but faster (the labels differ; only the grouping is the same).

    Positions are hashed to one uint64 each and sorted: when every hash is distinct, so are
    the positions and ``faces`` is returned as is; otherwise the hash groups are checked
    against the exact coordinates and, on a (never seen) collision, :func:`weld` decides.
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
        return faces
    _, first, inverse = np.unique(h, return_index=True, return_inverse=True)
    if not np.array_equal(v[first[inverse]], v):
        return weld(vertices, faces)
    return inverse.reshape(-1)[faces]


def corner_angles(triangles: np.ndarray) -> np.ndarray:
    """(m, 3) float64 interior angle at each corner (0 for degenerate corners)."""
    a = np.roll(triangles, -1, axis=1) - triangles
    b = np.roll(triangles, 1, axis=1) - triangles
    cos = np.einsum("ijk,ijk->ij", a, b)
    sin = np.linalg.norm(np.cross(a, b), axis=2)
    return np.arctan2(sin, cos)


@dataclass(frozen=True)
class VertexNormals:
    """The vertex normals of a mesh before they are spread to the face corners.

    Attributes
    ----------
    rows : (3, n) float64
        Unit normal of every welded vertex, component-major (0 where the sum cancelled).
    welded : (m, 3) int64
        Each face corner's welded vertex (indices into ``rows``' columns).
    face : (m, 3) float64
        Unit face normals (0 for degenerate faces).
    valid : (m,) bool
        False for zero-area faces.
    ok : (n,) bool
        False where no usable face or a cancelled sum left the vertex without a normal.
    """

    rows: np.ndarray
    welded: np.ndarray
    face: np.ndarray
    valid: np.ndarray
    ok: np.ndarray

    @property
    def plain(self) -> bool:
        """No degenerate face and no vertex without a normal: the corners take the vertex
        normals as they are, with nothing to borrow (see :func:`corner_normals`)."""
        return bool(self.valid.all()) and bool(self.ok.all())


def vertex_normals(
    vertices: np.ndarray,
    faces: np.ndarray,
    mode: str = "mean",
    triangles: np.ndarray | CornerRows | None = None,
) -> VertexNormals:
    """The normalized weighted mean of the unit normals of the valid faces around each
    (welded) vertex: weights 1 (``mean``, the paper's rule), area (``area``) or corner
    angle (``angle``). See :func:`corner_normals` for the parameters."""
    if mode not in ("mean", "area", "angle"):
        raise SceneError(f"normals = {mode!r} is not allowed; use one of: mean, area, angle")
    if triangles is None:
        triangles = gather_rows(vertices, faces)
    fn, area, valid = face_normals(triangles)
    if mode == "mean":
        w = np.broadcast_to(valid[:, None].astype(np.float64), faces.shape)
    elif mode == "area":
        w = np.broadcast_to(area[:, None], faces.shape)
    else:
        if isinstance(triangles, CornerRows):
            triangles = triangles.triangles()
        w = np.where(valid[:, None], corner_angles(triangles), 0.0)
    welded = _position_groups(vertices, faces)
    n_unique = int(welded.max()) + 1
    unit = mode == "mean" and bool(valid.all())  # every weight 1: no products to form
    # per component: the weights times that component of the face normal, summed at each
    # welded vertex corner column by corner column (no (3m,) repeats of the face normals)
    cols = [np.ascontiguousarray(welded[:, k]) for k in range(3)]
    fnc = np.ascontiguousarray(fn.T)  # a view: face_normals keeps them component-major
    wc = None if unit else np.ascontiguousarray(np.transpose(w))
    sums = np.empty((3, n_unique))
    for c in range(3):  # components and corners, never vertices
        sums[c] = 0.0
        for k in range(3):
            weights = fnc[c] if unit else wc[k] * fnc[c]
            sums[c] += np.bincount(cols[k], weights, minlength=n_unique)
    if unit:
        wsum = np.bincount(welded.ravel(), minlength=n_unique).astype(np.float64)
    else:
        wsum = np.bincount(welded.ravel(), np.ravel(w), minlength=n_unique)
    length = np.sqrt(sums[0] * sums[0] + sums[1] * sums[1] + sums[2] * sums[2])
    ok = length > NORMAL_EPS * np.maximum(wsum, np.finfo(float).tiny)
    if ok.all():
        sums *= 1.0 / length
    else:
        sums = np.where(ok, sums / np.where(ok, length, 1.0), 0.0)
    return VertexNormals(sums, welded, fn, valid, ok)


def corner_normals(
    vertices: np.ndarray,
    faces: np.ndarray,
    mode: str = "mean",
    triangles: np.ndarray | CornerRows | None = None,
    vn: VertexNormals | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Unit vertex normals at every face corner, and the face normals.

    The vertex normal is the normalized weighted mean of the unit normals of the valid
    faces around the (welded) vertex: weights 1 (``mean``, the paper's rule), area
    (``area``) or corner angle (``angle``). A corner whose vertex has no usable face, or
    whose sum cancels out, takes its own face's normal; a degenerate face's normal is
    that of its first corner with a usable vertex normal, else :data:`FALLBACK_NORMAL`.
    Never NaN.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    mode : {"mean", "area", "angle"}
    triangles : (m, 3, 3) float64 or CornerRows, optional
        ``vertices[faces]``, possibly translated (the setup's recentred corners), when the
        caller has it already; the face normals are computed from it.
    vn : VertexNormals, optional
        :func:`vertex_normals` of the same arguments, when the caller has it already.

    Returns
    -------
    normals : (m, 3, 3) float64
        ``normals[f, k]`` is the unit normal at corner k of face f.
    face : (m, 3) float64
        Unit face normals, with degenerate faces given the fallback described above.
    """
    if vn is None:
        vn = vertex_normals(vertices, faces, mode, triangles)
    rows = np.ascontiguousarray(vn.rows.T)
    welded = vn.welded.ravel()
    corner = np.empty(faces.shape + (3,))

    def gather(sl: slice) -> None:  # the corners' vertex normals, block by block
        gather_rows(rows, welded[3 * sl.start : 3 * sl.stop], out=corner[sl])

    parallel.for_blocks(len(faces), gather)
    fn, valid, ok = vn.face, vn.valid, vn.ok
    if vn.plain:
        return corner, fn  # no degenerate face, no cancelled vertex: nothing to borrow
    corner_ok = ok[welded].reshape(faces.shape)
    # Degenerate faces: borrow the first usable corner normal, else the fallback.
    first = np.argmax(corner_ok, axis=1)
    borrowed = corner[np.arange(len(faces)), first]
    borrowed = np.where(corner_ok.any(axis=1)[:, None], borrowed, FALLBACK_NORMAL)
    face = np.where(valid[:, None], fn, borrowed)
    corner = np.where(corner_ok[:, :, None], corner, face[:, None, :])
    return corner, face
