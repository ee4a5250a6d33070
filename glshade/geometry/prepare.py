"""The pure planning and numpy setup of a render: scene + GL limits -> per-draw plans ->
upload arrays. No OpenGL here: the renderer, the bench and the tests all call it.

1. :func:`plan_scene`: the frame, the recentring offset, the lights in shader order, and
   per mesh a :class:`DrawPlan` (its :class:`~glshade.methods.Method` and the
   :class:`Variant` of shader paths it compiles). It decides what the scene needs: a matte
   material gets no specular path, directional lights with an orthographic camera no
   per-keypoint L or V, and the variant's defines name exactly the shader paths compiled in.
2. :func:`setup_draw`: one draw's arrays — :func:`geometry` (normals, keypoints),
   :func:`shading` (the method's per-triangle data, written as float32 straight into the
   :class:`Staging` upload arrays) and :func:`corner_records` (per-corner positions and
   normals). Everything is float64 until that write.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from glshade.errors import RenderError
from glshade.geometry import controls, keypoints, normals, parallel, surface
from glshade.methods import registry
from glshade.methods.base import Method, SetupArgs, Shading
from glshade.scene import camera as camera_mod
from glshade.scene.camera import Frame
from glshade.scene.model import Light, Material, RenderSettings, Scene, SceneMesh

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


def geometry(
    item: SceneMesh, offset: np.ndarray, with_keypoints: bool, scale: float = 1.0
) -> Geometry:
    """Normals (and the six keypoint normals when asked) of one scene mesh, in the frame
    ``(p - offset) / scale`` (the plan's: recentred and rescaled to O(1), so that neither
    the float64 cross products here nor the float32 shader over- or underflow at 1e±150).

    The per-triangle steps run block by block on the setup's threads
    (:mod:`glshade.geometry.parallel`); the result is the same as one whole-array pass. The keypoint
    normals are computed and kept component-major, block by block
    (:attr:`Geometry.keypoint_rows`).
    """
    mesh = item.mesh
    faces = mesh.faces
    corners = normals.CornerRows.gather(mesh.vertices, faces, offset, scale)
    rule = item.normal_rule
    vn = normals.vertex_normals(mesh.vertices, faces, rule, corners, **item.normal_options)
    if not with_keypoints or not vn.plain:
        corner, face = normals.corner_normals(mesh.vertices, faces, rule, corners, vn)
    else:  # the corner normals go straight into the keypoint blocks, component-major
        corner, face = None, vn.face
    if not with_keypoints:
        return Geometry(corners, face, corner)
    keypoints.check_mode(item.midpoints)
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
    draw_defines: tuple[tuple[str, object], ...] = ()  # the method's per-mesh defines
    unnormalized: bool = False
    vertex_color: bool = False  # per-corner colours multiply Cm (material.glsl)
    base_texture: bool = False  # a base-colour texture multiplies Cm
    # controls = "gpu": src_floats per triangle go up (the method's source_floats) and the
    # shader forms the tri_floats values from them, in the vertex stage or, when they do
    # not fit the varyings, per pixel
    gpu_controls: bool = False
    src_floats: int = 0
    per_pixel: bool = False
    # the normal output of a method without a per-pixel normal: its vertex normals go up
    # per corner (in_normal) for the output alone (glshade/gpu/outputs.py)
    normal_output: bool = False

    @property
    def vertex_normals(self) -> bool:
        """Per-corner vertex normals are uploaded (``in_normal``)."""
        return self.impl.vertex_normal or self.normal_output

    @property
    def impl(self) -> Method:
        """The :class:`~glshade.methods.Method` object of :attr:`method`."""
        return registry.get_method(self.method)

    @property
    def tri_vec4s(self) -> int:
        return -(-self.tri_floats // 4)

    @property
    def src_vec4s(self) -> int:
        return -(-self.src_floats // 4)

    @property
    def uses_flags(self) -> bool:
        """Per-triangle culling flags reach the fragment stage (uploaded, or formed in the
        vertex stage with GPU controls; per-pixel GPU controls form them where used)."""
        return (self.highlight_cull or self.diffuse_cull) and not self.per_pixel

    @property
    def upload_flags(self) -> bool:
        """The culling flags are computed in numpy and uploaded."""
        return self.uses_flags and not self.gpu_controls

    @property
    def upload_floats(self) -> int:
        """Floats uploaded per triangle: the method's values, or its GPU source data."""
        return self.src_floats if self.gpu_controls else self.tri_floats

    @property
    def needs_position(self) -> bool:
        """Whether the fragment stage gets the interpolated position (the method's
        ``position``: always, or where L or V vary over the surface)."""
        pos = self.impl.position
        varies = self.n_point > 0 or (self.specular and self.finite_viewer)
        return pos == "always" or (pos == "lighting" and varies)

    @property
    def defines(self) -> dict[str, object]:
        impl = self.impl
        d: dict[str, object] = {
            impl.select_define: True,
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
            "SHADE_NORMAL": impl.lighting,
            "VERTEX_NORMAL": self.vertex_normals,
            "NEEDS_POSITION": self.needs_position,
            "METHOD_DIFFUSE": "diffuse" in impl.replaces,
            "METHOD_SPECULAR": "specular" in impl.replaces,
            "MATERIAL_COLOR": self.vertex_color or self.base_texture,
            "VERTEX_COLOR": self.vertex_color,
            "BASE_TEXTURE": self.base_texture,
        }
        d.update({k: True for k, v in flags.items() if v})
        if self.tri_floats and not self.per_pixel:
            d["TRI_VEC4S"] = self.tri_vec4s
        if self.gpu_controls:
            d["GPU_CONTROLS"] = True
            d["SRC_VEC4S"] = self.src_vec4s
            if self.per_pixel:
                d["SRC_PER_PIXEL"] = True
        if self.texture:
            d["TRI_TEX_WIDTH"] = self.texture_width
        d.update(impl.defines(self))
        d.update(self.draw_defines)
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
        if self.gpu_controls and self.per_pixel:
            out.append(
                f"control values formed per pixel from {self.src_floats} uploaded floats a "
                "triangle (controls = gpu: too many for the varyings, or fewer evaluations "
                "than at every corner)"
            )
        elif self.gpu_controls:
            out.append(
                f"control values formed in the vertex stage from {self.src_floats} uploaded "
                "floats a triangle (controls = gpu)"
            )
        if self.highlight_cull:
            out.append("highlight culling")
        if self.diffuse_cull:
            out.append("diffuse culling")
        if self.vertex_color:
            out.append("vertex colours x Cm")
        if self.base_texture:
            out.append("base-colour texture x Cm (bilinear, clamped)")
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


#: GPU controls form their values per pixel (not at every vertex) from this many lights on
#: a mesh with more corners than this many times the image's pixels, besides where they
#: outgrow the varyings. From ``python benchmarks/gpu_controls.py --only corners`` on
#: llvmpipe (2 cores, no MSAA): a 1M-triangle sphere at 1024², at the corners 180 / per
#: pixel 213 ms with 1 light, 318 / 267 with 4; at 256² 135 / 146 and 261 / 137; a
#: 4k-triangle sphere at 1024²: 11 / 17 and 17 / 31; the bunny at 256²: 1.7 / 2.1, 2.6 / 2.7.
PER_PIXEL_RULE = (2, 1.0)


def tri_floats(method: str, n_lights: int, specular: bool) -> int:
    """Per-triangle float count of a method (0: nothing per triangle)."""
    return registry.get_method(method).tri_floats(n_lights, specular)


def choose_variant(
    settings: RenderSettings,
    lights: tuple[Light, ...],
    material: Material,
    frame: Frame,
    limits: dict,
    draw_defines: dict | None = None,
    unnormalized: bool = False,
    overrides: dict | None = None,
    *,
    surface: tuple[bool, bool] = (False, False),
    triangles: int = 0,
) -> Variant:
    """The variant one mesh's draw needs, given the context's limits.

    ``draw_defines`` are the method's per-mesh defines (:meth:`Method.draw_defines`).
    ``triangles`` (the mesh's count) lets GPU controls form their values per pixel rather
    than at every vertex where that is less work (:data:`PER_PIXEL_RULE`).
    ``overrides`` forces fields (``specular``, ``highlight_cull``, ``diffuse_cull``,
    ``lut``, ``screen``, ``finite_viewer``, ``texture``, ``vertex_fetch``, and with GPU
    controls ``per_pixel``) before the per-triangle size and
    the attribute-or-texture choice are derived from them.
    """
    if len(lights) > MAX_LIGHTS:
        raise RenderError(f"{len(lights)} lights given; glshade takes at most {MAX_LIGHTS}")
    method = settings.method
    impl = registry.get_method(method, "render.method")
    culls = impl.culling
    specular = material.has_specular and bool(lights)
    f = {
        "specular": specular,
        "finite_viewer": not frame.camera.orthographic,
        "screen": settings.barycentrics == "screen",
        # a method that replaces the specular term has no x^n to tabulate
        "lut": settings.specular_lut and "specular" not in impl.replaces,
        "highlight_cull": culls and specular and settings.highlight_culling,
        "diffuse_cull": culls and bool(lights) and settings.diffuse_culling,
    }
    overrides = dict(overrides or {})
    texture = overrides.pop("texture", None)
    vertex_fetch = overrides.pop("vertex_fetch", None)
    force_per_pixel = overrides.pop("per_pixel", None)  # GPU controls formed per pixel
    normal_output = bool(overrides.pop("normal_output", False))
    unknown = set(overrides) - set(f)
    if unknown:
        raise RenderError(f"unknown variant override(s) {sorted(unknown)}; allowed: {sorted(f)}")
    f.update(overrides)
    f["highlight_cull"] = f["highlight_cull"] and f["specular"] and culls
    f["diffuse_cull"] = f["diffuse_cull"] and culls and bool(lights)
    n_dir = sum(li.type == "directional" for li in lights)
    floats = impl.tri_floats(len(lights), f["specular"])
    uses_flags = f["highlight_cull"] or f["diffuse_cull"]
    gpu = settings.controls == "gpu" and impl.gpu_controls and bool(floats)
    src = 0
    if gpu:
        fields = {"n_dir": n_dir, "n_point": len(lights) - n_dir, **f}
        src = impl.source_floats(fields)
    # attributes: position, barycentrics, optional normal/flags, then per-triangle vec4s
    fixed = 2 + (impl.vertex_normal or normal_output) + uses_flags + sum(surface)
    vec4s = -(-floats // 4)
    # fragment inputs, a vec4 slot each: barycentrics, position, flags, per-triangle data,
    # and the vertex colour and texture coordinates when present
    fragment = 4 * (3 + vec4s + sum(surface))
    top_varyings = limits.get("max_fragment_input_components", 128)
    fits_varyings = fragment <= top_varyings
    per_pixel = False
    if gpu:  # the source data are attributes; their values flat if they fit, else per pixel
        texture, vertex_fetch = False, False
        w, h = settings.size
        # more corners than pixels and more than one light: fewer evaluations per pixel
        fewer = len(lights) >= PER_PIXEL_RULE[0] and 3 * triangles > PER_PIXEL_RULE[1] * w * h
        per_pixel = not fits_varyings or fewer
        if force_per_pixel is not None:
            per_pixel = bool(force_per_pixel)
        src_vec4s = -(-src // 4)
        if fixed - uses_flags + src_vec4s > limits.get("max_vertex_attribs", 16) or (
            per_pixel and 4 * (3 + src_vec4s + sum(surface)) > top_varyings
        ):
            raise RenderError(
                f"controls = gpu: {src} floats a triangle do not fit this context's vertex "
                "attributes and varyings; use controls = cpu"
            )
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
        # rows of the per-triangle texture: no wider than the GL allows a texture to be
        texture_width=min(Variant.texture_width, limits.get("max_texture_size", 4096)),
        draw_defines=tuple(sorted((draw_defines or {}).items())),
        unnormalized=unnormalized,
        vertex_color=surface[0],
        base_texture=surface[1],
        gpu_controls=gpu,
        src_floats=src,
        per_pixel=per_pixel,
        normal_output=normal_output,
        **f,
    )


def view_of(frame: Frame, offset: np.ndarray, scale: float = 1.0) -> controls.View:
    """The eye in the recentred (and rescaled) frame ``(p - offset) / scale``."""
    eye = (frame.eye - offset) / scale
    return controls.View(eye, -frame.forward, not frame.camera.orthographic)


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
    scale: float = 1.0,
    eye_only: bool = False,
) -> Shading:
    """Per-triangle data of a draw (the method's :meth:`~glshade.methods.Method.setup`):
    also the relight step for methods whose data depend on the lights.

    ``flat``: face normal and centroid; ``lee-jen``: the six control *vectors* of
    Equation 1 applied to the keypoint normals; ``walia-singh``: per light the six diffuse
    and (when specular) six specular control values, plus culling flags.

    Parameters
    ----------
    offset, scale
        The frame of ``geom``'s positions: ``(p - offset) / scale`` (:func:`geometry`'s).
    out : (tri, flags), optional
        Arrays to write into instead of new float64 / uint32 ones: ``tri`` (m, k >=
        ``variant.tri_floats``), for instance float32 views into the upload buffer, and
        ``flags`` (m,) uint32. Values are computed in float64 and cast on the write.
    cache : dict, optional
        Kept by the caller between calls on the same geometry and frame: what does not
        depend on the lights (the perspective eye's per-keypoint terms) is computed once
        and stored here, so a relight only does the per-light work.
    on_block : callable, optional
        ``on_block(slice)`` is called in the calling thread as each block of triangles is
        written into ``out``, in order, by methods that write block by block
        (:func:`glshade.geometry.parallel.for_blocks`'s ``done``): a relight uploads
        finished blocks while later ones are computed.
    eye_only : bool
        Only the eye moved since the last call into ``out`` with this ``cache`` (see
        :attr:`glshade.methods.base.SetupArgs.eye_only`).
    """
    m = geom.count
    floats = variant.upload_floats
    tri_out, flags_out = out if out is not None else (None, None)
    if floats and tri_out is None:
        tri_out = np.empty((m, floats))
    tri = tri_out[:, :floats] if floats else None
    flags = None
    if variant.upload_flags:
        flags = flags_out if flags_out is not None else np.empty(m, dtype=np.uint32)
    args = SetupArgs(
        variant,
        geom,
        lights,
        material,
        frame,
        offset,
        tri,
        flags,
        cache if cache is not None else {},
        on_block,
        scale,
        eye_only,
    )
    return variant.impl.setup(args)


@dataclass(eq=False)
class Staging:
    """A draw's per-triangle upload arrays, written by :func:`shading` in place and
    rewritten by every relight.

    Attributes take one *record* per triangle, not one per corner: triangle t's record
    starts at byte ``t * R`` and the per-triangle attributes use a vertex stride of
    ``R / 3``, so vertex ``3 t`` — the provoking vertex under the first-vertex convention,
    the only one flat inputs are read from — lands on it. The other two vertices read
    bytes of neighbouring records that no flat input ever uses. R is the data rounded up
    to a multiple of 3 words, and a spare record at the end keeps the last vertices'
    reads inside the buffer. This uploads a third of the per-corner copies, and a relight
    writes the float32 values once, where they are computed.

    The texture path (too many lights for the attributes) keeps ``vec4s`` RGBA32F texels
    per triangle in rows of ``width`` texels, and the flags in an R32UI texture.
    """

    vec4s: int
    floats: int
    flags_word: int | None  # word of the flags in a record (attributes) or None
    records: np.ndarray | None = None  # (m + 1, R / 4) float32 (attributes)
    texels: np.ndarray | None = None  # (rows * width, 4) float32 (texture)
    flag_texels: np.ndarray | None = None  # (rows * width,) uint32 (texture)
    width: int = 0
    m: int = 0
    attribute: str = "in_tri"  # the shader's name of the per-triangle vec4 array

    @classmethod
    def of(cls, variant: Variant, m: int) -> Staging:
        floats = variant.upload_floats
        n4 = -(-floats // 4)
        st = cls(n4, floats, None, m=m, width=variant.texture_width)
        if variant.gpu_controls:
            st.attribute = "in_src"
        if variant.texture:
            w = variant.texture_width
            st.texels = np.zeros((max(1, -(-m * n4 // w)) * w, 4), dtype=np.float32)
            if variant.upload_flags:
                st.flag_texels = np.zeros(max(1, -(-m // w)) * w, dtype=np.uint32)
            return st
        words = 4 * n4 + bool(variant.upload_flags)
        if not words:
            return st
        if variant.upload_flags:
            st.flags_word = 4 * n4
        record = 3 * -(-words // 3)
        st.records = np.zeros((m + 1, record), dtype=np.float32)
        return st

    @property
    def views(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(tri (m, floats) float32, flags (m,) uint32) views for :func:`shading`."""
        m, k = self.m, self.floats
        if self.texels is not None:
            tri = self.texels[: m * self.vec4s].reshape(m, 4 * self.vec4s)[:, :k]
            flags = None if self.flag_texels is None else self.flag_texels[:m]
            return (tri if k else None), flags
        if self.records is None:
            return None, None
        tri = self.records[:m, :k] if k else None
        flags = None
        if self.flags_word is not None:
            flags = self.records.view(np.uint32)[:m, self.flags_word]
        return tri, flags

    @property
    def vertex_stride(self) -> int:
        return self.records.shape[1] * 4 // 3

    @property
    def bytes_per_triangle(self) -> int:
        if self.records is not None:
            return self.records.shape[1] * 4
        return 16 * self.vec4s + 4 * (self.flag_texels is not None)

    @property
    def nbytes(self) -> int:
        """Bytes of every upload array."""
        arrays = (self.records, self.texels, self.flag_texels)
        return sum(a.nbytes for a in arrays if a is not None)


def corner_records(variant: Variant, geom: Geometry) -> tuple[np.ndarray, list]:
    """(m, 3, k) float32 per-corner records — the position, and the vertex normal for
    methods that take it — and their attribute parts [(name, format, bytes)]. The
    barycentric corner is not uploaded: the vertex shader takes it from ``gl_VertexID % 3``."""
    with_normal = variant.vertex_normals
    gv = np.empty((geom.count, 3, 6 if with_normal else 3), dtype=np.float32)

    def block(sl: slice) -> None:  # positions from the setup's component-major rows
        rows = geom.corners.block(sl)
        for k in range(3):  # corners and components, never triangles
            for c in range(3):
                gv[sl, k, c] = rows[c, k]

    parallel.for_blocks(geom.count, block)
    parts = [("in_position", "3f", 12)]
    if with_normal:
        gv[..., 3:] = geom.normals
        parts.append(("in_normal", "3f", 12))
    return gv, parts


# -- planning -----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class DrawPlan:
    """One mesh's draw: the mesh, its method object and the variant it compiles."""

    item: SceneMesh
    method: Method
    variant: Variant

    @property
    def defines(self) -> dict[str, object]:
        return self.variant.defines


@dataclass(frozen=True, eq=False)
class ScenePlan:
    """What a render of a scene will do, before any array or GL object exists.

    Attributes
    ----------
    scene : Scene
    frame : glshade.scene.camera.Frame
        The camera (auto-framed when the scene has none).
    offset : (3,) float64
        The recentring: positions go up as ``(p - offset) / scale``.
    mvp : (4, 4) float64
        View-projection of the recentred, rescaled positions.
    lights : tuple of Light
        Directional first, then point (the shader's order).
    draws : tuple of DrawPlan
    """

    scene: Scene
    frame: Frame
    offset: np.ndarray
    mvp: np.ndarray
    lights: tuple[Light, ...]
    draws: tuple[DrawPlan, ...]

    @property
    def scale(self) -> float:
        """The rescaling: positions go up as ``(p - offset) / scale`` (the scene's radius)."""
        return self.frame.scale


def plan_scene(
    scene: Scene,
    limits: dict,
    *,
    unnormalized_lee_jen: bool = False,
    variant_overrides: dict | None = None,
) -> ScenePlan:
    """Plan a render: frame, recentring, lights and one :class:`DrawPlan` per mesh.

    Parameters
    ----------
    limits : dict
        The context's limits (``max_vertex_attribs``, ``max_fragment_input_components``);
        ``{}`` takes Mesa llvmpipe's (16 and 128).
    unnormalized_lee_jen : bool
        ``lee-jen`` without its final normalization (tests).
    variant_overrides : dict, optional
        Force fields of :class:`Variant` (see :func:`choose_variant`).
    """
    settings = scene.render
    size = settings.size
    bounds = scene.bounds
    frame = camera_mod.resolve(scene.camera, bounds, size, scene.points)
    # recentre and rescale: positions go up as (p - offset) / scale, O(1) at any scale,
    # and the matrix is the camera's in that frame (camera.Frame.normalized)
    offset = frame.centre
    mvp = frame.normalized
    lights = ordered_lights(scene.lights)
    method = registry.get_method(settings.method, "render.method")
    draws = []
    for item in scene.meshes:
        variant = choose_variant(
            settings,
            lights,
            item.material,
            frame,
            limits,
            method.draw_defines(item),
            unnormalized_lee_jen,
            variant_overrides,
            surface=surface.has_surface_color(item.mesh),
            triangles=len(item.mesh.faces),
        )
        draws.append(DrawPlan(item, method, variant))
    return ScenePlan(scene, frame, offset, mvp, lights, tuple(draws))


@dataclass(eq=False)
class DrawArrays:
    """One draw's numpy setup, ready to upload.

    Attributes
    ----------
    geom : Geometry
    staging : Staging
        The per-triangle upload arrays (the relights rewrite them in place).
    shade : Shading
        The method's per-triangle data (views into ``staging``) and culling stats.
    corners : (m, 3, k) float32
        Per-corner records (:func:`corner_records`), ``parts`` their attributes.
    cache : dict
        What a relight of this draw reuses.
    """

    geom: Geometry
    staging: Staging
    shade: Shading
    corners: np.ndarray
    parts: list
    cache: dict

    @property
    def nbytes(self) -> int:
        """Bytes uploaded: the corner records and the per-triangle arrays."""
        return self.corners.nbytes + self.staging.nbytes


def setup_draw(plan: ScenePlan, draw: DrawPlan) -> DrawArrays:
    """Everything a draw uploads, in numpy: normals (and keypoints when the method asks),
    the method's per-triangle data written into the float32 upload arrays, and the
    per-corner records."""
    geom = geometry(draw.item, plan.offset, draw.method.keypoints, plan.scale)
    staging = Staging.of(draw.variant, geom.count)
    cache: dict = {}
    shade = shading(
        draw.variant,
        geom,
        plan.lights,
        draw.item.material,
        plan.frame,
        plan.offset,
        out=staging.views,
        cache=cache,
        scale=plan.scale,
    )
    gv, parts = corner_records(draw.variant, geom)
    if draw.variant.vertex_color or draw.variant.base_texture:
        extra, more = surface.corner_attributes(
            draw.item.mesh, draw.variant.vertex_color, draw.variant.base_texture
        )
        gv, parts = np.concatenate([gv, extra], axis=2), parts + more
    return DrawArrays(geom, staging, shade, gv, parts, cache)
