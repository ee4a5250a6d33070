"""``flat``: one normal per triangle, lit at the centroid (SPEC §3)."""

from __future__ import annotations

import numpy as np

from glshade.geometry import parallel
from glshade.methods.base import Method, SetupArgs, Shading


class Flat(Method):
    name = "flat"
    description = "face normal, lit once per triangle at its centroid"
    glsl = "flat.glsl"
    define = "METHOD_FLAT"
    position = "never"
    normal = True

    def tri_floats(self, n_lights: int, specular: bool) -> int:
        return 6  # face normal, centroid

    def setup(self, args: SetupArgs) -> Shading:
        geom, tri = args.geom, args.tri
        assert tri is not None, "flat writes 6 floats a triangle"
        tri[:, :3] = geom.face
        for sl in parallel.slices(geom.count):  # blocks, never triangles: the centroids
            tri[sl, 3:] = geom.corners.block(sl).mean(axis=1).T
        return Shading(tri, None)

    def evaluate(self, px) -> np.ndarray:
        return px.lighting(px.face_normals[px.idx], px.triangles[px.idx].mean(axis=1))


METHOD = Flat()
