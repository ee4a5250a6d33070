"""``gouraud``: lit at the vertices with the vertex normals, colour interpolated (SPEC §3)."""

from __future__ import annotations

import numpy as np

from glshade.methods.base import Method


class Gouraud(Method):
    name = "gouraud"
    description = "lit at the vertices, colour interpolated linearly"
    glsl = "gouraud.glsl"
    define = "METHOD_GOURAUD"
    vertex_normal = True
    position = "never"

    def evaluate(self, px) -> np.ndarray:
        if px.surface_color:  # the diffuse sum with Cm = 1, times the pixel's Cm, + specular
            ones = np.ones(3)
            d = px.lighting(px.vertex_normals, px.triangles, specular=False, cm=ones)
            s = px.lighting(px.vertex_normals, px.triangles, diffuse=False)
            at = np.einsum("nk,nkc->nc", px.b, d[px.idx]) * px.material_color
            return at + np.einsum("nk,nkc->nc", px.b, s[px.idx])
        corner_I = px.lighting(px.vertex_normals, px.triangles)  # (m, 3, 3)
        return np.einsum("nk,nkc->nc", px.b, corner_I[px.idx])


METHOD = Gouraud()
