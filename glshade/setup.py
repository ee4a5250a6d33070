"""Per-mesh setup in numpy: scene -> geometry -> variant -> per-triangle data.

Everything here is float64 until :func:`pack` casts to float32. It decides what the scene
needs (issue "simulate only the effects a scene calls for"): a matte material gets no
specular samples, directional lights with an orthographic camera get no per-keypoint L or
V, and the variant's defines name exactly the shader paths compiled in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import controls, keypoints, normals, parallel
from .camera import Frame
from .errors import RenderError
from .scene import REFERENCE, Light, Material, RenderSettings, SceneMesh

#: Most lights a render takes (two culling bits each in one uint32).
MAX_LIGHTS = 16


@dataclass(frozen=True, eq=False)
class Geometry:
    """A mesh after the normal setup, in the recentred frame.

    Attributes
    ----------
    triangles : (m, 3, 3) float64
        Corner positions minus ``offset``.
    normals : (m, 3, 3) float64
        Unit vertex normals at the corners.
    face : (m, 3) float64
        Unit face normals.
    keypoints : (m, 6, 3) float64 or None
        n0..n5 (only computed for ``lee-jen`` and ``walia-singh``).
    serpentine : (m, 3) bool or None
        Edges where the quadratic midpoint rule was asked for.

    ``normals`` is a view of ``keypoints[:, :3]`` when the keypoints are computed.
    """

    triangles: np.ndarray
    normals: np.ndarray
    face: np.ndarray
    keypoints: np.ndarray | None
    serpentine: np.ndarray | None

    @property
    def count(self) -> int:
        return len(self.triangles)

    @cached_property
    def control_vectors(self) -> np.ndarray | None:
        """(m, 6, 3) float64 Equation 1's control values of the keypoint normals, component
        by component: lee-jen's per-triangle data (computed on first use)."""
        if self.keypoints is None:
            return None
        kn = self.keypoints
        out = np.empty_like(kn)

        def block(sl: slice) -> None:
            out[sl] = controls.control_values(kn[sl], axis=1)

        parallel.for_blocks(len(kn), block)
        return out


def geometry(item: SceneMesh, offset: np.ndarray, with_keypoints: bool) -> Geometry:
    """Normals (and the six keypoint normals when asked) of one scene mesh.

    The per-triangle steps run block by block on the setup's threads
    (:mod:`glshade.parallel`); the result is the same as one whole-array pass.
    """
    mesh = item.mesh
    tri = mesh.triangles
    tri -= offset
    corner, face = normals.corner_normals(mesh.vertices, mesh.faces, item.normals, tri)
    if not with_keypoints:
        return Geometry(tri, corner, face, None, None)
    m = len(tri)
    kn = np.empty((m, 6, 3))
    serp = np.empty((m, 3), dtype=bool)

    def block(sl: slice) -> None:
        c = corner[sl]
        kn[sl, :3] = c
        kn[sl, 3:], serp[sl] = keypoints.midpoint_normals(tri[sl], c, face[sl], item.midpoints)

    parallel.for_blocks(m, block)
    return Geometry(tri, kn[:, :3], face, kn, serp)


def ordered_lights(lights: tuple[Light, ...]) -> tuple[Light, ...]:
    """Directional lights first, then point lights (the shader's order)."""
    return tuple(li for li in lights if li.type == "directional") + tuple(
        li for li in lights if li.type == "point"
    )


@dataclass(frozen=True)
class Variant:
    """Which shader paths one draw compiles in; ``defines`` is the program cache key."""

    method: str
    n_dir: int
    n_point: int
    specular: bool
    finite_viewer: bool
    screen: bool
    lut: bool
    highlight_cull: bool
    diffuse_cull: bool
    tri_floats: int
    texture: bool = False
    vertex_fetch: bool = False
    texture_width: int = 4096
    reference: str | None = None
    unnormalized: bool = False

    @property
    def tri_vec4s(self) -> int:
        return -(-self.tri_floats // 4)

    @property
    def uses_flags(self) -> bool:
        return self.highlight_cull or self.diffuse_cull

    @property
    def defines(self) -> dict[str, object]:
        name = {
            "flat": "FLAT",
            "gouraud": "GOURAUD",
            "phong": "PHONG",
            "lee-jen": "LEEJEN",
            "walia-singh": "WALIA",
            REFERENCE: "REFERENCE",
        }[self.method]
        d: dict[str, object] = {
            f"METHOD_{name}": True,
            "N_DIR": self.n_dir,
            "N_POINT": self.n_point,
        }
        flags = {
            "SPECULAR": self.specular,
            "FINITE_VIEWER": self.finite_viewer,
            "SCREEN_BARY": self.screen,
            "SPECULAR_LUT": self.lut and self.specular,
            "HIGHLIGHT_CULL": self.highlight_cull,
            "DIFFUSE_CULL": self.diffuse_cull,
            "TRI_TEXTURE": self.texture,
            "TRI_VERTEX_FETCH": self.texture and self.vertex_fetch,
            "LEEJEN_UNNORMALIZED": self.unnormalized,
        }
        d.update({k: True for k, v in flags.items() if v})
        if self.tri_floats:
            d["TRI_VEC4S"] = self.tri_vec4s
        if self.texture:
            d["TRI_TEX_WIDTH"] = self.texture_width
        if self.method == "walia-singh":
            d["WALIA_STRIDE"] = 12 if self.specular else 6
        if self.reference:
            d[f"REF_{self.reference.upper()}"] = True
        return d

    @property
    def effects(self) -> list[str]:
        """Human-readable list of what is compiled in (for ``--explain``)."""
        out = [
            f"method {self.method}",
            f"{self.n_dir} directional + {self.n_point} point light(s)",
            "specular" if self.specular else "no specular (matte)",
            "perspective viewer (per-pixel/per-keypoint V)"
            if self.finite_viewer
            else "orthographic viewer (constant V)",
            "screen-space barycentrics" if self.screen else "perspective-correct barycentrics",
        ]
        if self.lut and self.specular:
            out.append("specular lookup table")
        if self.highlight_cull:
            out.append("highlight culling")
        if self.diffuse_cull:
            out.append("diffuse culling")
        if self.texture and self.vertex_fetch:
            out.append(
                "per-triangle data in a texture, fetched per vertex (too many for the attributes)"
            )
        elif self.texture:
            out.append(
                "per-triangle data in a texture, fetched per pixel (too many for the attributes "
                "and the varyings)"
            )
        return out


def tri_floats(method: str, n_lights: int, specular: bool) -> int:
    """Per-triangle float count of a method (0: nothing per triangle)."""
    if method == "flat":
        return 6
    if method == "lee-jen":
        return 18
    if method == "walia-singh":
        return n_lights * (12 if specular else 6)
    return 0


def choose_variant(
    settings: RenderSettings,
    lights: tuple[Light, ...],
    material: Material,
    frame: Frame,
    limits: dict,
    reference: str | None = None,
    unnormalized: bool = False,
    overrides: dict | None = None,
) -> Variant:
    """The variant one mesh's draw needs, given the context's limits.

    ``overrides`` forces fields (``specular``, ``highlight_cull``, ``diffuse_cull``,
    ``lut``, ``screen``, ``finite_viewer``, ``texture``) before the per-triangle size and
    the attribute-or-texture choice are derived from them.
    """
    if len(lights) > MAX_LIGHTS:
        raise RenderError(f"{len(lights)} lights given; glshade takes at most {MAX_LIGHTS}")
    method = settings.method
    walia = method == "walia-singh"
    specular = material.has_specular and bool(lights)
    f = {
        "specular": specular,
        "finite_viewer": not frame.camera.orthographic,
        "screen": settings.barycentrics == "screen",
        "lut": settings.specular_lut,
        "highlight_cull": walia and specular and settings.highlight_culling,
        "diffuse_cull": walia and bool(lights) and settings.diffuse_culling,
    }
    overrides = dict(overrides or {})
    texture = overrides.pop("texture", None)
    vertex_fetch = overrides.pop("vertex_fetch", None)
    unknown = set(overrides) - set(f)
    if unknown:
        raise RenderError(f"unknown variant override(s) {sorted(unknown)}; allowed: {sorted(f)}")
    f.update(overrides)
    f["highlight_cull"] = f["highlight_cull"] and f["specular"] and walia
    f["diffuse_cull"] = f["diffuse_cull"] and walia and bool(lights)
    n_dir = sum(li.type == "directional" for li in lights)
    floats = tri_floats(method, len(lights), f["specular"])
    uses_flags = f["highlight_cull"] or f["diffuse_cull"]
    # attributes: position, barycentrics, optional normal/flags, then per-triangle vec4s
    fixed = 2 + (method in ("phong", "gouraud")) + uses_flags
    vec4s = -(-floats // 4)
    # fragment inputs, a vec4 slot each: barycentrics, position, flags, per-triangle data
    fragment = 4 * (3 + vec4s)
    fits_varyings = fragment <= limits.get("max_fragment_input_components", 128)
    if texture is None:
        texture = bool(floats) and fixed + vec4s > limits.get("max_vertex_attribs", 16)
    if vertex_fetch is None:  # from the texture once per vertex, then flat like attributes
        vertex_fetch = fits_varyings
    return Variant(
        method=method,
        n_dir=n_dir,
        n_point=len(lights) - n_dir,
        tri_floats=floats,
        texture=bool(texture) and bool(floats),
        vertex_fetch=bool(vertex_fetch),
        reference=reference,
        unnormalized=unnormalized,
        **f,
    )


def view_of(frame: Frame, offset: np.ndarray) -> controls.View:
    """The eye in the recentred frame."""
    return controls.View(frame.eye - offset, -frame.forward, not frame.camera.orthographic)


@dataclass
class Shading:
    """What one draw uploads besides positions: per-triangle data and culling flags."""

    tri: np.ndarray | None  # (m, tri_floats) float64, or the float32 upload view it went to
    flags: np.ndarray | None  # (m,) uint32
    stats: dict = field(default_factory=dict)


def shading(
    variant: Variant,
    geom: Geometry,
    lights: tuple[Light, ...],
    material: Material,
    frame: Frame,
    offset: np.ndarray,
    *,
    out: tuple[np.ndarray | None, np.ndarray | None] | None = None,
    cache: dict | None = None,
) -> Shading:
    """Per-triangle data of a draw: the relight step (recomputed when lights move).

    ``flat``: face normal and centroid; ``lee-jen``: the six control *vectors* of
    Equation 1 applied to the keypoint normals; ``walia-singh``: per light the six diffuse
    and (when specular) six specular control values, plus culling flags.

    Parameters
    ----------
    out : (tri, flags), optional
        Arrays to write into instead of new float64 / uint32 ones: ``tri`` (m, k >=
        ``variant.tri_floats``), for instance float32 views into the upload buffer, and
        ``flags`` (m,) uint32. Values are computed in float64 and cast on the write.
    cache : dict, optional
        Kept by the caller between calls on the same geometry and frame: what does not
        depend on the lights (the perspective eye's per-keypoint terms) is computed once
        and stored here, so a relight only does the per-light work.
    """
    m = geom.count
    method = variant.method
    floats = variant.tri_floats
    tri_out, flags_out = out if out is not None else (None, None)
    if floats and tri_out is None:
        tri_out = np.empty((m, floats))
    tri = tri_out[:, :floats] if floats else None
    if method == "flat":
        tri[:, :3] = geom.face
        tri[:, 3:] = geom.triangles.mean(axis=1)
        return Shading(tri, None)
    if method == "lee-jen":
        kn = geom.keypoints

        def lee_jen(sl: slice) -> None:
            tri[sl] = controls.control_values(kn[sl], axis=1).reshape(-1, 18)

        parallel.for_blocks(m, lee_jen)
        return Shading(tri, None)
    if method != "walia-singh":
        return Shading(None, None)
    if not lights:  # ambient only: nothing per triangle
        return Shading(np.empty((m, 0)), None)
    view = view_of(frame, offset)
    flags = None
    if variant.uses_flags:
        flags = flags_out if flags_out is not None else np.empty(m, dtype=np.uint32)
    major = _keypoint_major(geom, cache)
    terms = None
    if variant.specular and view.finite:
        terms = _eye_terms(geom, view, cache)
    n = len(lights)
    points = [i for i, li in enumerate(lights) if li.type == "point"]
    stride = 12 if variant.specular else 6
    tri9 = geom.triangles.reshape(m, 9)

    def walia(sl: slice) -> None:
        t = None
        if terms is not None:
            t = controls.EyeTerms(terms.nv[:, sl], terms.inv[:, sl], terms.one_vv[:, sl])
        pairs: dict[int, tuple] = {}
        if points:  # point lights: L (and H) at every keypoint position, (m, 6) layout
            sub = tuple(lights[i] for i in points)
            got = controls.per_light_controls(
                geom.keypoints[sl], geom.triangles[sl], sub, view, variant.specular, offset
            )
            for i, (cd, cs) in zip(points, got, strict=True):
                pairs[i] = (cd.T, None if cs is None else cs.T)
        for i, light in enumerate(lights):
            if light.type == "directional":
                pairs[i] = controls.directional_controls(
                    major[:, :, sl], tri9[sl], light.to_light, view, variant.specular, t
                )
            cd, cs = pairs[i]
            tri[sl, stride * i : stride * i + 6] = cd.T
            if cs is not None:
                tri[sl, stride * i + 6 : stride * i + 12] = cs.T
            if flags is not None:
                bits = controls.light_cull_bits(
                    cd, cs, light, material, n, variant.highlight_cull, variant.diffuse_cull
                )
                if i == 0:
                    flags[sl] = bits
                else:
                    flags[sl] |= bits << np.uint32(2 * i)

    parallel.for_blocks(m, walia)
    stats: dict = {}
    if flags is not None:
        bits = np.arange(n, dtype=np.uint32)
        if variant.diffuse_cull:
            stats["diffuse_culled"] = ((flags[:, None] >> (2 * bits)) & 1).mean(axis=0).tolist()
        if variant.highlight_cull:
            share = ((flags[:, None] >> (2 * bits + 1)) & 1).mean(axis=0)
            stats["highlight_culled"] = share.tolist()
    return Shading(tri, flags, stats)


def _keypoint_major(geom: Geometry, cache: dict | None) -> np.ndarray:
    """(3, 6, m) float64 keypoint normals component-major, for the relight kernel
    (:func:`controls.directional_controls`); kept in ``cache``."""
    if cache is not None and "keypoint-major" in cache:
        return cache["keypoint-major"]
    kn = geom.keypoints
    out = np.empty((3, 6, geom.count))

    def block(sl: slice) -> None:
        out[:, :, sl] = kn[sl].transpose(2, 1, 0)

    parallel.for_blocks(geom.count, block)
    if cache is not None:
        cache["keypoint-major"] = out
    return out


def _eye_terms(geom: Geometry, view: controls.View, cache: dict | None) -> controls.EyeTerms:
    """The perspective eye's per-keypoint terms of ``geom``, keypoint-major (6, m): from
    ``cache`` when it holds them for this eye, else computed block by block (and stored
    there, replacing another eye's)."""
    key = tuple(view.eye.tolist())
    if cache is not None and cache.get("eye") == key:
        return cache["eye-terms"]
    m = geom.count
    nv, inv, one_vv = np.empty((6, m)), np.empty((6, m)), np.empty((6, m))
    major = _keypoint_major(geom, cache)
    eye = view.eye
    eps = controls.POINT_EPS * max(1.0, float(np.abs(eye).max()))
    corners = geom.triangles

    def block(sl: slice) -> None:
        # keypoint-major rows: eye - p per component, from the corners (Equation 1's order)
        dist2 = None
        dot = None
        for c in range(3):
            d = controls.KEYPOINTS.T @ corners[sl, :, c].T  # p_c at the six keypoints
            np.subtract(eye[c], d, out=d)
            nd = major[c, :, sl] * d
            dot = nd if dot is None else np.add(dot, nd, out=dot)
            d *= d
            dist2 = d if dist2 is None else np.add(dist2, d, out=dist2)
        dist = np.sqrt(dist2, out=dist2)
        ok = dist > eps
        r = inv[:, sl]
        r[...] = 0.0
        np.divide(1.0, dist, out=r, where=ok)
        np.multiply(dot, r, out=nv[:, sl])
        np.add(ok, 1.0, out=one_vv[:, sl])

    parallel.for_blocks(m, block)
    terms = controls.EyeTerms(nv, inv, one_vv)
    if cache is not None:
        cache["eye"], cache["eye-terms"] = key, terms
    return terms
