"""``lee-jen``: Equation 1 applied to the six keypoint normals, renormalized (SPEC §2-§3)."""

from __future__ import annotations

import numpy as np

from glshade.geometry import controls, parallel
from glshade.methods.base import Method, SetupArgs, Shading


class LeeJen(Method):
    name = "lee-jen"
    description = "bi-quadratic interpolation of the six keypoint normals, lit per pixel"
    glsl = "lee_jen.glsl"
    define = "METHOD_LEEJEN"
    keypoints = True
    position = "lighting"
    normal = True

    def defines(self, variant) -> dict[str, object]:
        return {"LEEJEN_UNNORMALIZED": True} if variant.unnormalized else {}

    def tri_floats(self, n_lights: int, specular: bool) -> int:
        return 18  # six control vectors

    def setup(self, args: SetupArgs) -> Shading:
        geom, tri = args.geom, args.tri
        assert tri is not None, "lee-jen writes 18 floats a triangle"

        def block(sl: slice) -> None:
            cv = controls.control_values(geom.keypoint_block(sl), axis=1)  # (3, 6, k)
            for k in range(6):  # triangle-major (k, 18) rows: keypoint by keypoint
                tri[sl, 3 * k : 3 * k + 3] = cv[:, k].T

        parallel.for_blocks(geom.count, block)
        return Shading(tri, None)

    def evaluate(self, px) -> np.ndarray:
        C = controls.control_values(np.moveaxis(px.keypoint_normals, 1, 2))  # (m, 3, 6)
        N = controls.evaluate_vectors(np.moveaxis(C, 1, 2)[px.idx], px.b)
        if not px.unnormalized_lee_jen:
            N /= np.linalg.norm(N, axis=1, keepdims=True)
        return px.lighting(N, px.positions)


METHOD = LeeJen()
