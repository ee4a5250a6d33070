"""Per-mesh setup in numpy: scene -> geometry -> variant -> per-triangle data.

Everything here is float64 until :func:`pack` casts to float32. It decides what the scene
needs (issue "simulate only the effects a scene calls for"): a matte material gets no
specular samples, directional lights with an orthographic camera get no per-keypoint L or
V, and the variant's defines name exactly the shader paths compiled in.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from glshade.errors import RenderError
from glshade.geometry import controls, keypoints, normals, parallel
from glshade.scene.camera import Frame
from glshade.scene.model import REFERENCE, Light, Material, RenderSettings, SceneMesh

#: Most lights a render takes (two culling bits each in one uint32).
MAX_LIGHTS = 16


@dataclass(frozen=True, eq=False)
class Geometry:
    """A mesh after the normal setup, in the recentred frame.

    Attributes
    ----------
    corners : CornerRows
        Corner positions minus ``offset``, component-major block by block (see
        :attr:`triangles` for the (m, 3, 3) array).
    face : (m, 3) float64
        Unit face normals.
    corner : (m, 3, 3) float64 or None
        Unit vertex normals at the corners, when the setup formed them this way; the
        keypoint methods on a mesh with no degenerate face skip it and gather the vertex
        normals straight into :attr:`keypoint_rows` (:attr:`normals` gives them either way).
    serpentine : (m, 3) bool or None
        Edges where the quadratic midpoint rule was asked for (with the keypoints).
    keypoint_rows : BlockRows or None
        The six keypoint normals n0..n5 (only computed for ``lee-jen`` and
        ``walia-singh``) as the setup keeps them: (3, 6, k) float64 component-major
        ``[component, keypoint, triangle]`` block by block, the layout the relight kernel
        reads. See :meth:`keypoint_block`, and :attr:`keypoints` for the (m, 6, 3) array.
    """

    corners: normals.CornerRows
    face: np.ndarray
    corner: np.ndarray | None = None  # (m, 3, 3) vertex normals, when computed that way
    serpentine: np.ndarray | None = None
    keypoint_rows: parallel.BlockRows | None = None

    @property
    def count(self) -> int:
        return self.corners.count

    @cached_property
    def triangles(self) -> np.ndarray:
        """(m, 3, 3) float64 corner positions, triangle-major (assembled from
        :attr:`corners` on first use; the setup itself reads only the rows)."""
        return self.corners.triangles()

    @cached_property
    def normals(self) -> np.ndarray:
        """(m, 3, 3) float64 unit vertex normals at the corners (from
        :attr:`keypoint_rows` on first use when the setup wrote them only there)."""
        if self.corner is not None:
            return self.corner
        return self.keypoints[:, :3]

    def keypoint_block(self, sl: slice) -> np.ndarray:
        """(3, 6, k) keypoint normals of the triangles ``sl``, component-major (the stored
        block when ``sl`` is one, else a copy)."""
        return self.keypoint_rows.block(sl)

    @cached_property
    def keypoints(self) -> np.ndarray | None:
        """(m, 6, 3) float64 keypoint normals n0..n5 (assembled from :attr:`keypoint_rows`
        on first use), or None when they were not computed."""
        return None if self.keypoint_rows is None else self.keypoint_rows.stacked()


def geometry(item: SceneMesh, offset: np.ndarray, with_keypoints: bool) -> Geometry:
    """Normals (and the six keypoint normals when asked) of one scene mesh.

    The per-triangle steps run block by block on the setup's threads
    (:mod:`glshade.geometry.parallel`); the result is the same as one whole-array pass. The keypoint
    normals are computed and kept component-major, block by block
    (:attr:`Geometry.keypoint_rows`).
    """
    mesh = item.mesh
    faces = mesh.faces
    corners = normals.CornerRows.gather(mesh.vertices, faces, offset)
    vn = normals.vertex_normals(mesh.vertices, faces, item.normals, corners)
    if not with_keypoints or not vn.plain:
        corner, face = normals.corner_normals(mesh.vertices, faces, item.normals, corners, vn)
    else:  # the corner normals go straight into the keypoint blocks, component-major
        corner, face = None, vn.face
    if not with_keypoints:
        return Geometry(corners, face, corner)
    keypoints._check_mode(item.midpoints)
    m = corners.count
    serp = np.empty((m, 3), dtype=bool)
    rows = parallel.BlockRows.empty(m, 6)

    def block(sl: slice) -> None:
        kn = rows.blocks[(sl.start, sl.stop)]
        if corner is None:
            for k in range(3):  # corners and components, never triangles
                index = vn.welded[sl, k]
                for c in range(3):
                    np.take(vn.rows[c], index, out=kn[c, k])
        else:
            kn[:, :3] = corner[sl].transpose(2, 1, 0)
        serp[sl].T[...] = keypoints.midpoint_rows(
            corners.block(sl), kn[:, :3], face[sl].T, item.midpoints, kn[:, 3:]
        )

    parallel.for_blocks(m, block)
    return Geometry(corners, face, corner, serp, rows)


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
    on_block: Callable[[slice], object] | None = None,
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
    on_block : callable, optional
        ``on_block(slice)`` is called in the calling thread as each block of walia-singh's
        triangles is written into ``out``, in order (:func:`glshade.geometry.parallel.for_blocks`'s
        ``done``): a relight uploads finished blocks while later ones are computed.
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
        for sl in parallel.slices(m):  # blocks, never triangles: the centroids
            tri[sl, 3:] = geom.corners.block(sl).mean(axis=1).T
        return Shading(tri, None)
    if method == "lee-jen":

        def lee_jen(sl: slice) -> None:
            cv = controls.control_values(geom.keypoint_block(sl), axis=1)  # (3, 6, k)
            for k in range(6):  # triangle-major (k, 18) rows: keypoint by keypoint
                tri[sl, 3 * k : 3 * k + 3] = cv[:, k].T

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
    terms = None
    if variant.specular and view.finite:
        terms = _eye_terms(geom, view, cache)
    n = len(lights)
    points = [i for i, li in enumerate(lights) if li.type == "point"]
    stride = 12 if variant.specular else 6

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
            )
            for i, (cd, cs) in zip(points, got, strict=True):
                pairs[i] = (cd.T, None if cs is None else cs.T)
        rows = np.empty((stride, sl.stop - sl.start))  # one light's values, keypoint-major
        for i, light in enumerate(lights):
            if light.type == "directional":
                pairs[i] = controls.directional_controls(
                    kn, light.to_light, view, variant.specular, t, out=rows
                )
            else:
                rows[:6] = pairs[i][0]
                if variant.specular:
                    rows[6:] = pairs[i][1]
            cd, cs = pairs[i]
            tri[sl, stride * i : stride * (i + 1)] = rows.T  # one transposing copy a light
            if flags is not None:
                bits = controls.light_cull_bits(
                    cd, cs, light, material, n, variant.highlight_cull, variant.diffuse_cull
                )
                if i == 0:
                    flags[sl] = bits.astype(np.uint32)  # a contiguous cast, then the copy
                else:
                    flags[sl] |= bits.astype(np.uint32) << np.uint32(2 * i)
                # culled triangles of this block, diffuse and highlight (dict writes are atomic)
                got = np.bincount(bits, minlength=4)  # how many of each bit pattern 0..3
                counts[(sl.start, i)] = (int(got[1] + got[3]), int(got[2] + got[3]))

    counts: dict[tuple[int, int], tuple[int, int]] = {}
    parallel.for_blocks(m, walia, done=on_block)
    stats: dict = {}
    if flags is not None:  # the share of triangles with each bit set, light by light

        def share(bit: int) -> list[float]:
            return [sum(c[bit] for (_, j), c in counts.items() if j == i) / m for i in range(n)]

        if variant.diffuse_cull:
            stats["diffuse_culled"] = share(0)
        if variant.highlight_cull:
            stats["highlight_culled"] = share(1)
    return Shading(tri, flags, stats)


@dataclass
class EyeBlocks:
    """A perspective eye's :class:`~glshade.geometry.controls.EyeTerms`, block by block: the V and
    n.V arrays of every block (views of one allocation each, see
    :func:`glshade.geometry.parallel.block_views`), filled as the relight kernel first meets the
    block, and the terms of the blocks done so far (``(start, stop)`` -> terms)."""

    V: dict[tuple[int, int], np.ndarray]
    nv: dict[tuple[int, int], np.ndarray]
    terms: dict[tuple[int, int], controls.EyeTerms] = field(default_factory=dict)

    def of(
        self, sl: slice, kn: np.ndarray, corners: normals.CornerRows, view: controls.View
    ) -> controls.EyeTerms:
        key = (sl.start, sl.stop)
        got = self.terms.get(key)
        if got is None:  # first use of this eye here: compute and keep (dict writes are atomic)
            out = (self.V[key], self.nv[key]) if key in self.V else None
            got = self.terms[key] = controls.eye_terms(kn, corners.block(sl), view, out=out)
        return got


def _eye_terms(geom: Geometry, view: controls.View, cache: dict | None) -> EyeBlocks:
    """Where the perspective eye's terms of ``geom`` are kept: from ``cache`` when it holds
    those of this eye, else new, empty :class:`EyeBlocks` (stored there, replacing another
    eye's)."""
    key = tuple(view.eye.tolist())
    if cache is not None and cache.get("eye") == key:
        return cache["eye-terms"]
    m = geom.count
    terms = EyeBlocks(parallel.block_views(m, (3, 6)), parallel.block_views(m, (6,)))
    if cache is not None:
        cache["eye"], cache["eye-terms"] = key, terms
    return terms
