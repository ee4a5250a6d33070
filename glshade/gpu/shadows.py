"""Shadow maps on the GPU: the depth textures, the shadow pass and their uniforms.

:mod:`glshade.geometry.shadowing` plans which lights get a map and each face's matrix;
here each map becomes one depth texture (a cube's six faces side by side in a 3 × 2
atlas: moderngl cannot attach a cube face to a framebuffer, and one ``sampler2DShadow``
type keeps one lookup and one filter for every light), drawn before each frame's colour
pass with every mesh's positions (``shaders/shadow_depth.glsl``) and a slope-scaled
polygon offset (:data:`POLYGON_OFFSET`), and read by ``shaders/lighting.glsl``
(``shadow_lookup``) with the hardware depth compare and linear filtering.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from glshade.errors import RenderError
from glshade.geometry.shadowing import ShadowDecision, ShadowMap
from glshade.gpu.uniforms import set_uniform, uniform

if TYPE_CHECKING:
    import moderngl

    from glshade.gpu.shaders import ProgramCache
    from glshade.gpu.upload import Draw

#: The depth-only program of the shadow pass.
DEPTH_PROGRAM = "shadow_depth.glsl"
#: The first texture unit of the shadow maps (after the lookup table, the per-triangle
#: data and flags, and the base-colour texture: glshade.gpu.uniforms).
UNIT_SHADOW = 4
#: glPolygonOffset(factor, units) of the shadow pass: depth pushed away from the light by
#: twice the face's depth slope across a texel, plus two depth steps.
POLYGON_OFFSET = (2.0, 2.0)


class ShadowMaps:
    """The shadow maps of a prepared scene: one depth texture and framebuffer per light
    that has a map, redrawn by :meth:`render` whenever the lights moved.

    Parameters
    ----------
    ctx : moderngl.Context
    programs : ProgramCache
    maps : sequence of ShadowMap
        The planned maps, in slot order.
    max_size : int, optional
        The GL's largest texture side: a larger map is a RenderError naming the key.
    """

    def __init__(
        self,
        ctx: moderngl.Context,
        programs: ProgramCache,
        maps: Sequence[ShadowMap],
        max_size: int | None = None,
    ) -> None:
        for m in maps:  # before any GL object: a point light's atlas is 3 faces wide
            if max_size is not None and max(m.atlas) > max_size:
                w, h = m.atlas
                raise RenderError(
                    f"render.shadow_map_size = {m.size}: the {m.kind} map needs {w} x {h} "
                    f"texels, beyond this GL's texture size {max_size}; use at most "
                    f"{max_size // (3 if m.kind == 'cube' else 1)}"
                )
        self.ctx = ctx
        self.maps = list(maps)
        self.program = programs.get(DEPTH_PROGRAM, {})
        self.textures: list[moderngl.Texture] = []
        self.framebuffers: list[moderngl.Framebuffer] = []
        self.dirty = True
        try:
            for m in self.maps:
                tex = ctx.depth_texture(m.atlas)
                tex.compare_func = "<="
                tex.repeat_x = tex.repeat_y = False
                tex.filter = (ctx.LINEAR, ctx.LINEAR)
                self.textures.append(tex)
                self.framebuffers.append(ctx.framebuffer(depth_attachment=tex))
        except Exception as exc:
            self.release()
            if isinstance(exc, RenderError):
                raise
            raise RenderError(f"the GL refused a shadow map: {exc}") from None

    def update(self, decisions: Iterable[ShadowDecision]) -> None:
        """New matrices after a relight (the same lights with maps, each of the same kind
        and face count; else a RenderError: prepare the scene again)."""
        maps = [d.map for d in decisions if d.map is not None]
        same = [(m.light, len(m.views)) for m in maps] == [
            (m.light, len(m.views)) for m in self.maps
        ]
        if not same:
            raise RenderError(
                "this relight changes which lights have shadow maps or their kind; prepare "
                "the scene again"
            )
        self.maps = maps
        self.dirty = True

    def render(self, draws: Sequence[Draw]) -> None:
        """Draw every mesh into every map (depth only), if the lights moved since."""
        if not self.dirty:
            return
        ctx, prog = self.ctx, self.program
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.CULL_FACE)  # both faces occlude: open meshes too
        ctx.polygon_offset = POLYGON_OFFSET
        try:
            for m, fbo in zip(self.maps, self.framebuffers, strict=True):
                fbo.use()
                fbo.clear(depth=1.0)
                for face, view in enumerate(m.views):
                    col, row = (face % 3, face // 3) if m.kind == "cube" else (0, 0)
                    ctx.viewport = (col * m.size, row * m.size, m.size, m.size)
                    set_uniform(prog, "u_light_mvp", np.ascontiguousarray(view.T))
                    for d in draws:
                        d.render(prog)
        finally:
            ctx.polygon_offset = (0.0, 0.0)
        self.dirty = False

    def uniforms(self) -> dict[str, Any]:
        """The shader's ``u_shadow_*`` uniforms (lighting.glsl), float64 arrays."""
        firsts = np.cumsum([0] + [len(m.views) for m in self.maps])[:-1]
        return {
            "u_shadow_mvp": np.concatenate([np.transpose(m.views, (0, 2, 1)) for m in self.maps]),
            "u_shadow_from": np.stack([m.source for m in self.maps]),
            "u_shadow_texel": np.array([m.texel for m in self.maps]),
        } | {
            "u_shadow_slot": [
                (m.light, int(f), len(m.views)) for m, f in zip(self.maps, firsts, strict=True)
            ]
        }

    def bind(self, prog: moderngl.Program) -> None:
        """Bind the maps to their units and set the uniforms of ``prog``."""
        for k, tex in enumerate(self.textures):
            tex.use(UNIT_SHADOW + k)
        units = [UNIT_SHADOW + k for k in range(len(self.textures))]
        for name, value in (("u_shadow_map", units), *self.uniforms().items()):
            if name in ("u_shadow_map", "u_shadow_slot"):  # int arrays, written as such
                if name in prog:
                    uniform(prog, name).write(np.asarray(value, dtype=np.int32).tobytes())
            else:
                set_uniform(prog, name, value)

    def release(self) -> None:
        """Release the framebuffers and textures (the program stays in its cache)."""
        for fbo in self.framebuffers:
            fbo.release()
        for tex in self.textures:
            tex.release()
        self.framebuffers, self.textures = [], []


def describe(decisions: Iterable[ShadowDecision], lights: Sequence) -> list[dict[str, Any]]:
    """Per light, what ``--explain`` says of its shadows: ``{"light", "type", "map",
    "reason"}`` (``light`` the index in the shader's order)."""
    return [
        {"light": d.light, "type": lights[d.light].type, "map": d.made, "reason": d.reason}
        for d in decisions
    ]
