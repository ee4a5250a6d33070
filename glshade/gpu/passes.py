"""One frame's passes over a prepared scene: which program each draw uses in a pass (its
own for the colour, the data outputs' program in their single-sampled pass under MSAA,
or a floor's), and the clearing and drawing of one pass into its framebuffer.
:meth:`glshade.Renderer.draw` orders the passes, the MSAA resolve and the wait.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from glshade.gpu import outputs as outputs_mod
from glshade.gpu.bind import PROGRAM, bind_draw, draw_order

if TYPE_CHECKING:
    from collections.abc import Callable

    import moderngl

    from glshade.gpu.prepared import Prepared
    from glshade.gpu.shaders import ProgramCache


def programs_of(
    programs: ProgramCache, prepared: Prepared, data: bool, floor: str | None
) -> dict[int, moderngl.Program]:
    """The program of each of ``prepared``'s draws in a pass, by ``id(draw)``: its own in
    the colour pass, less its colour shading in the data outputs' pass (``data``,
    :func:`~glshade.gpu.outputs.data_pass_defines`), a constant colour for a ``floor``."""
    progs = [d.prog for d in prepared.draws]
    if data:
        progs = [
            programs.get(PROGRAM, outputs_mod.data_pass_defines(d.defines)) for d in prepared.draws
        ]
    if floor is not None:
        floors = [{**d.defines, "FLOOR_PASS": True} for d in prepared.draws]
        progs = [programs.get(PROGRAM, f) for f in floors]
    return dict(zip(map(id, prepared.draws), progs, strict=True))


def draw_pass(
    fbo: moderngl.Framebuffer,
    prepared: Prepared,
    prog_of: dict[int, moderngl.Program],
    lut: Callable,
    frames: int = 1,
    floor: str | None = None,
) -> None:
    """Clear ``fbo`` to the scene's background and draw every draw into it with its
    program of ``prog_of`` (opaque first, then blended back to front), ``frames`` times;
    the ``"raster"`` floor with colour writes off."""
    fbo.use()
    for _ in range(frames):
        fbo.clear(*prepared.scene.render.background, depth=1.0)
        if floor == "raster":  # moderngl sets a mask on use() (and clear())
            fbo.color_mask = (False,) * 4
            fbo.use()
        for d in draw_order(prepared):
            prog = prog_of[id(d)]
            culled = bind_draw(prog, d, prepared, lut) == "back"
            d.render(prog, prepared.mvp if culled else None)  # back faces left out first
        if floor == "raster":
            fbo.color_mask = (True,) * 4
            fbo.use()
