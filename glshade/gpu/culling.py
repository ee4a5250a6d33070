"""The explain pass: per pixel, whether the triangle drawn there had its diffuse or
highlight term culled (``render(..., explain=True)``; ``result.info["pixels"]``).

The scene is drawn again into an RG32UI target (no MSAA) with ``OUTPUT_FLAGS`` compiled in,
each fragment writing its triangle's culling flags, and the shares are counted in numpy.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from glshade.errors import RenderError
from glshade.gpu import limits as gl_limits
from glshade.gpu.bind import PROGRAM, apply_state, bind_draw
from glshade.gpu.targets import release_objects

if TYPE_CHECKING:
    import moderngl

    from glshade.gpu.prepared import Prepared
    from glshade.gpu.shaders import ProgramCache


def explain_pass(
    ctx: moderngl.Context,
    programs: ProgramCache,
    lut: Callable[[float, int], moderngl.Texture],
    prepared: Prepared,
) -> dict[str, Any]:
    """Per-pixel culling shares of a prepared scene (see :func:`culled_shares`).

    Parameters
    ----------
    ctx : moderngl.Context
        The renderer's context, current on this thread.
    programs : ProgramCache
        The renderer's programs (the pass compiles each draw's with ``OUTPUT_FLAGS``).
    lut : callable
        ``lut(shininess, n)``: the renderer's cached specular lookup texture.
    prepared : Prepared
        Drawn with the renderer these parts are of.
    """
    settings = prepared.scene.render
    size = settings.size
    tex, depth, fbo = flags_target(ctx, size)
    extra = {"OUTPUT_FLAGS": True}
    try:
        fbo.use()
        ctx.viewport = (0, 0, *size)
        fbo.clear(0, 0, 0, 0, depth=1.0)
        apply_state(ctx, settings.cull)
        for d in prepared.draws:
            prog = programs.get(PROGRAM, {**d.defines, **extra})
            bind_draw(prog, d, prepared, lut)
            d.render(prog)
        raw = np.frombuffer(fbo.read(components=2, dtype="u4"), dtype=np.uint32)
    finally:
        fbo.release()
        tex.release()
        depth.release()
    return culled_shares(
        raw.reshape(-1, 2),
        len(prepared.lights),
        diffuse=any(d.variant.diffuse_cull for d in prepared.draws),
        highlight=any(d.variant.highlight_cull for d in prepared.draws),
    )


def flags_target(ctx: moderngl.Context, size: tuple[int, int]) -> list[Any]:
    """The explain pass's target: [RG32UI renderbuffer, depth renderbuffer, framebuffer]
    (no MSAA); the caller releases them.

    Raises
    ------
    RenderError
        The GL refused it.
    """
    objs: list[Any] = []
    try:
        with gl_limits.refused(f"a {size[0]}x{size[1]} RG32UI target (--explain)"):
            objs += [ctx.renderbuffer(size, 2, dtype="u4"), ctx.depth_renderbuffer(size)]
            objs.append(ctx.framebuffer(objs[:1], objs[1]))
    except RenderError:
        release_objects(ctx, objs)
        raise
    return objs


def culled_shares(raw: np.ndarray, n_lights: int, diffuse: bool, highlight: bool) -> dict[str, Any]:
    """Per-pixel culling shares from the explain pass's RG32UI target.

    Parameters
    ----------
    raw : (h * w, 2) uint32
        Each pixel's triangle flags (two bits a light: diffuse, highlight) and whether it
        is covered.
    n_lights : int
    diffuse, highlight : bool
        Whether some draw compiled that culling in (only those are reported).

    Returns
    -------
    dict
        ``covered`` (pixels), and ``diffuse_culled`` / ``highlight_culled``: per light,
        the share of covered pixels whose triangle skipped that term.
    """
    covered = raw[:, 1] > 0
    flags = raw[covered, 0]
    n = int(covered.sum())
    out: dict[str, Any] = {"covered": n}
    for key, bit, compiled in (("diffuse_culled", 0, diffuse), ("highlight_culled", 1, highlight)):
        if compiled:
            bits = 2 * np.arange(n_lights, dtype=np.uint32) + np.uint32(bit)
            shares = ((flags[:, None] >> bits) & 1).mean(axis=0) if n else 0.0 * bits
            out[key] = [float(x) for x in shares]
    return out
