"""``walia-singh``: bi-quadratic interpolation of *intensity* (SPEC §2-§3).

Per triangle and light, the six cosines nk.Lk (and nk.Hk with a specular term) at the
keypoints become the control values of Equation 1; the fragment stage evaluates B_d and
B_s and clamps after interpolating. Those values depend on the lights (a relight reruns
the setup) and, with a perspective eye and a specular term, on the eye. Triangles whose
Bernstein points prove a light's diffuse or highlight term zero (or below half an 8-bit
step) get culling flags.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from glshade.geometry import controls, keypoints, normals, parallel
from glshade.methods.base import Method, SetupArgs, Shading
from glshade.scene import spot


@dataclass
class EyeBlocks:
    """A perspective eye's :class:`~glshade.geometry.controls.EyeTerms`, block by block.

    Kept (``keep``): the V and n.V arrays of every block (views of one allocation each, see
    :func:`glshade.geometry.parallel.block_views`), filled as the relight kernel first meets
    the block, and the terms of the blocks done so far (``(start, stop)`` -> terms). Not
    kept: each block's terms are computed into temporaries of the block's size and
    dropped with them (no whole-mesh arrays: 24 floats a triangle)."""

    V: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)
    nv: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)
    terms: dict[tuple[int, int], controls.EyeTerms] = field(default_factory=dict)
    keep: bool = False

    def of(
        self, sl: slice, kn: np.ndarray, corners: normals.CornerRows, view: controls.View
    ) -> controls.EyeTerms:
        if not self.keep:
            return controls.eye_terms(kn, corners.block(sl), view)
        key = (sl.start, sl.stop)
        got = self.terms.get(key)
        if got is None:  # first use of this eye here: compute and keep (dict writes are atomic)
            out = (self.V[key], self.nv[key]) if key in self.V else None
            got = self.terms[key] = controls.eye_terms(kn, corners.block(sl), view, out=out)
        return got


def eye_blocks(geom, view: controls.View, cache: dict | None) -> EyeBlocks:
    """Where the perspective eye's terms of ``geom`` come from.

    The first setup with an eye (a prepare, a camera move) computes them block by block
    and keeps nothing; a second one with the same eye (a relight) keeps them in ``cache``
    for itself and every later relight (replacing nothing: another eye's were never
    kept, or are dropped here)."""
    key = tuple(view.eye.tolist())
    if cache is None:
        return EyeBlocks()
    if cache.get("eye") != key:  # a new eye: keep nothing (and free another eye's terms)
        cache["eye"] = key
        cache.pop("eye-terms", None)
        return EyeBlocks()
    kept = cache.get("eye-terms")
    if kept is None:  # the same eye again: a relight; keep them from now on
        m = geom.count
        kept = cache["eye-terms"] = EyeBlocks(
            parallel.block_views(m, (3, 6)), parallel.block_views(m, (6,)), keep=True
        )
    return kept


#: Floats of the six keypoint normals (what controls = "gpu" uploads; the corners, where
#: needed, come from the position buffer: WaliaSingh.source_corners).
KEYPOINT_FLOATS = 18


class WaliaSingh(Method):
    name = "walia-singh"
    description = "bi-quadratic interpolation of the diffuse and specular intensities"
    glsl = "walia_singh.glsl"
    define = "METHOD_WALIA"
    keypoints = True
    position = "never"
    lighting = False  # L and H come from the per-triangle control values
    relights = True
    eye_dependent = True
    culling = True
    gpu_controls = True

    def defines(self, variant) -> dict[str, object]:
        d: dict[str, object] = {"WALIA_STRIDE": 12 if variant.specular else 6}
        if variant.gpu_controls and variant.src_corners:
            d["WALIA_POSITIONS"] = True
        return d

    def depends_on_eye(self, variant) -> bool:
        # only the specular control values follow the eye
        return variant.specular and not variant.gpu_controls

    def source_floats(self, variant_fields: dict) -> int:
        """The six keypoint normals."""
        return KEYPOINT_FLOATS

    def source_corners(self, variant_fields: dict) -> bool:
        """The three corners too where L or V varies over the triangle (point or spot
        lights, or a specular term with a perspective eye)."""
        f = variant_fields
        lit = f["n_point"] > 0 or f.get("n_spot", 0) > 0
        return bool(lit or (f["specular"] and f["finite_viewer"]))

    def light_uniforms(self, variant, lights: tuple, material) -> dict[str, object]:
        if not (variant.gpu_controls and variant.highlight_cull):
            return {}
        n = len(lights)
        roots = [controls.highlight_root(li, material, n) for li in lights]
        # the shader's "cull everywhere" (a root above 1: even P = 1 is below the budget)
        return {"u_cull_root": np.array([r if r <= 1.0 else 3e38 for r in roots])}

    def tri_floats(self, n_lights: int, specular: bool) -> int:
        return n_lights * (12 if specular else 6)

    def setup(self, args: SetupArgs) -> Shading:
        variant, geom, lights, material = args.variant, args.geom, args.lights, args.material
        m = geom.count
        if not lights:  # ambient only: nothing per triangle
            return Shading(np.empty((m, 0)), None)
        if variant.gpu_controls:  # the source only: the shader forms the control values
            return self._gpu_source(args)
        tri, flags, offset = args.tri, args.flags, args.offset
        assert tri is not None, "walia-singh writes 6 or 12 floats a light, and has lights"
        view = controls.view_of(args.frame, offset, args.scale)
        terms = None
        if variant.specular and view.finite:
            terms = eye_blocks(geom, view, args.cache)
        n = len(lights)
        # point and spot lights: L at every keypoint (a spot's cone multiplies per pixel)
        points = [i for i, li in enumerate(lights) if li.type != "directional"]
        stride = 12 if variant.specular else 6
        # a camera move with the same lights: only the specular values (and highlight bits)
        # follow the eye; the diffuse ones and their bits in the arrays stay
        eye_only = args.eye_only and variant.specular and "walia-counts" in args.cache
        first = 6 if eye_only else 0  # the first value of a light's stride to write

        def walia(sl: slice) -> None:
            kn = geom.keypoint_block(sl)
            t = None if terms is None else terms.of(sl, kn, geom.corners, view)
            pairs: dict[int, tuple] = {}
            if points:  # point lights: L (and H) at every keypoint position, (k, 6) layout
                sub = tuple(lights[i] for i in points)
                got = controls.per_light_controls(
                    kn.transpose(2, 1, 0),
                    geom.corners.block(sl).transpose(2, 1, 0),
                    sub,
                    view,
                    variant.specular,
                    offset,
                    args.scale,
                )
                for i, (cd, cs) in zip(points, got, strict=True):
                    pairs[i] = (cd.T, None if cs is None else cs.T)
            rows = np.empty((stride, sl.stop - sl.start))  # one light's values, keypoint-major
            for i, light in enumerate(lights):
                if light.type == "directional":
                    pairs[i] = controls.directional_controls(
                        kn,
                        light.to_light,
                        view,
                        variant.specular,
                        t,
                        out=rows,
                        diffuse=not eye_only,
                    )
                else:
                    rows[:6] = pairs[i][0]
                    if variant.specular:
                        rows[6:] = pairs[i][1]
                cd, cs = pairs[i]
                # into the light's columns of the records, one value a row: about twice as
                # fast as one transposing copy of the rows (the same float32 casts)
                dst = tri[sl, stride * i : stride * (i + 1)]
                for j in range(first, stride):  # six or twelve values, never triangles
                    dst[:, j] = rows[j]
                if flags is not None:
                    bits = controls.light_cull_bits(
                        cd,
                        cs,
                        light,
                        material,
                        n,
                        variant.highlight_cull,
                        variant.diffuse_cull and not eye_only,
                    )
                    if eye_only:  # this light's highlight bit only
                        flags[sl] &= ~np.uint32(2 << (2 * i))
                        flags[sl] |= bits.astype(np.uint32) << np.uint32(2 * i)
                    elif i == 0:
                        flags[sl] = bits.astype(np.uint32)  # a contiguous cast, then the copy
                    else:
                        flags[sl] |= bits.astype(np.uint32) << np.uint32(2 * i)
                    # culled triangles of this block, diffuse and highlight (atomic dict writes)
                    tally = np.bincount(bits, minlength=4)  # how many of each bit pattern 0..3
                    diffuse = old[(sl.start, i)][0] if eye_only else int(tally[1] + tally[3])
                    counts[(sl.start, i)] = (diffuse, int(tally[2] + tally[3]))

        counts: dict[tuple[int, int], tuple[int, int]] = {}
        old = args.cache.get("walia-counts", {})
        parallel.for_blocks(m, walia, done=args.on_block)
        args.cache["walia-counts"] = counts
        stats: dict = {}
        if flags is not None:  # the share of triangles with each bit set, light by light

            def share(bit: int) -> list[float]:
                return [sum(c[bit] for (_, j), c in counts.items() if j == i) / m for i in range(n)]

            if variant.diffuse_cull:
                stats["diffuse_culled"] = share(0)
            if variant.highlight_cull:
                stats["highlight_culled"] = share(1)
        return Shading(tri, flags, stats)

    def _gpu_source(self, args: SetupArgs) -> Shading:
        """Keypoint normals n0..n5 into the upload records, block by block, keypoint-major
        as the shader reads them."""
        geom, tri = args.geom, args.tri
        assert tri is not None, "the GPU-controls source is at least the six keypoint normals"

        def block(sl: slice) -> None:
            self.source_block(tri, sl, geom.keypoint_block(sl), geom.corners.block(sl))

        parallel.for_blocks(geom.count, block, done=args.on_block)
        return Shading(tri, None, {})

    @staticmethod
    def source_block(tri: np.ndarray, sl: slice, kn: np.ndarray, corners: np.ndarray) -> None:
        """One block of the ``controls = "gpu"`` source: the keypoint normals ``kn`` (3, 6, k),
        component-major float64, into ``tri[sl]`` keypoint-major as the shader reads them
        (float32). The corners (3, 3, k) are not written: the shader reads them from the
        position buffer, where they are the same float32 values."""
        columns = [kn[c, k] for k in range(6) for c in range(3)]  # keypoint-major
        parallel.columns_into(tri[sl], columns)

    def evaluate(self, px) -> np.ndarray:
        """Six cosines per keypoint, Equation 1, clamp after interpolating; the culling
        as the setup does it; a spot light's cone factor at the pixel's position."""
        mat, settings, lights = px.material, px.settings, px.lights
        kn = px.keypoint_normals
        kp = keypoints.keypoint_positions(px.triangles)
        Cm = px.material_color if px.surface_color else np.asarray(mat.color)
        Cs = np.asarray(mat.specular_color)
        out = np.broadcast_to(Cm * mat.ambient, px.positions.shape).copy()
        V = px.eye - kp if px.finite else np.broadcast_to(px.view_dir, kp.shape)
        if px.finite:
            V = V / np.linalg.norm(V, axis=-1, keepdims=True)
        idx, b = px.idx, px.b
        shadow = px.visibility  # (n, lights) or None: the pixel's visibility per light
        for j, light in enumerate(lights):
            L = px.to_light(light, kp)
            cd = controls.control_values(np.einsum("mkc,mkc->mk", kn, L))
            d = np.clip(controls.evaluate(cd[idx], b), 0.0, 1.0)
            dark = controls.bernstein_points(cd).max(axis=1) <= 0.0
            c = mat.diffuse * d[:, None] * Cm
            if mat.has_specular:
                hh = L + V
                hl = np.linalg.norm(hh, axis=-1, keepdims=True)
                H = np.where(hl > controls.HALF_EPS, hh / np.where(hl > 0, hl, 1), 0.0)
                cs = controls.control_values(np.einsum("mkc,mkc->mk", kn, H))
                s = np.clip(controls.evaluate(cs[idx], b), 0.0, 1.0) ** mat.shininess
                if settings.highlight_culling:
                    peak = np.clip(controls.bernstein_points(cs).max(axis=1), 0.0, 1.0)
                    scale = mat.specular * float(np.max(light.radiance * Cs))
                    budget = controls.CULL_THRESHOLD / len(lights)  # as controls.cull_flags
                    s = np.where((scale * peak**mat.shininess < budget)[idx], 0.0, s)
                # the (d > 0) gate where B_d is positive, not where rounding leaves a tiny
                # positive d on a triangle whose Bernstein points are all <= 0
                lit = (d > 0) & ~dark[idx]
                c = c + mat.specular * np.where(lit, s, 0.0)[:, None] * Cs
            if settings.diffuse_culling:
                c = np.where(dark[idx][:, None], 0.0, c)
            if light.type == "spot":  # per pixel: the cone multiplies B_d and B_s's terms
                c = c * spot.light_factor(light, px.positions)[:, None]
            if shadow is not None:  # and the shadow at the pixel too
                c = c * shadow[:, j, None]
            out = out + light.radiance * c
        return out


METHOD = WaliaSingh()
