"""Face and vertex normals (SPEC §1, first bullet): mesh -> normals.

Pure numpy on float64 arrays. Degenerate faces are handled with a same-shape validity mask,
vertex sums are scattered with ``np.bincount``; nothing loops over faces or vertices. Corner
positions are read component-major, block by block (:class:`CornerRows`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from glshade.errors import SceneError
from glshade.geometry import parallel
from glshade.geometry.weld import (  # noqa: F401 - WELD_DEFAULT and weld_labels re-exported
    WELD_DEFAULT,
    expand_ranges,
    sorted_runs,
    weld_faces,
    weld_labels,
)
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
        cls,
        vertices: np.ndarray,
        faces: np.ndarray,
        offset: np.ndarray | None = None,
        scale: float = 1.0,
        index: np.ndarray | None = None,
    ) -> CornerRows:
        """``(vertices[faces] - offset) / scale``, gathered block by block on the setup's
        threads (the same values as transforming after the gather: once per vertex).
        ``index``: :func:`corner_index` of ``faces``, when the caller has it."""
        v = np.asarray(vertices, dtype=np.float64)
        rows = np.empty((3, len(v)))  # (3, n): a few MB for any mesh we draw
        if offset is not None:  # into the rows directly: no (n, 3) temporaries
            np.subtract(v.T, np.asarray(offset, dtype=np.float64)[:, None], out=rows)
        else:
            rows[...] = v.T
        if scale != 1.0:
            rows /= scale
        out = cls(parallel.block_views(len(faces), (3, 3)), len(faces))  # BlockRows.empty
        columns = corner_index(faces) if index is None else index

        def block(sl: slice) -> None:
            take_rows(rows, columns, sl, out.blocks[(sl.start, sl.stop)])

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


def corner_index(faces: np.ndarray) -> np.ndarray:
    """(3, m) int64 ``faces.T``, C-contiguous: each corner's vertex indices in a row of
    their own, which :func:`take_rows` and ``np.bincount`` read without a copy."""
    return np.ascontiguousarray(faces.T, dtype=np.int64)


def take_rows(rows: np.ndarray, index: np.ndarray, sl: slice, out: np.ndarray) -> None:
    """``out[c, k] = rows[c, index[k, sl]]``: the (3, n) component-major values of the
    corners of triangles ``sl`` into ``out`` (3, 3, len) float64 (``index``: the (3, m)
    :func:`corner_index`). The indices are in range (the mesh checked its faces, and
    labels index their own rows), so ``mode="clip"`` skips numpy's bounds check (about
    half the time of a take) and clips nothing."""
    for k in range(3):  # corners and components, never triangles
        column = index[k, sl]
        for c in range(3):
            np.take(rows[c], column, out=out[c, k], mode="clip")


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
    # component-major rows [component, corner, triangle] of a block: every operation runs
    # over the block's triangles contiguously (the (k, 3) layout's length-3 loops are slow)
    rows_of: Callable[[slice], np.ndarray]
    if isinstance(triangles, CornerRows):
        m, rows_of = triangles.count, triangles.block
    else:
        arr = np.asarray(triangles, dtype=np.float64)
        m = len(arr)

        def rows_of(sl: slice) -> np.ndarray:
            return np.ascontiguousarray(arr[sl].transpose(2, 1, 0))

    rows = np.empty((3, m))  # component-major; the (m, 3) result is its transposed view
    normals = rows.T
    areas = np.empty(m)
    valid = np.empty(m, dtype=bool)

    def block(sl: slice) -> None:
        p = rows_of(sl)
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
    index : (3, m) int64 or None
        ``welded.T``, C-contiguous (:func:`corner_index`), when it was formed.
    """

    rows: np.ndarray
    welded: np.ndarray
    face: np.ndarray
    valid: np.ndarray
    ok: np.ndarray
    index: np.ndarray | None = None

    @property
    def plain(self) -> bool:
        """No degenerate face and no vertex without a normal: the corners take the vertex
        normals as they are, with nothing to borrow (see :func:`corner_normals`)."""
        return bool(self.valid.all()) and bool(self.ok.all())


def _creased(
    welded: np.ndarray, fn: np.ndarray, valid: np.ndarray, w: np.ndarray, crease_angle: float
) -> VertexNormals:
    """Per-corner normals: the weighted face normals around each corner's vertex that lie
    within ``crease_angle`` degrees of the corner's own face normal (its smoothing group)."""
    m = len(welded)
    corner_vertex = welded.ravel()
    corner_face = np.repeat(np.arange(m), 3)
    weight = np.ascontiguousarray(np.broadcast_to(w, welded.shape)).ravel()
    order, _, new, starts, counts = sorted_runs(corner_vertex)
    group = np.cumsum(new) - 1  # group of each sorted corner
    cos_limit = np.cos(np.radians(crease_angle)) - 1e-12
    sums = np.zeros((3 * m, 3))
    fnc = np.asarray(fn)
    step = max(1, 4_000_000 // max(1, int(counts.max())))
    for lo in range(0, 3 * m, step):  # chunks of corners, bounded memory; never one corner
        idx = np.arange(lo, min(3 * m, lo + step))
        g = group[idx]
        a, b = np.repeat(idx, counts[g]), expand_ranges(starts[g], counts[g])
        fa, fb = corner_face[order[a]], corner_face[order[b]]
        same = np.einsum("ij,ij->i", fnc[fa], fnc[fb]) >= cos_limit
        contrib = fnc[fb] * (weight[order[b]] * same)[:, None]
        target = order[a]
        for c in range(3):
            sums[:, c] += np.bincount(target, contrib[:, c], minlength=3 * m)
    length = np.linalg.norm(sums, axis=1)
    ok = (length > NORMAL_EPS) & np.repeat(valid, 3)
    rows = np.where(ok, sums.T / np.where(ok, length, 1.0), 0.0)
    return VertexNormals(np.ascontiguousarray(rows), np.arange(3 * m).reshape(m, 3), fn, valid, ok)


def vertex_normals(
    vertices: np.ndarray,
    faces: np.ndarray,
    mode: str = "mean",
    triangles: np.ndarray | CornerRows | None = None,
    *,
    file_normals: np.ndarray | None = None,
    crease_angle: float | None = None,
    weld: float | str = "exact",
    welded: np.ndarray | None = None,
    index: np.ndarray | None = None,
) -> VertexNormals:
    """The normalized weighted mean of the unit normals of the valid faces around each
    (welded) vertex: weights 1 (``mean``, the paper's rule), area (``area``) or corner
    angle (``angle``); or the file's own normals (``file``). See :func:`corner_normals`
    for the parameters.

    ``crease_angle`` (degrees) splits a vertex across edges whose faces' normals differ by
    more: each corner then sums only the faces around its vertex within that angle of its
    own face, and ``rows`` holds one normal per corner (``welded`` = corner index).
    ``weld`` groups vertices by position: ``"exact"`` (bit-identical coordinates) or a
    tolerance relative to the diagonal of the mesh's bounding box (:func:`weld_faces`);
    ``welded``, when given, is :func:`weld_faces` of the same arguments, found already,
    and ``index`` :func:`corner_index` of ``faces`` (reused for the welded faces when the
    weld leaves them as they are).
    """
    if mode not in ("mean", "area", "angle", "file"):
        raise SceneError(f"normals = {mode!r} is not allowed; use one of: mean, area, angle, file")
    if triangles is None:
        triangles = gather_rows(vertices, faces)
    fn, area, valid = face_normals(triangles)
    if mode == "file":
        if file_normals is None:
            raise SceneError('normals = "file": the mesh has no vertex normals of its own')
        rows = np.ascontiguousarray(np.asarray(file_normals, dtype=np.float64).T)
        length = np.sqrt(dot_rows(rows, rows))
        ok = length > 0.5  # unit on loading; 0 where the file's normal had no direction
        rows = np.where(ok, rows / np.where(ok, length, 1.0), 0.0)
        return VertexNormals(rows, np.asarray(faces, dtype=np.int64), fn, valid, ok)
    unit = mode == "mean" and bool(valid.all())  # every weight 1: no products to form
    if mode == "mean":
        weight = np.float64(1.0) if unit else valid[:, None].astype(np.float64)
        w = np.broadcast_to(weight, faces.shape)
    elif mode == "area":
        w = np.broadcast_to(area[:, None], faces.shape)
    else:
        if isinstance(triangles, CornerRows):
            triangles = triangles.triangles()
        w = np.where(valid[:, None], corner_angles(triangles), 0.0)
    if welded is None:
        welded = weld_faces(vertices, faces, weld)
    if crease_angle is not None:
        return _creased(welded, fn, valid, w, crease_angle)
    n_unique = int(welded.max()) + 1
    # per component: the weights times that component of the face normal, summed at each
    # welded vertex corner column by corner column (no (3m,) repeats of the face normals)
    cols = index if index is not None and welded is faces else corner_index(welded)
    fnc = np.ascontiguousarray(fn.T)  # a view: face_normals keeps them component-major
    wc = None if unit else np.ascontiguousarray(np.transpose(w))
    sums = np.empty((3, n_unique))
    wsum = np.empty(n_unique)

    def component(c: int) -> None:  # one component's sums, corner column by corner column
        sums[c] = 0.0  # each sum added as soon as it is formed: its memory serves the next
        for k in range(3):
            weights = fnc[c] if wc is None else wc[k] * fnc[c]  # wc is None when unit
            sums[c] += np.bincount(cols[k], weights, minlength=n_unique)

    def weight_sums() -> None:
        if unit:
            wsum[:] = np.bincount(welded.ravel(), minlength=n_unique)
        else:
            wsum[:] = np.bincount(welded.ravel(), np.ravel(w), minlength=n_unique)

    # np.bincount releases the GIL: the components and the weight sums run side by side
    tasks: list[Callable[[], object]] = [partial(component, c) for c in range(3)]
    parallel.run_all(tasks if unit else tasks + [weight_sums])
    # sqrt((s0 s0 + s1 s1) + s2 s2) in two (n,) buffers: every fresh one costs page faults
    length = sums[0] * sums[0]
    part = sums[1] * sums[1]
    length += part
    np.multiply(sums[2], sums[2], out=part)
    length += part
    np.sqrt(length, out=length)
    # unit weights: no vertex has more than the 3m corners, so a sum longer than
    # NORMAL_EPS * 3m everywhere passes the test below at every vertex (rounding is
    # monotonic) and the weight sums are not needed
    if unit and bool((length > NORMAL_EPS * float(faces.size)).all()):
        ok = np.ones(n_unique, dtype=bool)
    else:
        if unit:
            weight_sums()
        ok = length > NORMAL_EPS * np.maximum(wsum, np.finfo(float).tiny)
    if ok.all():
        sums *= np.divide(1.0, length, out=part)
    else:
        sums = np.where(ok, sums / np.where(ok, length, 1.0), 0.0)
    return VertexNormals(sums, welded, fn, valid, ok, cols)


def corner_normals(
    vertices: np.ndarray,
    faces: np.ndarray,
    mode: str = "mean",
    triangles: np.ndarray | CornerRows | None = None,
    vn: VertexNormals | None = None,
    *,
    file_normals: np.ndarray | None = None,
    crease_angle: float | None = None,
    weld: float | str = "exact",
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
    file_normals, crease_angle, weld
        As for :func:`vertex_normals` (unused when ``vn`` is given).

    Returns
    -------
    normals : (m, 3, 3) float64
        ``normals[f, k]`` is the unit normal at corner k of face f.
    face : (m, 3) float64
        Unit face normals, with degenerate faces given the fallback described above.
    """
    if vn is None:
        vn = vertex_normals(
            vertices,
            faces,
            mode,
            triangles,
            file_normals=file_normals,
            crease_angle=crease_angle,
            weld=weld,
        )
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
