"""Render targets: the framebuffers a pass draws into and the MSAA resolve target.

A :class:`RenderTargets` keeps the last size's targets (a batch of same-sized renders makes
them once) and releases them when the size, samples or outputs change.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from glshade.gpu import limits as gl_limits
from glshade.gpu import outputs as outputs_mod

if TYPE_CHECKING:
    import moderngl

Size = tuple[int, int]


class RenderTargets:
    """The cached (draw, resolve) framebuffers of one context.

    The resolve target holds the colour as an RGBA32F texture (:attr:`resolved_color`,
    which the 8-bit read-back samples) and the depth buffer. Without MSAA the one pass
    draws into it, with the extra outputs (:mod:`glshade.gpu.outputs`) after the colour;
    with MSAA (``samples > 0``) the colour pass draws into multisampled renderbuffers
    resolved into it, and the outputs come from a second, single-sampled pass into a
    data target of their own (every value at the pixel centre, never blended).
    """

    def __init__(self, ctx: moderngl.Context, limits: gl_limits.GLLimits) -> None:
        self._ctx = ctx
        self._limits = limits
        self._objects: list[Any] = []
        self._key: tuple | None = None
        self._fbos: tuple = ()

    def get(
        self, size: Size, samples: int, outputs: tuple[str, ...] = ()
    ) -> tuple[moderngl.Framebuffer, moderngl.Framebuffer, moderngl.Framebuffer]:
        """(draw, resolve, data) framebuffers of ``size`` with ``samples`` (0: no MSAA)
        for ``outputs`` (:func:`glshade.gpu.outputs.build_targets`), made anew only when
        one of them changed.

        Raises
        ------
        RenderError
            The GL refused a target (none is kept).
        """
        key = (size, samples, outputs_mod.targets(outputs), "mask" in outputs)
        if self._key != key:
            self.release()
            with gl_limits.refused(gl_limits.describe_target(size, samples), self._limits):
                objs, *fbos = outputs_mod.build_targets(self._ctx, size, samples, outputs)
            self._objects, self._fbos = objs, tuple(fbos)
            self._key = key
        return self._fbos

    @property
    def resolved_color(self) -> moderngl.Texture:
        """The resolved colour texture of the current targets."""
        return self._objects[0]

    def objects(self) -> list[Any]:
        """The GL objects of the current targets (none before the first :meth:`get`)."""
        return list(self._objects)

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
