"""The render's outputs besides colour: what each is, how it is compiled in, read back and
resolved (SPEC §7).

=========  =====================================================================  ==========
name       value (background)                                                     dtype
=========  =====================================================================  ==========
color      linear RGBA (the render's colour; the background colour)               float32
depth      eye distance: ``|p - eye|`` with a perspective camera, the distance    float32
           along the view axis with an orthographic one (``inf``)
normal     the unit shading normal the method interpolates (``method_normal``;    float32
           methods without one, gouraud and walia-singh, give the face normal),
           world or camera axes (``0``); shape (h, w, 3)
id         the mesh's index in the scene (``-1``)                                 int32
triangle   the face's index in its mesh (``-1``)                                  int32
mask       the surface covers the pixel                                           bool
=========  =====================================================================  ==========

Each extra output is one more render target of the same pass, compiled in only when asked
(the ``OUT_*`` defines of shaders/shade.glsl; the value of each define is its attachment's
location). Resolve rules with MSAA: colour and normal are averaged over the pixel's samples
like any colour; depth, id and triangle are written as unsigned integers (depth as the bits
of its float32) and GL resolves integer targets by taking one sample's value, so they are
never blended — each pixel holds the value of the fragment that covered one of its samples
(Mesa llvmpipe: sample 0), evaluated at the fragment's centroid (on Mesa llvmpipe, an edge
fragment's value may reach up to half a pixel past its triangle). Without MSAA every output
is the exact value at the pixel centre. The mask is where the resolved depth buffer is
nearer than the far plane.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from glshade.errors import SceneError

OUTPUTS = ("color", "depth", "normal", "id", "triangle", "mask")
#: The outputs that are a render target of their own, in attachment order after colour.
TARGETS = ("depth", "normal", "id", "triangle")
#: (components, moderngl dtype) of each target.
FORMATS = {"depth": (1, "u4"), "normal": (4, "f4"), "id": (1, "u4"), "triangle": (1, "u4")}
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


def defines(outputs: Sequence[str], method_normal: bool) -> dict[str, object]:
    """The ``OUT_*`` defines (attachment locations) of a draw."""
    d: dict[str, object] = {f"OUT_{t.upper()}": i + 1 for i, t in enumerate(targets(outputs))}
    if "normal" in outputs and method_normal:
        d["METHOD_NORMAL_FN"] = True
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
    if name == "depth":
        d = raw.view(np.float32)
        return np.where(mask, d, np.float32(np.inf))
    if name == "normal":
        return np.where(mask[..., None], raw[..., :3], np.float32(0.0))
    # id and triangle: value + 1, 0 where nothing was drawn
    return np.where(mask, raw.astype(np.int64) - 1, -1).astype(np.int32)
