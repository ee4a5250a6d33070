"""The GL upload layout: how one draw's arrays are laid out for the GPU (numpy only).

:class:`Staging` holds the per-triangle upload arrays that the numpy setup writes into
(one record per triangle read at the provoking vertex, or RGBA32F texels where the
attributes are too few) and knows their strides; :func:`corner_records` packs the
per-corner positions and normals. Nothing here talks to OpenGL: :mod:`glshade.gpu.renderer`
turns these arrays into buffers, textures and vertex arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glshade.geometry import parallel
from glshade.methods.variant import Variant


@dataclass(eq=False)
class Staging:
    """A draw's per-triangle upload arrays, written by
    :func:`glshade.geometry.setup.shading` in place and
    rewritten by every relight.

    Attributes take one *record* per triangle, not one per corner: triangle t's record
    starts at byte ``t * R`` and the per-triangle attributes use a vertex stride of
    ``R / 3``, so vertex ``3 t`` — the provoking vertex under the first-vertex convention,
    the only one flat inputs are read from — lands on it. The other two vertices read
    bytes of neighbouring records that no flat input ever uses. R is the data rounded up
    to a multiple of 3 words, and a spare record at the end keeps the last vertices'
    reads inside the buffer. This uploads a third of the per-corner copies, and a relight
    writes the float32 values once, where they are computed.

    The texture path (too many lights for the attributes) keeps ``vec4s`` RGBA32F texels
    per triangle in rows of ``width`` texels, and the flags in an R32UI texture.
    """

    vec4s: int
    floats: int
    flags_word: int | None  # word of the flags in a record (attributes) or None
    records: np.ndarray | None = None  # (m + 1, R / 4) float32 (attributes)
    texels: np.ndarray | None = None  # (rows * width, 4) float32 (texture)
    flag_texels: np.ndarray | None = None  # (rows * width,) uint32 (texture)
    width: int = 0
    m: int = 0
    attribute: str = "in_tri"  # the shader's name of the per-triangle vec4 array

    @classmethod
    def of(cls, variant: Variant, m: int) -> Staging:
        floats = variant.upload_floats
        n4 = -(-floats // 4)
        st = cls(n4, floats, None, m=m, width=variant.texture_width)
        if variant.gpu_controls:
            st.attribute = "in_src"
        if variant.texture:
            w = variant.texture_width
            st.texels = np.zeros((max(1, -(-m * n4 // w)) * w, 4), dtype=np.float32)
            if variant.upload_flags:
                st.flag_texels = np.zeros(max(1, -(-m // w)) * w, dtype=np.uint32)
            return st
        words = 4 * n4 + bool(variant.upload_flags)
        if not words:
            return st
        if variant.upload_flags:
            st.flags_word = 4 * n4
        record = 3 * -(-words // 3)
        st.records = np.zeros((m + 1, record), dtype=np.float32)
        return st

    @property
    def views(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(tri (m, floats) float32, flags (m,) uint32) views for
        :func:`glshade.geometry.setup.shading`."""
        m, k = self.m, self.floats
        if self.texels is not None:
            tri = self.texels[: m * self.vec4s].reshape(m, 4 * self.vec4s)[:, :k]
            flags = None if self.flag_texels is None else self.flag_texels[:m]
            return (tri if k else None), flags
        if self.records is None:
            return None, None
        tri = self.records[:m, :k] if k else None
        flags = None
        if self.flags_word is not None:
            flags = self.records.view(np.uint32)[:m, self.flags_word]
        return tri, flags

    @property
    def vertex_stride(self) -> int:
        return self.records.shape[1] * 4 // 3

    @property
    def bytes_per_triangle(self) -> int:
        if self.records is not None:
            return self.records.shape[1] * 4
        return 16 * self.vec4s + 4 * (self.flag_texels is not None)

    @property
    def nbytes(self) -> int:
        """Bytes of every upload array."""
        arrays = (self.records, self.texels, self.flag_texels)
        return sum(a.nbytes for a in arrays if a is not None)


def corner_records(variant: Variant, geom) -> tuple[np.ndarray, list]:
    """(m, 3, k) float32 per-corner records of ``geom`` (a
    :class:`glshade.geometry.setup.Geometry`) — the position, and the vertex normal for
    methods that take it — and their attribute parts [(name, format, bytes)]. The
    barycentric corner is not uploaded: the vertex shader takes it from ``gl_VertexID % 3``."""
    with_normal = variant.method.vertex_normal
    gv = np.empty((geom.count, 3, 6 if with_normal else 3), dtype=np.float32)

    def block(sl: slice) -> None:  # positions from the setup's component-major rows
        rows = geom.corners.block(sl)
        for k in range(3):  # corners and components, never triangles
            for c in range(3):
                gv[sl, k, c] = rows[c, k]

    parallel.for_blocks(geom.count, block)
    parts = [("in_position", "3f", 12)]
    if with_normal:
        gv[..., 3:] = geom.normals
        parts.append(("in_normal", "3f", 12))
    return gv, parts

