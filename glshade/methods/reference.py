"""``reference``: the exact analytic normal of a builtin surface at each pixel's point, lit
per pixel; the bench measures every other method's error against it."""

from __future__ import annotations

import numpy as np

from glshade.errors import RenderError
from glshade.methods.base import Method

KINDS = ("sphere", "torus", "wave")


def analytic_kind(mesh) -> str:
    """The exact surface of ``mesh`` (``sphere``, ``torus``, ``wave``), or a RenderError."""
    kind = mesh.analytic.get("kind") if mesh.analytic else None
    if kind not in KINDS:
        raise RenderError(
            f"method 'reference' needs an analytic builtin mesh (sphere, "
            f"icosphere, torus, wave); {mesh.name!r} has no exact surface"
        )
    return kind


def exact_normal(analytic: dict, p: np.ndarray) -> np.ndarray:
    """(n, 3) unit normals of an analytic builtin's exact surface at points p (n, 3)."""
    kind = analytic["kind"]
    if kind == "sphere":
        n = p - np.asarray(analytic["center"])
    elif kind == "torus":
        r = p - np.asarray(analytic["center"])
        axis = np.asarray(analytic["axis"], dtype=np.float64)
        axis = axis / np.linalg.norm(axis)
        plane = r - np.einsum("nk,k->n", r, axis)[:, None] * axis
        core = plane / np.linalg.norm(plane, axis=1, keepdims=True) * analytic["major"]
        n = r - core
    elif kind == "wave":
        a, k = analytic["amplitude"], analytic["frequency"]
        gx = a * k * np.cos(k * p[:, 0]) * np.sin(k * p[:, 1])
        gy = a * k * np.sin(k * p[:, 0]) * np.cos(k * p[:, 1])
        n = np.stack([-gx, -gy, np.ones_like(gx)], axis=1)
    else:
        raise ValueError(f"no exact normal for {kind!r}")
    return n / np.linalg.norm(n, axis=1, keepdims=True)


class Reference(Method):
    name = "reference"
    description = "exact analytic normals of a builtin surface (the bench's ground truth)"
    glsl = "reference.glsl"
    define = "METHOD_REFERENCE"
    position = "always"
    normal = True

    def draw_defines(self, item) -> dict[str, object]:
        return {f"REF_{analytic_kind(item.mesh).upper()}": True}

    def uniforms(self, item, offset: np.ndarray, scale: float = 1.0) -> dict[str, object]:
        # the surface moved into the shader's frame (world - offset) / scale: a similarity,
        # which keeps the normals; the wave's phase needs world / scale, so its shader
        # point is p + offset / scale and a, k become a / scale, k * scale
        a = item.mesh.analytic
        kind = analytic_kind(item.mesh)
        out: dict[str, object] = {"u_offset": (0.0, 0.0, 0.0)}
        if kind in ("sphere", "torus"):
            centre = (np.asarray(a["center"], dtype=np.float64) - offset) / scale
        if kind == "sphere":
            out["u_ref"] = (*centre, a["radius"] / scale)
        elif kind == "torus":
            axis = np.asarray(a["axis"], dtype=np.float64)
            out["u_ref"] = (*centre, a["major"] / scale)
            out["u_ref2"] = (*(axis / np.linalg.norm(axis)), a["minor"] / scale)
        else:
            out["u_offset"] = tuple(np.asarray(offset, dtype=np.float64) / scale)
            out["u_ref"] = (a["amplitude"] / scale, a["frequency"] * scale, 0.0, 0.0)
        return out

    def evaluate(self, px) -> np.ndarray:
        return px.lighting(exact_normal(px.item.mesh.analytic, px.positions), px.positions)


METHOD = Reference()
