"""Render targets: the framebuffers a pass draws into and the MSAA resolve target.

A :class:`RenderTargets` keeps the last size's targets (a batch of same-sized renders makes
them once) and releases them when the size, samples or outputs change.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from glshade.errors import RenderError
from glshade.gpu import limits as gl_limits
from glshade.gpu import outputs as outputs_mod

if TYPE_CHECKING:
    import moderngl

Size = tuple[int, int]


class RenderTargets:
    """The cached (draw, resolve) framebuffers of one context.

    The resolve target holds the colour as an RGBA32F texture (:attr:`resolved_color`,
    which the 8-bit read-back samples), then one renderbuffer per extra output
    (:mod:`glshade.gpu.outputs`) and the depth buffer. With MSAA (``samples > 0``) the
    pass draws into multisampled renderbuffers of the same layout that are resolved into
    it; without, the draw and resolve targets are one.
    """

    def __init__(self, ctx: moderngl.Context, limits: gl_limits.GLLimits) -> None:
        self._ctx = ctx
        self._limits = limits
        self._objects: list[Any] = []
        self._key: tuple | None = None
        self._resolve_index = 0

    def get(
        self, size: Size, samples: int, extra: tuple[str, ...] = ()
    ) -> tuple[moderngl.Framebuffer, moderngl.Framebuffer]:
        """(draw, resolve) framebuffers of ``size`` with ``samples`` (0: no MSAA) and the
        ``extra`` output targets, made anew only when one of them changed.

        Raises
        ------
        RenderError
            The GL refused a target (none is kept).
        """
        key = (size, samples, tuple(extra))
        if self._key != key:
            self.release()
            self._objects = self._make(size, samples, extra)
            self._key = key
        return self._objects[-1], self._objects[self._resolve_index]

    @property
    def resolved_color(self) -> moderngl.Texture:
        """The resolved colour texture of the current targets."""
        return self._objects[0]

    def objects(self) -> list[Any]:
        """The GL objects of the current targets (none before the first :meth:`get`)."""
        return list(self._objects)

    def _make(self, size: Size, samples: int, extra: tuple[str, ...]) -> list[Any]:
        ctx = self._ctx
        objs: list[Any] = []

        def colours(n_samples: int) -> list[moderngl.Texture | moderngl.Renderbuffer]:
            out: list[moderngl.Texture | moderngl.Renderbuffer]
            if n_samples == 0:  # the resolved colour: a texture the 8-bit pass reads
                tex = ctx.texture(size, 4, dtype="f4")
                tex.filter = (ctx.NEAREST, ctx.NEAREST)
                out = [tex]
            else:
                out = [ctx.renderbuffer(size, 4, samples=n_samples, dtype="f4")]
            for name in extra:
                comps, dtype = outputs_mod.FORMATS[name]
                out.append(ctx.renderbuffer(size, comps, samples=n_samples, dtype=dtype))
            return out

        try:
            with gl_limits.refused(gl_limits.describe_target(size, samples), self._limits):
                cols = colours(0)
                objs += [*cols, ctx.depth_renderbuffer(size)]
                objs.append(ctx.framebuffer(cols, objs[len(cols)]))
                self._resolve_index = len(objs) - 1
                if samples > 0:
                    mcols = colours(samples)
                    objs += [*mcols, ctx.depth_renderbuffer(size, samples=samples)]
                    objs.append(ctx.framebuffer(mcols, objs[-1]))
        except RenderError:
            release_objects(ctx, objs)
            raise
        return objs

    def release(self) -> None:
        """Release the current targets (the next :meth:`get` makes new ones)."""
        if self._objects:
            release_objects(self._ctx, self._objects)
        self._objects = []
        self._key = None


def release_objects(ctx: moderngl.Context, objs: list[Any]) -> None:
    # Bind the default framebuffer first: moderngl re-binds the last used framebuffer
    # after creating one, and re-binding a deleted name is GL_INVALID_OPERATION (every
    # render that changed size or samples left it).
    ctx.detect_framebuffer(0).use()
    for obj in objs:
        obj.release()
