"""The render's outputs besides colour: what each is, how it is compiled in, drawn, read
back and decoded (SPEC §7).

=========  =====================================================================  ==========
name       value (background)                                                     dtype
=========  =====================================================================  ==========
color      linear RGBA (the render's colour; the background colour)               float32
depth      z-depth: the distance along the optical axis from the eye (pyrender's  float32
           and RGB-D sensors' depth) (``inf``)
distance   the ray length ``|p - eye|`` (perspective); an orthographic camera's   float32
           rays are parallel, so there it is the z-depth (``inf``)
normal     the method's unit shading normal: its own per-pixel normal             float32
           (``method_normal``: phong, lee-jen, ...), for methods built on vertex
           normals without one (gouraud, walia-singh) the normalized
           interpolation of their vertex (corner keypoint) normals, for flat the
           face normal; world or camera axes (``0``); shape (h, w, 3)
id         the mesh's index in the scene (``-1``)                                 int32
triangle   the face's index in its mesh (``-1``)                                  int32
mask       the surface covers the pixel centre                                    bool
=========  =====================================================================  ==========

Each extra output is one more render target, compiled in only when asked (the ``OUT_*``
defines of shaders/shade.glsl, declared by glshade/gpu/layout.py; the value of each define
is its attachment's location).
Every output but colour is the exact value at the pixel centre, never blended across an
edge: without MSAA the one pass draws colour and data together; with MSAA the colour is
drawn multisampled (and resolved, anti-aliased) and the data targets are drawn in a second
pass without multisampling (:func:`build_targets`), by the same program less its colour
shading (:func:`data_pass_defines`). The mask, and
``RenderResult.depth`` then, are that pass's depth buffer. depth, distance, id and triangle
are unsigned-integer targets (the float32's bits for depth and distance): what the shader
wrote, bit for bit.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from glshade.errors import SceneError

OUTPUTS = ("color", "depth", "distance", "normal", "id", "triangle", "mask")
#: The outputs that are a render target of their own, in attachment order after colour.
TARGETS = ("depth", "distance", "normal", "id", "triangle")
#: (components, moderngl dtype) of each target.
FORMATS = {
    "depth": (1, "u4"),
    "distance": (1, "u4"),
    "normal": (4, "f4"),
    "id": (1, "u4"),
    "triangle": (1, "u4"),
}
NORMAL_SPACES = ("world", "camera")


def parse_outputs(value: str | Iterable[str] | None) -> tuple[str, ...]:
    """``"color,depth"`` (or a sequence of names) -> the names in :data:`OUTPUTS` order.

    Raises
    ------
    SceneError
        An unknown name, or none at all.
    """
    if value is None:
        return ("color",)
    names = [v.strip() for v in value.split(",")] if isinstance(value, str) else list(value)
    names = [n for n in names if n]
    for n in names:
        if n not in OUTPUTS:
            raise SceneError(
                f"--outputs: {n!r} is not an output; use some of: {', '.join(OUTPUTS)}"
            )
    if not names:
        raise SceneError(f"--outputs is empty; use some of: {', '.join(OUTPUTS)}")
    return tuple(o for o in OUTPUTS if o in names)


def targets(outputs: Sequence[str]) -> tuple[str, ...]:
    """The extra render targets ``outputs`` need, in attachment order."""
    return tuple(t for t in TARGETS if t in outputs)


def smooth_vertex_normal(method) -> bool:
    """Whether the normal output of ``method`` (a :class:`~glshade.methods.Method`) is the
    interpolation of its vertex normals: a method built on them (``vertex_normal``, or the
    keypoint normals, whose corners they are) without a per-pixel normal of its own."""
    return not method.normal and bool(method.vertex_normal or method.keypoints)


def variant_overrides(outputs: Sequence[str], method, given: dict | None) -> dict | None:
    """The variant overrides of a draw with ``outputs``: the vertex normals uploaded for the
    normal output of a method that would not otherwise upload them (walia-singh)."""
    if "normal" in outputs and smooth_vertex_normal(method) and not method.vertex_normal:
        return {**(given or {}), "normal_output": True}
    return given


def defines(outputs: Sequence[str], method) -> dict[str, object]:
    """The ``OUT_*`` defines (attachment locations) of a draw of ``method``."""
    d: dict[str, object] = {f"OUT_{t.upper()}": i + 1 for i, t in enumerate(targets(outputs))}
    if "normal" in outputs:
        if method.normal:
            d["METHOD_NORMAL_FN"] = True
        elif smooth_vertex_normal(method):
            d["OUT_VERTEX_NORMAL"] = True
    return d


def uniforms(frame, offset: np.ndarray, mesh_index: int, normal_space: str) -> dict:
    """The output uniforms of a draw for a frame (set with every bind: they follow the
    camera)."""
    rot = frame.view[:3, :3] if normal_space == "camera" else np.eye(3)
    scale = float(getattr(frame, "scale", 1.0))  # positions go up as (p - offset) / scale
    return {
        "u_out_eye": np.asarray((frame.eye - offset) / scale, dtype=np.float32),
        "u_out_scale": scale,
        "u_out_forward": np.asarray(frame.forward, dtype=np.float32),
        # GLSL mat3 is column-major: the bytes of rot.T
        "u_out_normal_matrix": np.ascontiguousarray(rot.T, dtype=np.float32),
        "u_out_id": mesh_index + 1,
    }


def decode(name: str, raw: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """A target's read-back pixels (already flipped to row 0 on top) as the output array."""
    if name in ("depth", "distance"):
        d = raw.view(np.float32)
        return np.where(mask, d, np.float32(np.inf))
    if name == "normal":
        return np.where(mask[..., None], raw[..., :3], np.float32(0.0))
    # id and triangle: value + 1, 0 where nothing was drawn
    return np.where(mask, raw.astype(np.int64) - 1, -1).astype(np.int32)


def data_pass(samples: int, outputs: Sequence[str]) -> bool:
    """Whether the data outputs get a pass of their own: with MSAA, when any is asked for
    (the mask included), so that each is the value at the pixel centre."""
    return samples > 0 and any(o != "color" for o in outputs)


def data_pass_defines(defines: dict[str, object]) -> dict[str, object]:
    """The defines of a draw's program in the data pass (:func:`data_pass`): its own with
    ``DATA_PASS``, which leaves the colour unshaded (shaders/shade.glsl). What only the
    colour needs (the method's lighting, its per-corner varyings) is then dead code the
    compiler drops; every data output is the same expression as in the colour program,
    so it is the same value, bit for bit."""
    return {**defines, "DATA_PASS": True}


def build_targets(ctx, size: tuple[int, int], samples: int, outputs: Sequence[str]):
    """The framebuffers of a render: ``(objects, draw, resolve, data)``.

    ``objects`` lists every GL object made (the resolved colour texture first, which the
    8-bit read-back samples); ``draw`` is where the colour pass draws (multisampled with
    ``samples > 0``), ``resolve`` the single-sampled colour (and window depth) it is
    resolved into, and ``data`` the single-sampled framebuffer holding the extra targets
    (:data:`TARGETS`) after location 0 and the depth buffer the mask is read from:
    ``resolve`` itself without MSAA, a second pass's own with it (:func:`data_pass`).
    The caller releases the objects (on a failure here they are released already).
    """
    extra = targets(outputs)
    objs: list = []

    def add(obj):
        objs.append(obj)
        return obj

    try:
        tex = add(ctx.texture(size, 4, dtype="f4"))
        tex.filter = (ctx.NEAREST, ctx.NEAREST)
        single = [] if data_pass(samples, outputs) else extra
        cols = [tex] + [
            add(ctx.renderbuffer(size, FORMATS[n][0], dtype=FORMATS[n][1])) for n in single
        ]
        resolve = add(ctx.framebuffer(cols, add(ctx.depth_renderbuffer(size))))
        draw = data = resolve
        if samples > 0:  # a texture: the 8-bit pass may resolve it itself (gpu/readback.py)
            colour = add(ctx.texture(size, 4, samples=samples, dtype="f4"))
            depth = add(ctx.depth_renderbuffer(size, samples=samples))
            draw = add(ctx.framebuffer([colour], depth))
        if data_pass(samples, outputs):
            # location 0 (the colour the program also writes) into a small throwaway target
            cols = [add(ctx.renderbuffer(size, 1, dtype="f1"))]
            cols += [add(ctx.renderbuffer(size, FORMATS[n][0], dtype=FORMATS[n][1])) for n in extra]
            data = add(ctx.framebuffer(cols, add(ctx.depth_renderbuffer(size))))
    except BaseException:
        ctx.detect_framebuffer(0).use()
        for obj in objs:
            obj.release()
        raise
    return objs, draw, resolve, data
