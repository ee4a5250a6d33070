"""Binding: the GL state of a pass and the uniforms and textures of one draw.

Everything here is set before each frame's draw and is cheap (no upload besides the
uniforms); :mod:`glshade.gpu.upload` made the buffers and textures these point at.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

import numpy as np

from glshade.geometry.closed import beyond_near, mesh_closed
from glshade.gpu import limits as gl_limits
from glshade.gpu import outputs as outputs_mod
from glshade.gpu.textures import bind_material
from glshade.gpu.uniforms import UNIT_BASE_COLOR, UNIT_FLAGS, UNIT_LUT, UNIT_TRI, set_uniform
from glshade.scene import spot

if TYPE_CHECKING:
    import moderngl

    from glshade.gpu.prepared import Prepared
    from glshade.gpu.upload import Draw
    from glshade.meshes.mesh import Mesh

#: The shading program (``shaders/shade.glsl``), compiled once per variant's defines.
PROGRAM = "shade.glsl"

#: GL_FIRST_VERTEX_CONVENTION (core since OpenGL 3.2)
FIRST_VERTEX_CONVENTION = 0x8E4D


def apply_state(ctx: moderngl.Context, cull: str) -> None:
    """Depth test on, blending off, first-vertex provoking convention, and back-face
    culling when ``cull == "back"`` (counter-clockwise front faces)."""
    ctx.enable(ctx.DEPTH_TEST)
    ctx.disable(ctx.BLEND)
    # flat per-triangle values come from each triangle's first vertex (see layout.Staging)
    ctx.provoking_vertex = FIRST_VERTEX_CONVENTION
    apply_cull(ctx, cull)


def apply_cull(ctx: moderngl.Context, cull: str) -> None:
    """Back-face culling (counter-clockwise front faces) where ``cull`` is ``"back"``: a
    draw's own, as :func:`face_cull` decides it (the scene's ``"auto"`` culls nothing
    here)."""
    if cull == "back":
        ctx.enable(ctx.CULL_FACE)
        ctx.front_face = "ccw"
        ctx.cull_face = "back"
    else:
        ctx.disable(ctx.CULL_FACE)


def face_cull(prepared: Prepared, mesh: Mesh) -> tuple[str, str]:
    """The face culling of one mesh's draw in the prepared view and why.

    ``"back"`` where the scene's ``render.cull`` or the mesh's own is ``"back"``, and where
    the scene's is ``"auto"`` and culling cannot change a pixel: the mesh is opaque (glTF
    ``OPAQUE``: no pixel discarded, nothing seen through), closed and outward-wound
    (:func:`glshade.geometry.closed.closed_outward`, computed once per mesh), and its
    bounding box lies wholly beyond the view's near plane (so the eye is outside it and the
    near plane opens no cut through which the inside shows). Else ``"none"``.

    Returns
    -------
    (str, str)
        The culling and the reason, as ``--explain`` prints them.
    """
    cull = prepared.scene.render.cull
    if cull == "back":
        return "back", "render.cull = back"
    if mesh.cull == "back":
        return "back", "the mesh's material is one-sided"
    if cull != "auto":
        return "none", "render.cull = none"
    if mesh.alpha_mode != "OPAQUE":
        return "none", f"auto: alpha mode {mesh.alpha_mode}, its inside may show"
    f = prepared.frame
    if not beyond_near(mesh, f.eye, f.forward, f.near):
        return "none", "auto: the near plane meets the mesh's bounding box"
    if not mesh_closed(mesh):
        return "none", "auto: the mesh is not closed and outward-wound"
    return "back", "auto: a closed, outward-wound, opaque mesh beyond the near plane"


def describe_draw(prepared: Prepared, d: Draw) -> dict:
    """``RenderResult.info["draws"]``'s entry of a draw: :meth:`Draw.describe` and its
    face culling in this view (``"faces"``: :func:`face_cull`'s pair)."""
    return {**d.describe(), "faces": list(face_cull(prepared, d.item.mesh))}


def blend_depth(mesh, eye: np.ndarray, forward: np.ndarray) -> float:
    """The depth along the view of a mesh's centroid (the mean of its used vertices), by
    which blended meshes are sorted."""
    return float(np.dot(mesh.used_vertices.mean(axis=0) - eye, forward))


def draw_order(prepared: Prepared) -> Iterator[Draw]:
    """The draws in the order they are drawn: the opaque ones as prepared, then those of
    glTF ``alphaMode BLEND`` from the farthest centroid to the nearest (triangles within
    one mesh keep their own order: the approximation every rasterizer's blending makes
    without per-pixel sorting). After the last, blending is off and depth writes on."""
    draws = prepared.draws
    blended = [d for d in draws if d.item.mesh.alpha_mode == "BLEND"]
    yield from (d for d in draws if d.item.mesh.alpha_mode != "BLEND")
    if not blended:
        return
    eye, forward = np.asarray(prepared.frame.eye), np.asarray(prepared.frame.forward)
    blended.sort(key=lambda d: -blend_depth(d.item.mesh, eye, forward))
    yield from blended
    ctx = blended[0].prog.ctx
    ctx.disable(ctx.BLEND)
    if ctx.fbo is not None:
        ctx.fbo.depth_mask = True


def _blend_state(ctx: moderngl.Context, blend: bool) -> None:
    """Blending over what is drawn, without depth writes, for a BLEND mesh: colour
    ``a c + (1 - a) dst``, alpha ``a + (1 - a) dst``."""
    if blend:
        ctx.enable(ctx.BLEND)
        # separate colour and alpha factors (moderngl takes 2 or 4; its stub says 2)
        ctx.blend_func = ctx.SRC_ALPHA, ctx.ONE_MINUS_SRC_ALPHA, ctx.ONE, ctx.ONE_MINUS_SRC_ALPHA  # type: ignore[assignment]
    else:
        ctx.disable(ctx.BLEND)
    if ctx.fbo is not None:
        ctx.fbo.depth_mask = not blend


def bind_draw(
    prog: moderngl.Program,
    d: Draw,
    prepared: Prepared,
    lut: Callable[[float, int], moderngl.Texture],
) -> str:
    """Uniforms and textures of one draw for ``prog`` (the draw's own program, or the
    explain pass's variant of it), and its face culling; returns that culling
    (:func:`face_cull`'s ``"back"`` or ``"none"``).

    Parameters
    ----------
    prog : moderngl.Program
    d : Draw
    prepared : Prepared
        Its camera, lights and the recentring the positions went up in.
    lut : callable
        ``lut(shininess, n)``: the renderer's cached specular lookup texture.
    """
    item, variant, lights = d.item, d.variant, prepared.lights
    cull = face_cull(prepared, item.mesh)[0]
    apply_cull(prog.ctx, cull)
    _blend_state(prog.ctx, item.mesh.alpha_mode == "BLEND")
    offset, frame = prepared.offset, prepared.frame
    # positions in the shader's frame (p - offset) / scale; a point light or eye that
    # far is moved in along its own direction to 1e18 scene radii (see gl_limits)
    to_frame = gl_limits.in_frame(offset, frame.scale)
    mat = item.material
    set_uniform(prog, "u_mvp", prepared.mvp.T)
    set_uniform(prog, "u_color", tuple(mat.color))
    set_uniform(prog, "u_ambient", mat.ambient)
    set_uniform(prog, "u_diffuse", mat.diffuse)
    if lights:
        set_uniform(prog, "u_light_radiance", np.stack([li.radiance for li in lights]))
    dirs = [li.to_light for li in lights if li.type == "directional"]
    points = [to_frame(li.position) for li in lights if li.type == "point"]
    if dirs:
        set_uniform(prog, "u_light_dir", np.stack(dirs))
    if points:
        set_uniform(prog, "u_light_pos", np.stack(points))
    for spot_name, spot_value in spot.uniforms(lights, to_frame, frame.scale).items():
        set_uniform(prog, spot_name, spot_value)
    if variant.specular:
        set_uniform(prog, "u_specular_color", tuple(mat.specular_color))
        set_uniform(prog, "u_specular", mat.specular)
        set_uniform(prog, "u_shininess", mat.shininess)
        if variant.lut:
            lut(mat.shininess, prepared.scene.render.lut_size).use(UNIT_LUT)
            set_uniform(prog, "u_lut", UNIT_LUT)
            set_uniform(prog, "u_lut_size", float(prepared.scene.render.lut_size))
    set_uniform(prog, "u_eye", to_frame(frame.eye))
    set_uniform(prog, "u_view_dir", tuple(-frame.forward))
    if variant.texture:  # the chunks' textures are bound as each is drawn (Draw.render)
        set_uniform(prog, "u_tri", UNIT_TRI)
        set_uniform(prog, "u_flags", UNIT_FLAGS)
    bind_material(
        prog,
        d.buffers.base_texture,
        item.mesh,
        UNIT_BASE_COLOR,
        set_uniform,
        d.buffers.emissive_texture,
    )
    for name, value in d.uniforms.items():
        set_uniform(prog, name, value)
    for name, value in d.method.light_uniforms(variant, lights, mat).items():
        set_uniform(prog, name, value)
    if prepared.shadows is not None:  # the maps' units and matrices (gpu/shadows.py)
        prepared.shadows.bind(prog)
    if prepared.outputs != ("color",):
        extra = outputs_mod.uniforms(frame, offset, d.index, prepared.normal_space)
        for name, value in extra.items():
            set_uniform(prog, name, value)
    return cull
