"""Back faces left out on the host: a culled draw submits only the triangles that can face
the eye.

With back-face culling (``cull = "back"``, and ``"auto"`` where it culls,
:func:`glshade.gpu.bind.face_cull`) the GL still runs the vertex stage on every corner of
every back face, clips it and finds its winding before it drops it. On a software
rasterizer that is host time a view: half of a closed mesh's triangles face away, and
their three corners each run the whole vertex stage (walia-singh's GPU control values
included). Here a draw that culls finds, once a view, the triangles whose winding on the
screen is surely clockwise and draws the others through an index buffer, in their own
order (so that equal depths resolve as before).

The winding of triangle ``(p0, p1, p2)`` on the screen is the sign of the determinant of
its corners' clip-space ``(x, y, w)`` (positive: counter-clockwise, a front face). By the
Cauchy-Binet formula that determinant is ``minors(p) . c(M)``: the 3x3 minors of the 4x3
matrix of the homogeneous corners (per triangle, fixed: the face normal ``n = (p1 - p0) x
(p2 - p0)`` as ``(n_x, -n_y, n_z)`` and ``p0 . n``), against the 3x3 minors of the rows
``x, y, w`` of the view-projection (per view). That holds for every camera (perspective,
orthographic, calibrated) and for triangles that cross the near plane, whose clipped part
keeps the winding. A triangle is left out only where its determinant is below
``-TOLERANCE`` times the sum of the terms' magnitudes (float32 rounding stays far inside
that): what the GL would have culled anyway, so the pictures are the same
(``tests/gpu/test_facing.py``). One case is left open: the rasterizer snaps corners to
its sub-pixel grid, and a back face a fraction of a pixel across, a few degrees from
edge-on, could snap to the front; the GL would then draw a speck of a back face that the
host leaves out. No picture of the tests or of ``benchmarks/bit_identical.py`` differed.

Not used where a shader counts triangles by ``gl_PrimitiveID`` (the ``triangle`` output,
per-triangle data fetched per pixel), for the per-triangle textures' chunks, for a draw
drawn once (its corner rows are gone before the draw), nor for the shadow maps' depth pass,
which draws both faces.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from glshade.geometry import parallel

if TYPE_CHECKING:
    import moderngl

    from glshade.geometry.setup import Geometry
    from glshade.gpu.pool import BufferPool

#: A triangle is left out where its winding determinant is below minus this share of the
#: sum of its terms' magnitudes (a few degrees from edge-on at most).
TOLERANCE = 1e-2
#: Triangles from which a culled draw leaves its back faces out on the host (on the
#: 3 674-triangle bunny it gained nothing measurable: ``python benchmarks/dataset_job.py
#: --facing --meshes small``, docs/performance.md).
MIN_TRIANGLES = 4096
#: Whether culled draws leave their back faces out on the host at all (benchmarks flip it).
ENABLED = True


def minors(geom: Geometry) -> np.ndarray:
    """(4, m) float32 per-triangle minors of ``geom``'s corners (see the module text),
    component-major: ``(n_x, -n_y, n_z, p0 . n)`` with ``n = (p1 - p0) x (p2 - p0)``,
    formed in float64 block by block on the setup's threads."""
    m = geom.count
    out = np.empty((4, m), dtype=np.float32)

    def block(sl: slice) -> None:
        rows = geom.corners.block(sl)  # (3 components, 3 corners, k)
        p0 = rows[:, 0]
        e1, e2 = rows[:, 1] - p0, rows[:, 2] - p0
        nx = e1[1] * e2[2] - e1[2] * e2[1]
        ny = e1[2] * e2[0] - e1[0] * e2[2]
        nz = e1[0] * e2[1] - e1[1] * e2[0]
        o = out[:, sl]
        o[0], o[1], o[2] = nx, -ny, nz
        o[3] = p0[0] * nx + p0[1] * ny + p0[2] * nz

    parallel.for_blocks(m, block)
    return out


def view_minors(mvp: np.ndarray) -> np.ndarray:
    """(4,) float64: the 3x3 minors of the rows x, y, w of ``mvp`` (column j left out)."""
    rows = np.asarray(mvp, dtype=np.float64)[[0, 1, 3]]
    return np.array([np.linalg.det(np.delete(rows, j, axis=1)) for j in range(4)])


def front_or_near(tri_minors: np.ndarray, scale: np.ndarray, mvp: np.ndarray) -> np.ndarray:
    """Indices of the triangles that may face the eye under ``mvp``: all but those surely
    wound clockwise on the screen (``tri_minors`` from :func:`minors`, ``scale`` their
    magnitudes). Sums of rows, not a matrix product: BLAS's threads would spin beside
    the rasterizer's."""
    c = view_minors(mvp).astype(np.float32)
    a = np.abs(c) * np.float32(-TOLERANCE)
    s = tri_minors[0] * c[0]
    bound = scale[0] * a[0]
    for j in range(1, 4):  # the four terms, not triangles
        s += tri_minors[j] * c[j]
        bound += scale[j] * a[j]
    return np.flatnonzero(s >= bound)


@dataclass(eq=False)
class Facing:
    """One draw's triangles that may face the eye, as an index buffer: its per-triangle
    minors, and the indices of the last view's (:meth:`update`)."""

    minors: np.ndarray  # (4, m) float32
    scale: np.ndarray  # (4, m) float32: abs(minors)
    ibo: moderngl.Buffer  # room for every triangle's three indices (uint32)
    count: int = 0  # triangles in the index buffer
    key: bytes = field(default=b"")  # the view-projection of those

    @classmethod
    def of(cls, ctx: moderngl.Context, geom: Geometry, pool: BufferPool | None = None) -> Facing:
        tri = minors(geom)
        n = max(4, 12 * geom.count)
        ibo = ctx.buffer(reserve=n) if pool is None else pool.reserve(n)
        return cls(tri, np.abs(tri), ibo)

    def update(self, mvp: np.ndarray) -> int:
        """The triangles of this view into the index buffer (where ``mvp`` changed since
        the last view); their count."""
        key = np.ascontiguousarray(mvp, dtype=np.float64).tobytes()
        if key != self.key:
            keep = front_or_near(self.minors, self.scale, mvp).astype(np.uint32)
            idx = np.empty((len(keep), 3), dtype=np.uint32)
            np.multiply(keep, 3, out=idx[:, 0])
            np.add(idx[:, 0], 1, out=idx[:, 1])
            np.add(idx[:, 0], 2, out=idx[:, 2])
            if len(keep):
                self.ibo.write(idx)
            self.count, self.key = len(keep), key
        return self.count

    def release(self, pool: BufferPool | None = None) -> None:
        if pool is not None:
            pool.give(self.ibo)
        else:
            self.ibo.release()
