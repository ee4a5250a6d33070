"""8-bit colour read-back: the resolved float colour encoded to RGBA8 on the GPU.

When the only colour a render writes is an 8-bit PNG, reading the float RGBA target back
(16 bytes a pixel) to encode it with numpy costs more than the draw. Instead one
full-screen pass samples the resolved float colour (``texelFetch``, no filtering) and
writes each channel's 8-bit value into an RGBA8UI target, which is read back as
``(h, w, 4)`` uint8 — 4 bytes a pixel, row 0 on top (the pass flips the rows, so the array
is contiguous and needs no copy to be written).

The pass encodes by the same tables as the CPU (:mod:`glshade.imaging.encode`): the value
at the start of the pixel's bin (one of 4096 over [0, 1]) is looked up and raised by one
where the pixel lies at or past the next threshold. Both are one texel of the bin (an
RG32F table: the start value and its threshold), so a channel costs one texture fetch;
the two dependent fetches of the value and then its threshold took about a quarter more
of the pass's CPU time on Mesa llvmpipe. Every step is exact in float32 (the
multiplication by 4096 is a power of two, the comparisons are of the same floats), so the
bytes equal :func:`glshade.imaging.srgb.to_uint8` of the float read bit for bit: the
colour channels through the sRGB curve (or linear), alpha linear, NaN as 0 and +inf as 1.
On a software rasterizer the pass can also take the multisampled colour itself
(:meth:`Encoder8.encode` with ``samples``): it averages each pixel's samples in the order
and by the operations of Mesa llvmpipe's MSAA resolve (the same floats, bit for bit, which
``tests/gpu/test_readback.py`` checks), so the resolve's blit and its float target are
skipped for a render read only as 8 bits. A GPU resolves in its own hardware order, so
there the blit stays.
(A blit into an ``SRGB8_ALPHA8`` target with ``GL_FRAMEBUFFER_SRGB`` is faster on Mesa
llvmpipe but rounds through Mesa's approximate conversion: about 18 % of the pixels of a
random image come out one step off, so glshade does not use it.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from glshade.errors import RenderError
from glshade.gpu import limits as gl_limits
from glshade.gpu.uniforms import uniform

if TYPE_CHECKING:
    import moderngl

#: What :meth:`glshade.gpu.renderer.Renderer.read` can hand back as the colour: the float
#: RGBA (``result.color``), or 8-bit RGBA encoded on the GPU (``result.color8``).
COLOR_READS = ("float", "srgb8", "linear8")
#: The PNG encoding of each 8-bit read.
ENCODING = {"srgb8": "srgb", "linear8": "linear"}

_VERTEX = """#version 330
void main() {
    // one triangle covering the viewport: (-1,-1), (3,-1), (-1,3)
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
}
"""

_FRAGMENT = """#version 330
#ifdef SAMPLES
uniform sampler2DMS u_color;  // the multisampled linear float RGBA, resolved here
#else
uniform sampler2D u_color;   // the resolved linear float RGBA
#endif
// (4096, 2) RG32F, per bin: the value at its start (an integer) and that value's threshold
// to the next (+inf for 255); row 0 colour, row 1 alpha
uniform sampler2D u_bins;
uniform int u_height;
out uvec4 o_color;

uint q(float x, int row) {
    if (isnan(x)) x = 0.0;
    x = clamp(x, 0.0, 1.0);
    int i = min(int(x * 4096.0), 4095);
    vec2 bin = texelFetch(u_bins, ivec2(i, row), 0).rg;
    return uint(bin.x) + uint(x >= bin.y);
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 t = ivec2(p.x, u_height - 1 - p.y);  // row 0 on top
    vec4 c = texelFetch(u_color, t, 0);
#ifdef SAMPLES
    // the resolve, as Mesa llvmpipe's blit does it: the samples summed in order, then
    // times 1/N (exact: N is a power of two)
    for (int s = 1; s < SAMPLES; ++s) c += texelFetch(u_color, t, s);
    c *= 1.0 / float(SAMPLES);
#endif
    o_color = uvec4(q(c.r, 0), q(c.g, 0), q(c.b, 0), q(c.a, 1));
}
"""


def check_color_read(value: object) -> str:
    """``value`` if it is one of :data:`COLOR_READS`, else a RenderError."""
    if not isinstance(value, str) or value not in COLOR_READS:
        raise RenderError(f"color = {value!r}; use one of: {', '.join(COLOR_READS)}")
    return value


def _bins(encoding: str) -> np.ndarray:
    """(2, 4096, 2) float32: per bin of :func:`~glshade.imaging.encode.tables`, the value
    at its start and that value's threshold (row 0 the colour channels' curve, row 1
    alpha's, linear)."""
    from glshade.imaging.encode import BINS, tables
    from glshade.imaging.srgb import linear_to_srgb

    assert BINS == 4096, "the pass's q() indexes 4096 bins"
    f32 = np.dtype(np.float32)
    out = np.empty((2, BINS, 2), dtype=np.float32)
    for row, curve in enumerate((linear_to_srgb if encoding == "srgb" else None, None)):
        thr, start = tables(curve, f32)
        out[row, :, 0] = start  # 0..255: exact in float32
        out[row, :, 1] = thr[start]
    return out


class Encoder8:
    """The 8-bit pass of one context: its program, table textures (per encoding) and the
    last size's RGBA8UI target, made on first use and kept (like the renderer's target)."""

    def __init__(
        self,
        ctx: moderngl.Context,
        limits: gl_limits.GLLimits,
        finish: Callable[[], None] | None = None,
    ) -> None:
        self.ctx = ctx
        self.limits = limits
        #: waits for the pass before the read (GLContext.finish: without the GIL)
        self._finish = finish
        #: the pass's (program, vertex array) per sample count (0: the resolved texture)
        self._progs: dict[int, tuple[moderngl.Program, moderngl.VertexArray]] = {}
        self._tables: dict[str, moderngl.Texture] = {}
        self._target: tuple[moderngl.Renderbuffer, moderngl.Framebuffer] | None = None
        self._size: tuple[int, int] | None = None

    def objects(self) -> list[Any]:
        """The GL objects it holds."""
        out: list[Any] = [o for pair in self._progs.values() for o in pair]
        return out + list(self._tables.values()) + list(self._target or ())

    def _program(self, samples: int = 0) -> tuple[moderngl.Program, moderngl.VertexArray]:
        """The pass's program for a colour of ``samples`` (0: resolved) and its
        (attribute-less) vertex array, made on first use."""
        got = self._progs.get(samples)
        if got is None:
            ctx = self.ctx
            source = _FRAGMENT
            if samples:
                source = source.replace(
                    "#version 330\n", f"#version 330\n#define SAMPLES {samples}\n"
                )
            prog = ctx.program(vertex_shader=_VERTEX, fragment_shader=source)
            try:
                vao = ctx.vertex_array(prog, [])
            except BaseException:
                prog.release()
                raise
            uniform(prog, "u_color").value = 0
            uniform(prog, "u_bins").value = 1
            got = self._progs[samples] = (prog, vao)
        return got

    def _table_texture(self, encoding: str) -> moderngl.Texture:
        tex = self._tables.get(encoding)
        if tex is None:
            bins = _bins(encoding)
            ctx = self.ctx
            tex = ctx.texture((bins.shape[1], 2), 2, bins.tobytes(), dtype="f4")
            tex.filter = (ctx.NEAREST, ctx.NEAREST)
            self._tables[encoding] = tex
        return tex

    def _framebuffer(self, size: tuple[int, int]) -> moderngl.Framebuffer:
        if self._size != size:
            self._release_target()
            ctx = self.ctx
            w, h = size
            with gl_limits.refused(f"a {w}x{h} RGBA8UI target (8-bit read-back)", self.limits):
                rb = ctx.renderbuffer(size, 4, dtype="u1")
                try:
                    fbo = ctx.framebuffer([rb])
                except BaseException:
                    rb.release()
                    raise
            self._target, self._size = (rb, fbo), size
        assert self._target is not None  # made above for this size, or kept from the last
        return self._target[1]

    def encode(
        self, color_texture, size: tuple[int, int], color: str, samples: int = 0
    ) -> np.ndarray:
        """(h, w, 4) uint8, row 0 on top: ``color_texture`` (the float RGBA of ``size``:
        resolved, or with ``samples`` a multisampled texture of that many samples, resolved
        in the pass) encoded as ``color`` (``"srgb8"`` or ``"linear8"``)."""
        ctx = self.ctx
        prog, vao = self._program(samples)
        bins = self._table_texture(ENCODING[color])
        try:
            fbo = self._framebuffer(size)
        except RenderError:
            ctx.detect_framebuffer(0).use()
            raise
        w, h = size
        fbo.use()
        ctx.viewport = (0, 0, w, h)
        ctx.disable(ctx.DEPTH_TEST | ctx.CULL_FACE | ctx.BLEND)
        color_texture.use(0)
        bins.use(1)
        uniform(prog, "u_height").value = h
        vao.render(vertices=3)
        if self._finish is not None:  # the wait, GIL-free: the read that follows only copies
            self._finish()
        out = np.empty((h, w, 4), dtype=np.uint8)
        fbo.read_into(out, components=4, dtype="u1")
        return out

    def _release_target(self) -> None:
        if self._target is not None:
            self.ctx.detect_framebuffer(0).use()  # see Renderer._release_target
            for obj in reversed(self._target):
                obj.release()
        self._target, self._size = None, None

    def release(self) -> None:
        self._release_target()
        for tex in self._tables.values():
            tex.release()
        self._tables.clear()
        for prog, vao in self._progs.values():
            vao.release()
            prog.release()
        self._progs.clear()
