"""The one vertex-array wrapper of a draw: its per-corner buffers, the per-triangle records
read at each triangle's provoking vertex, and one moderngl vertex array per program (and
per index buffer) over them, as moderngl-window's ``opengl/vao.py`` keeps them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

from glshade.gpu import layout
from glshade.gpu.pool import BufferPool

if TYPE_CHECKING:
    import moderngl

#: (attribute name, moderngl format, bytes) of one part of a vertex record
Part = tuple[str, str, int]


class VertexArray:
    """The vertex buffers of one draw and the moderngl vertex arrays over them, one per
    program that draws it (made on first use, released with the buffers).

    Per-vertex buffers take a list of parts; a buffer of per-triangle records
    (:class:`~glshade.gpu.layout.Staging`) is read at each triangle's first
    (provoking) vertex. Attributes a program does not have are skipped (padding).
    """

    def __init__(self, ctx: moderngl.Context, pool: BufferPool | None = None) -> None:
        self._ctx = ctx
        #: where the buffers go on release (kept for the next prepare), if anywhere
        self.pool = pool
        self.buffers: list[tuple[moderngl.Buffer, list[Part]]] = []
        #: bytes uploaded into each of :attr:`buffers`
        self.uploaded: list[int] = []
        self.records: tuple[moderngl.Buffer, layout.Staging] | None = None
        self._vaos: dict[tuple[int, int | None], moderngl.VertexArray] = {}

    def buffer(
        self, vbo: moderngl.Buffer, parts: list[Part], nbytes: int | None = None
    ) -> moderngl.Buffer:
        """Add a per-vertex buffer whose records are ``parts``, ``nbytes`` of it uploaded
        (default its size; a buffer from the pool may be longer than its data)."""
        self.buffers.append((vbo, parts))
        self.uploaded.append(vbo.size if nbytes is None else nbytes)
        return vbo

    def per_triangle(self, vbo: moderngl.Buffer, staging: layout.Staging) -> moderngl.Buffer:
        """Add the buffer of per-triangle records laid out as ``staging``."""
        self.records = (vbo, staging)
        return vbo

    @property
    def records_buffer(self) -> moderngl.Buffer | None:
        """The per-triangle records' buffer (None on the texture path or without any)."""
        return None if self.records is None else self.records[0]

    def instance(
        self, prog: moderngl.Program, index: moderngl.Buffer | None = None
    ) -> moderngl.VertexArray:
        """The vertex array of these buffers for ``prog`` (cached per program), drawn
        through the uint32 ``index`` buffer where given."""
        key = (prog.glo, None if index is None else index.glo)
        vao = self._vaos.get(key)
        if vao is None:
            vao = self._make(prog, index)
            self._vaos[key] = vao
        return vao

    def _make(
        self, prog: moderngl.Program, index: moderngl.Buffer | None = None
    ) -> moderngl.VertexArray:
        content = []
        for vbo, parts in self.buffers:
            fmt, names = _attributes(prog, parts)
            if names:
                content.append((vbo, fmt, *names))
        vao = self._ctx.vertex_array(prog, content, index_buffer=index, index_element_size=4)
        if "in_corner1" in prog:  # the next two positions: the provoking vertex's triangle's
            vbo, parts = self.buffers[0]
            stride = sum(nbytes for _, _, nbytes in parts)
            assert parts[0][0] == "in_position", "positions lead every per-corner record"
            for j in (1, 2):
                loc = _attribute(prog, f"in_corner{j}").location
                vao.bind(loc, "f", vbo, "3f", offset=j * stride, stride=stride)
        if self.records is None:
            return vao
        vbo, st = self.records
        stride = st.vertex_stride
        if st.vec4s and st.attribute in prog:
            loc = _attribute(prog, st.attribute).location
            for k in range(st.vec4s):
                vao.bind(loc + k, "f", vbo, "4f", offset=16 * k, stride=stride)
        if st.flags_word is not None and "in_flags" in prog:
            loc = _attribute(prog, "in_flags").location
            vao.bind(loc, "i", vbo, "1u", offset=4 * st.flags_word, stride=stride)
        return vao

    def render(
        self,
        prog: moderngl.Program,
        first: int = 0,
        vertices: int = -1,
        index: moderngl.Buffer | None = None,
    ) -> None:
        """Draw ``vertices`` vertices (as triangles) from ``first`` with ``prog``: the
        vertex records themselves, or with ``index`` the indices from ``first`` on."""
        self.instance(prog, index).render(first=first, vertices=vertices)

    def finish(self) -> None:
        """Wait until every draw so far has finished (``glFinish``)."""
        self._ctx.finish()

    def objects(self) -> list[Any]:
        """The GL objects held: the vertex arrays, then the buffers."""
        out: list[Any] = [*self._vaos.values(), *(vbo for vbo, _ in self.buffers)]
        if self.records is not None:
            out.append(self.records[0])
        return out

    def release(self) -> None:
        """Release the vertex arrays and the buffers (the buffers back to the pool, where
        there is one)."""
        for vao in self._vaos.values():
            vao.release()
        vbos = [vbo for vbo, _ in self.buffers] + (
            [] if self.records is None else [self.records[0]]
        )
        for vbo in vbos:
            if self.pool is not None:
                self.pool.give(vbo)
            else:
                vbo.release()
        self._vaos.clear()
        self.buffers, self.uploaded = [], []
        self.records = None


def _attributes(prog: moderngl.Program, parts: list[Part]) -> tuple[str, list[str]]:
    """A moderngl buffer format over ``(name, fmt, bytes)`` parts, skipping attributes the
    program does not have (replaced by padding)."""
    fmt, names = [], []
    for name, f, nbytes in parts:
        if name and name in prog:
            fmt.append(f)
            names.append(name)
        else:
            fmt.append(f"{nbytes}x")
    return " ".join(fmt), names


def _attribute(prog: moderngl.Program, name: str) -> moderngl.Attribute:
    """The vertex input ``name`` of ``prog`` (the caller checked that the program has it)."""
    return cast("moderngl.Attribute", prog[name])
