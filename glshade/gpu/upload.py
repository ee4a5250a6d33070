"""Uploads: one draw's numpy setup into GL buffers and textures, and back again after a
relight rewrote it.

A :class:`Draw` is the numpy setup of one mesh (:class:`~glshade.geometry.setup.DrawArrays`,
its plan and program) plus the GL objects it went up into (:class:`DrawBuffers`); the
vertex buffers and their vertex arrays are one
:class:`~glshade.gpu.vertex_array.VertexArray`. Nothing here sets uniforms
(:mod:`glshade.gpu.bind`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from glshade.geometry import setup
from glshade.gpu import facing as facing_mod
from glshade.gpu import layout, mapping
from glshade.gpu import limits as gl_limits
from glshade.gpu.limits import GLLimits
from glshade.gpu.pool import BufferPool
from glshade.gpu.textures import base_color_texture, emissive_texture
from glshade.gpu.uniforms import UNIT_TRI, set_uniform
from glshade.gpu.vertex_array import VertexArray
from glshade.methods.variant import Variant

if TYPE_CHECKING:
    from collections.abc import Callable

    import moderngl

#: texture path: triangles [first, stop) and their (data, flags) textures
Chunk = tuple[int, int, list["moderngl.Texture"]]

#: What a refused buffer's error suggests.
HINT = "render fewer triangles (or fewer lights) at a time"
#: Triangles per draw call on a software rasterizer (Mesa llvmpipe, softpipe), which waits
#: for each call to finish before the next: llvmpipe bins every triangle it sets up (about
#: 48 bytes per fragment input vec4, plus its edges) into scenes that its rasterizer
#: threads work through behind the setup, and on a large mesh the setup runs ahead by
#: hundreds of MiB (docs/performance.md, "Memory"). A GPU draws in one call.
SOFTWARE_CALL_TRIANGLES = 1 << 18


@dataclass(eq=False)
class DrawBuffers:
    """The GL objects of one draw.

    Attributes
    ----------
    vertices : VertexArray
        The per-corner geometry buffer (and the per-triangle records on the attribute
        path) with its vertex arrays.
    chunks : list of (first, stop, textures)
        Texture path: the RGBA32F (and R32UI flags) textures of triangles [first, stop).
    call_triangles : int
        Triangles per draw call, each finished before the next (a software rasterizer:
        :data:`SOFTWARE_CALL_TRIANGLES`); 0 draws each chunk in one call.
    base_texture : moderngl.Texture or None
        The mesh's base-colour texture (``shaders/material.glsl``).
    emissive_texture : moderngl.Texture or None
        Its emissive texture, where it has a base-colour texture and an emissive colour.
    facing : Facing or None
        The triangles that may face the eye, for a culled draw
        (:mod:`glshade.gpu.facing`; made by its first culled pass).
    """

    vertices: VertexArray
    chunks: list[Chunk] = field(default_factory=list)
    base_texture: moderngl.Texture | None = None
    emissive_texture: moderngl.Texture | None = None
    #: triangles per draw call, each waited for (0: the whole draw in one call)
    call_triangles: int = 0
    facing: facing_mod.Facing | None = None

    def objects(self) -> list[Any]:
        """Every GL object held (released with :meth:`release`)."""
        objs = [*self.vertices.objects(), self.base_texture, self.emissive_texture]
        objs += [] if self.facing is None else [self.facing.ibo]
        objs += [tex for _, _, texs in self.chunks for tex in texs]
        return [obj for obj in objs if obj is not None]

    def release(self) -> None:
        """Release every GL object (safe to call twice; the vertex buffers and per-triangle
        textures back to the pool, where there is one)."""
        pool = self.vertices.pool
        self.vertices.release()
        if self.facing is not None:
            self.facing.release(pool)
            self.facing = None
        for _, _, texs in self.chunks:
            for tex in texs:
                if pool is not None:
                    pool.give_texture(tex)
                else:
                    tex.release()
        for own in (self.base_texture, self.emissive_texture):
            if own is not None:
                own.release()
        self.chunks, self.base_texture, self.emissive_texture = [], None, None


@dataclass(frozen=True, eq=False)
class Draw:
    """One mesh's draw: its plan, numpy setup, program and the GL objects it went up into.

    Attributes
    ----------
    plan : DrawPlan
        The mesh, its method and the variant compiled.
    arrays : DrawArrays
        The numpy setup; a relight rewrites its staging arrays in place and replaces its
        ``shade``. The per-corner records live on in the vertex buffer only.
    prog : moderngl.Program
    defines : dict
        The program's defines (the variant's, and the outputs').
    index : int
        The mesh's index in the scene (the ``id`` output).
    uniforms : dict
        The method's own uniforms (:meth:`~glshade.methods.Method.uniforms`).
    buffers : DrawBuffers
    """

    plan: setup.DrawPlan
    arrays: setup.DrawArrays
    prog: moderngl.Program
    defines: dict[str, object]
    index: int
    uniforms: dict[str, object]
    buffers: DrawBuffers
    #: bytes of per-triangle data uploaded (records or texels; the host copy may be gone)
    staging_bytes: int = 0

    @property
    def item(self) -> Any:
        return self.plan.item

    @property
    def method(self) -> Any:
        return self.plan.method

    @property
    def variant(self) -> Variant:
        return self.plan.variant

    @property
    def geom(self) -> setup.Geometry:
        return self.arrays.geom

    @property
    def staging(self) -> layout.Staging:
        return self.arrays.staging

    @property
    def shade(self) -> Any:
        return self.arrays.shade

    @property
    def chunks(self) -> list[Chunk]:
        return self.buffers.chunks

    @property
    def layout(self) -> dict[str, int]:
        """Bytes uploaded per triangle: ``geometry`` (three corner records), and
        ``texture`` or ``shading`` (the per-triangle data) where there are any."""
        out = {"geometry": self.geometry_bytes // max(1, self.geom.count)}
        if self.variant.texture:
            out["texture"] = self.staging.bytes_per_triangle
        elif self.staging.records is not None:
            out["shading"] = self.staging.bytes_per_triangle
        return out

    @property
    def geometry_bytes(self) -> int:
        """Bytes uploaded into the per-corner geometry buffer (its spare records too)."""
        return int(self.buffers.vertices.uploaded[0])

    def render(self, prog: moderngl.Program | None = None, mvp: np.ndarray | None = None) -> None:
        """Draw the triangles with ``prog`` (default the draw's own): in one call, or chunk
        by chunk with each chunk's per-triangle textures bound (units 1 and 2, as
        :func:`~glshade.gpu.bind.bind_draw` sets).

        With ``mvp`` (a pass that culls back faces, seen through that view-projection) a
        draw that can leaves out the triangles that surely face away
        (:mod:`glshade.gpu.facing`): the same picture.

        With :attr:`DrawBuffers.call_triangles` the triangles go in calls of that many,
        each finished (``glFinish``) before the next, so that a software rasterizer holds
        one call's binned triangles at a time; the pictures are the same (same order,
        same depth tests). The texture path fetched per pixel stays one call a chunk: its
        ``gl_PrimitiveID`` counts from the chunk's first triangle.
        """
        prog = self.prog if prog is None else prog
        if mvp is not None and self.faces_on_host:  # the index buffer's triangles
            fs = self.buffers.facing
            if fs is None:
                pool = self.buffers.vertices.pool
                fs = self.buffers.facing = facing_mod.Facing.of(prog.ctx, self.geom, pool)
            self._calls(prog, 0, fs.update(mvp), fs.ibo)
            return
        if not self.chunks:
            self._calls(prog, 0, self.geom.count)
            return
        for a, b, texs in self.chunks:
            for unit, tex in enumerate(texs, start=UNIT_TRI):
                tex.use(unit)
            set_uniform(prog, "u_tri_base", a)
            self._calls(prog, a, b)

    @property
    def faces_on_host(self) -> bool:
        """Whether a culled pass of this draw leaves its back faces out on the host
        (:mod:`glshade.gpu.facing`): a mesh of :data:`~glshade.gpu.facing.MIN_TRIANGLES`
        or more whose corner rows stay (not drawn once), with no per-triangle texture and
        no shader counting triangles by ``gl_PrimitiveID`` (the ``triangle`` output)."""
        return (
            facing_mod.ENABLED
            and self.geom.count >= facing_mod.MIN_TRIANGLES
            and bool(self.geom.corners.blocks)
            and not self.variant.texture
            and "OUT_TRIANGLE" not in self.defines
        )

    @property
    def _split(self) -> bool:
        """Whether the calls may split a chunk (not where ``gl_PrimitiveID`` indexes the
        chunk's texture per pixel)."""
        return not (self.variant.texture and not self.variant.vertex_fetch)

    def _spans(self, a: int, b: int) -> list[tuple[int, int]]:
        """The triangle ranges of the calls that draw [a, b)."""
        step = self.buffers.call_triangles if self._split else 0
        step = step or max(1, b - a)
        return [(first, min(b, first + step)) for first in range(a, b, step)]

    def _calls(
        self, prog: moderngl.Program, a: int, b: int, index: moderngl.Buffer | None = None
    ) -> None:
        """Triangles [a, b) in the calls of :meth:`_spans`, each finished before the next
        (with ``index``, the triangles [a, b) of that index buffer)."""
        vertices = self.buffers.vertices
        for first, stop in self._spans(a, b):
            if first > a:
                vertices.finish()
            set_uniform(prog, "u_out_tri_base", first)  # the triangle output (gpu.outputs)
            vertices.render(prog, first=3 * first, vertices=3 * (stop - first), index=index)

    @property
    def calls(self) -> int:
        """Draw calls a frame (at least one): one a texture chunk, more on a software
        rasterizer (:attr:`DrawBuffers.call_triangles`)."""
        ranges = [(a, b) for a, b, _ in self.chunks] or [(0, self.geom.count)]
        return max(1, sum(len(self._spans(a, b)) for a, b in ranges))

    def describe(self) -> dict[str, Any]:
        """What ``RenderResult.info["draws"]`` says of this draw."""
        return {
            "mesh": self.item.mesh.name,
            "triangles": self.geom.count,
            "effects": self.variant.effects,
            "defines": self.defines,
            "bytes_per_triangle": dict(self.layout),
            "culled_triangles": self.shade.stats,
            "mesh_report": self.item.report(),
        }

    def gl_objects(self) -> list[Any]:
        """The GL objects this draw holds (released with it)."""
        return self.buffers.objects()

    def release(self) -> None:
        """Release the GL objects (the numpy setup stays)."""
        self.buffers.release()


def make_draw(
    ctx: moderngl.Context,
    limits: GLLimits,
    plan: setup.ScenePlan,
    draw: setup.DrawPlan,
    prog: moderngl.Program,
    defines: dict[str, object],
    index: int,
    *,
    once: bool = False,
    pool: BufferPool | None = None,
) -> Draw:
    """Set up one mesh's draw in numpy and upload it for ``prog``.

    ``pool``: where the vertex buffers come from and go back to (:mod:`glshade.gpu.pool`).
    ``once``: the draw is drawn as it is and never relit nor moved (a
    :meth:`~glshade.Renderer.render`): the float64 geometry and the relight cache go
    before the upload (:func:`~glshade.geometry.setup.forget_reuse`) and the host copy of
    the per-triangle data after it, so that the upload and the draw find only the GL's
    copies alive.

    Raises
    ------
    RenderError
        The GL refused a buffer or texture (too large): nothing made stays.
    """
    in_place = mapping.InPlace.of(ctx, limits, draw, pool)
    try:
        arrays = setup.setup_draw(plan, draw, once=once, alloc=in_place)
        in_place.unmap()  # before anything else reaches the GL
        if once:
            setup.forget_reuse(arrays)
        uniforms = draw.method.uniforms(draw.item, plan.offset, plan.scale)
        staging_bytes = int(arrays.staging.nbytes)
        buffers = upload_draw(ctx, limits, draw, arrays, prog, pool, in_place)
    except BaseException:
        in_place.discard()
        raise
    # records formed in their buffer: the host views of them go, as after a one-shot upload
    arrays = _uploaded(arrays, once or "records" in in_place.formed)
    records = buffers.vertices.records
    if records is not None:  # the vertex arrays read the layout only, not the values
        buffers.vertices.records = (records[0], arrays.staging)
    return Draw(draw, arrays, prog, defines, index, uniforms, buffers, staging_bytes)


def upload_draw(
    ctx: moderngl.Context,
    limits: GLLimits,
    plan: setup.DrawPlan,
    arrays: setup.DrawArrays,
    prog: moderngl.Program,
    pool: BufferPool | None = None,
    in_place: mapping.InPlace | None = None,
) -> DrawBuffers:
    """The buffers (or textures) of one mesh's draw, its base-colour texture and its
    vertex array for ``prog`` (the vertex buffers from ``pool``, where given; those
    ``in_place`` formed already taken as they are).

    Raises
    ------
    RenderError
        The GL refused a buffer or texture (too large): nothing made stays.
    """
    variant, staging = plan.variant, arrays.staging
    name = plan.item.mesh.name
    out = DrawBuffers(VertexArray(ctx, pool), call_triangles=call_triangles(limits))
    new = ctx.buffer if pool is None else pool.buffer
    # each buffer formed in place is taken out of in_place as the draw takes it: what a
    # failure leaves there, the caller's in_place.discard() releases
    formed = {} if in_place is None else in_place.buffers
    try:
        gv = arrays.corners
        what = f"the {gv.nbytes / 2**20:.0f} MiB vertex buffer of {name!r}"
        with gl_limits.refused(what, limits, HINT):
            if "corners" in formed:
                vbo, nbytes, spare = formed.pop("corners")
                out.vertices.buffer(vbo, arrays.parts, nbytes + spare)
            elif spare := layout.spare_corner_bytes(variant, gv.shape[2]):
                out.vertices.buffer(_padded(ctx, pool, gv, spare), arrays.parts, gv.nbytes + spare)
            else:
                out.vertices.buffer(new(gv), arrays.parts, gv.nbytes)
        if variant.texture:
            out.chunks = texture_chunks(staging, ctx, limits, pool)
        elif staging.records is not None:
            mib = staging.records.nbytes / 2**20
            what = f"the {mib:.0f} MiB per-triangle buffer of {name!r}"
            with gl_limits.refused(what, limits, HINT):
                if "records" in formed:
                    out.vertices.per_triangle(formed.pop("records")[0], staging)
                else:
                    out.vertices.per_triangle(new(staging.records), staging)
        if variant.base_texture:
            out.base_texture = base_color_texture(ctx, plan.item.mesh, limits)
            if variant.emissive:
                out.emissive_texture = emissive_texture(ctx, plan.item.mesh, limits)
        out.vertices.instance(prog)
    except BaseException:  # nothing made so far outlives a failed upload
        out.release()
        raise
    return out


def _uploaded(arrays: setup.DrawArrays, once: bool = False) -> setup.DrawArrays:
    """``arrays`` without the host copy of the per-corner records once they are in their
    vertex buffer (36 to 72 bytes a triangle, never read again); with ``once`` without the
    per-triangle upload arrays either (a relight would rewrite them), which keep their
    widths, so that :attr:`Draw.layout` still tells the bytes per triangle."""
    corners = np.empty((0, *arrays.corners.shape[1:]), np.float32)
    if not once:
        return replace(arrays, corners=corners)
    st = arrays.staging

    def empty(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else np.empty((0, *a.shape[1:]), a.dtype)

    st = replace(
        st, records=empty(st.records), texels=empty(st.texels), flag_texels=empty(st.flag_texels)
    )
    shade = replace(arrays.shade, tri=None, flags=None)  # views into the staging arrays
    return replace(arrays, corners=corners, staging=st, shade=shade)


def call_triangles(limits: GLLimits) -> int:
    """Triangles per draw call for this GL: :data:`SOFTWARE_CALL_TRIANGLES` on a software
    rasterizer (:attr:`~glshade.gpu.limits.GLLimits.software`), else 0 (one call)."""
    return SOFTWARE_CALL_TRIANGLES if limits.software else 0


def _chunk_data(staging: layout.Staging, a: int, b: int) -> tuple[np.ndarray, np.ndarray | None]:
    """The texels (and flag texels) of triangles [a, b), padded to whole rows."""
    w, n4 = staging.width, staging.vec4s
    assert staging.texels is not None, "chunks of the texture path only"
    texels = _rows(staging.texels[a * n4 : b * n4], w)
    flags = None if staging.flag_texels is None else _rows(staging.flag_texels[a:b], w)
    return texels, flags


def _rows(data: np.ndarray, w: int) -> np.ndarray:
    """``data`` (n, ...) padded with zeros to a multiple of ``w`` rows (at least one row)."""
    n = max(1, -(-len(data) // w)) * w
    if n == len(data):
        return data
    out = np.zeros((n, *data.shape[1:]), dtype=data.dtype)
    out[: len(data)] = data
    return out


def texture_chunks(
    staging: layout.Staging,
    ctx: moderngl.Context,
    limits: GLLimits,
    pool: BufferPool | None = None,
) -> list[Chunk]:
    """RGBA32F (and R32UI flags) textures of the texture path: one set per chunk of
    triangles [a, b) whose texture fits GL_MAX_TEXTURE_SIZE rows (one chunk unless the
    mesh is very large; :func:`~glshade.gpu.limits.texture_chunks`), from ``pool`` where
    given."""
    make = ctx.texture if pool is None else pool.texture
    w = staging.width
    top = limits.max_texture_size
    out: list[Chunk] = []
    try:
        for a, b in gl_limits.texture_chunks(staging.m, staging.vec4s, w, top):
            texels, flags = _chunk_data(staging, a, b)
            texs: list[moderngl.Texture] = []
            out.append((a, b, texs))
            with gl_limits.refused(f"a {w}x{len(texels) // w} RGBA32F texture", limits):
                texs.append(make((w, len(texels) // w), 4, texels, dtype="f4"))
                if flags is not None:
                    texs.append(make((w, len(flags) // w), 1, flags, dtype="u4"))
            for tex in texs:
                tex.filter = (ctx.NEAREST, ctx.NEAREST)
    except BaseException:
        for _, _, texs in out:
            for tex in texs:
                tex.release()
        raise
    return out


def block_writer(d: Draw) -> Callable[[slice], None] | None:
    """``upload(slice)``: upload those triangles' records of the attribute path (a relight
    calls it as each block is done, overlapping the upload with the next blocks' numpy);
    None for the texture path, which uploads whole textures after (:func:`write_staging`)."""
    records, vbo = d.staging.records, d.buffers.vertices.records_buffer
    if records is None or vbo is None:
        return None
    size = records.shape[1] * records.itemsize

    def upload(sl: slice) -> None:
        vbo.write(records[sl], offset=sl.start * size)

    return upload


def _padded(
    ctx: moderngl.Context, pool: BufferPool | None, gv: np.ndarray, spare: int
) -> moderngl.Buffer:
    """A buffer of the (m, 3, k) per-corner records ``gv`` and ``spare`` zero bytes after
    them (:func:`~glshade.gpu.layout.spare_corner_bytes`: read by the last vertices'
    ``in_corner1``, ``in_corner2``, never drawn)."""
    n = gv.nbytes + spare
    vbo = ctx.buffer(reserve=n) if pool is None else pool.reserve(n)
    vbo.write(gv)
    vbo.write(np.zeros(spare, np.uint8), offset=gv.nbytes)
    return vbo


def write_staging(d: Draw) -> None:
    """Upload a draw's per-triangle arrays again after a relight rewrote them."""
    st = d.staging
    vbo = d.buffers.vertices.records_buffer
    if st.records is not None and vbo is not None:
        vbo.write(st.records)
    elif st.texels is not None:
        for a, b, texs in d.chunks:
            texels, flags = _chunk_data(st, a, b)
            texs[0].write(texels)
            if flags is not None:
                texs[1].write(flags)


def lut_texture(
    ctx: moderngl.Context, limits: GLLimits, shininess: float, n: int
) -> moderngl.Texture:
    """The specular lookup table ``x**shininess`` at ``n`` points of [0, 1], an R32F
    texture sampled linearly and clamped to its ends."""
    x = np.linspace(0.0, 1.0, n)
    table = (x**shininess).astype(np.float32)
    with gl_limits.refused(f"a {n}-texel specular lookup texture", limits):
        tex = ctx.texture((n, 1), 1, table.tobytes(), dtype="f4")
    tex.filter = (ctx.LINEAR, ctx.LINEAR)
    tex.repeat_x = tex.repeat_y = False
    return tex
