"""``phong``: vertex normals interpolated and renormalized per pixel (SPEC §3)."""

from __future__ import annotations

import numpy as np

from glshade.methods.base import Method


class Phong(Method):
    name = "phong"
    description = "vertex normals interpolated, renormalized and lit per pixel"
    glsl = "phong.glsl"
    define = "METHOD_PHONG"
    vertex_normal = True
    position = "lighting"
    normal = True

    def evaluate(self, px) -> np.ndarray:
        return px.lighting(px.phong_normals(), px.positions)


METHOD = Phong()
