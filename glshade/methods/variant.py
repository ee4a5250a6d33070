"""Shader variants: which paths one draw's program compiles in, decided from the scene.

A :class:`Variant` is a method (a :class:`~glshade.methods.Method` object) together with
what the scene asks of it: the light counts, a specular term or none, the viewer, the
barycentrics, culling, and how the per-triangle data reach the shader (attributes, a
texture, or GPU-formed controls) given the context's :class:`~glshade.gpu.limits.GLLimits`.
Its :attr:`Variant.defines` are the program cache key and name exactly the shader paths
compiled in; :attr:`Variant.effects` says the same in words (``--explain``).

It lives with the methods because a method's hooks read it (``defines(variant)``,
``setup(args)`` with ``args.variant``), and it depends only on what is upstream of the
geometry: the scene description (:mod:`glshade.scene`), the method registry and the GL
limits (a plain dataclass). The numpy setup (:mod:`glshade.geometry.setup`) and the upload
layout (:mod:`glshade.gpu.layout`) import it; it imports neither, so the imports point one
way: scene -> variant -> setup -> layout -> GPU.
"""

from __future__ import annotations

from dataclasses import dataclass

from glshade.errors import RenderError
from glshade.gpu.limits import GLLimits
from glshade.methods import registry
from glshade.methods.base import Method, own_defines
from glshade.scene.camera import Frame
from glshade.scene.lighting import LIGHT_TYPES
from glshade.scene.model import Light, Material, RenderSettings

#: Most lights a render takes (two culling bits each in one uint32).
MAX_LIGHTS = 16


def ordered_lights(lights: tuple[Light, ...]) -> tuple[Light, ...]:
    """Directional lights first, then point lights, then spot lights (the shader's
    order)."""
    return tuple(li for kind in LIGHT_TYPES for li in lights if li.type == kind)


@dataclass(frozen=True)
class Variant:
    """Which shader paths one draw compiles in; ``defines`` is the program cache key."""

    method: Method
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
    alpha_mask: bool = False  # glTF alphaMode MASK: discard below the cutoff (material.glsl)
    emissive: bool = False  # glTF emissiveFactor added to the intensity (material.glsl)
    alpha_blend: bool = False  # glTF alphaMode BLEND: alpha in the colour output
    # controls = "gpu": src_floats per triangle go up (the method's source_floats) and the
    # shader forms the tri_floats values from them, in the vertex stage or, when they do
    # not fit the varyings, per pixel
    gpu_controls: bool = False
    src_floats: int = 0
    #: the source reads the triangle's corners too (SRC_CORNERS: two more attributes over
    #: the position buffer, and three flat vec3 varyings per pixel)
    src_corners: bool = False
    per_pixel: bool = False
    n_spot: int = 0  # spot lights (after the point lights)
    n_shadow: int = 0  # lights with a shadow map (glshade/geometry/shadowing.py)
    shadow_views: int = 0  # their faces: 1 each, 6 a cube
    # the normal output of a method without a per-pixel normal: its vertex normals go up
    # per corner (in_normal) for the output alone (glshade/gpu/outputs.py)
    normal_output: bool = False
    # the method needs the texture coordinates (in_uv), uploaded without a base texture too
    uv: bool = False

    @property
    def texcoords(self) -> bool:
        """The mesh's texture coordinates go up per corner (``in_uv``): for the base-colour
        texture, or because the method needs them."""
        return self.base_texture or self.uv

    @property
    def vertex_normals(self) -> bool:
        """Per-corner vertex normals are uploaded (``in_normal``)."""
        return self.method.uses("normal") or self.normal_output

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
        pos = self.method.position
        eye = self.specular or self.method.uses("eye")  # V enters the lighting
        varies = self.n_point > 0 or self.n_spot > 0 or (eye and self.finite_viewer)
        # a spot light's cone factor is formed at the pixel also for a method that lights
        # from its own per-triangle values (walia-singh)
        spot = self.n_spot > 0 and not self.method.lighting
        return (
            self.method.uses("position")
            or (pos == "lighting" and varies)
            or spot
            or self.n_shadow > 0
        )

    @property
    def defines(self) -> dict[str, object]:
        impl = self.method
        d: dict[str, object] = {
            impl.select_define: True,
            "N_DIR": self.n_dir,
            "N_POINT": self.n_point,
        }
        if self.n_spot:  # absent, not 0, without spot lights: the same program as before
            d["N_SPOT"] = self.n_spot
        if self.n_shadow:  # absent without a shadow map: no shadow code at all
            d["N_SHADOW"] = self.n_shadow
            d["N_SHADOW_VIEWS"] = self.shadow_views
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
            "VIEW_VECTOR": impl.uses("eye"),  # to_eye(p) in every variant (the method's needs)
            "LIGHTING_MODEL": not impl.lighting_model.stock,
            "METHOD_DIFFUSE": "diffuse" in impl.replaces,
            "METHOD_SPECULAR": "specular" in impl.replaces,
            "MATERIAL_COLOR": self.vertex_color or self.base_texture,
            "VERTEX_COLOR": self.vertex_color,
            "BASE_TEXTURE": self.base_texture,
            "TEXCOORDS": self.uv,  # surface_uv() for the method (material.glsl has its own)
            "ALPHA_MASK": self.alpha_mask,
            "EMISSIVE": self.emissive,
            "ALPHA_BLEND": self.alpha_blend,
        }
        d.update({k: True for k, v in flags.items() if v})
        if self.tri_floats and not self.per_pixel:
            d["TRI_VEC4S"] = self.tri_vec4s
        if self.gpu_controls:
            d["GPU_CONTROLS"] = True
            d["SRC_VEC4S"] = self.src_vec4s
            if self.src_corners:
                d["SRC_CORNERS"] = True
            if self.per_pixel:
                d["SRC_PER_PIXEL"] = True
        if self.texture:
            d["TRI_TEX_WIDTH"] = self.texture_width
        model = dict(impl.lighting_model.defines)
        d.update(own_defines(impl, d, model, impl.defines(self), dict(self.draw_defines)))
        return d

    @property
    def effects(self) -> list[str]:
        """Human-readable list of what is compiled in (for ``--explain``)."""
        out = [
            f"method {self.method.name}",
            f"{self.n_dir} directional + {self.n_point} point light(s)"
            + (f" + {self.n_spot} spot light(s)" if self.n_spot else ""),
            "specular" if self.specular else "no specular (matte)",
            "perspective viewer (per-pixel/per-keypoint V)"
            if self.finite_viewer
            else "orthographic viewer (constant V)",
            "screen-space barycentrics" if self.screen else "perspective-correct barycentrics",
        ]
        if not self.method.lighting_model.stock:
            out.append(f"lighting model {self.method.lighting_model.name} (the method's own)")
        if self.n_shadow:
            out.append(f"shadow maps for {self.n_shadow} light(s), percentage-closer filtered")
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
            out.append("base-colour texture x Cm (the file's wrap and filter modes)")
        if self.alpha_mask:
            out.append("alpha mask (alphaMode MASK: discarded below the cutoff)")
        if self.emissive:
            out.append("emissive colour added to the intensity")
        if self.alpha_blend:
            out.append("alpha blending (alphaMode BLEND: drawn after the opaque meshes)")
        if self.texture and self.vertex_fetch:
            out.append(
                "per-triangle data in a texture, fetched per vertex (too many for the attributes)"
            )
        elif self.texture:
            out.append(
                "per-triangle data in a texture, fetched per pixel (too many for the varyings, "
                "or a large mesh)"
            )
        return out


#: GPU controls form their values per pixel (not at every vertex) from this many lights on
#: a mesh with more corners than this many times the image's pixels, besides where they
#: outgrow the varyings. From ``python benchmarks/gpu_controls.py --only corners`` on
#: llvmpipe (2 cores, no MSAA): a 1M-triangle sphere at 1024², at the corners 180 / per
#: pixel 213 ms with 1 light, 318 / 267 with 4; at 256² 135 / 146 and 261 / 137; a
#: 4k-triangle sphere at 1024²: 11 / 17 and 17 / 31; the bunny at 256²: 1.7 / 2.1, 2.6 / 2.7.
PER_PIXEL_RULE = (2, 1.0)

#: The per-triangle data are fetched per pixel at ``gl_PrimitiveID`` (the texture path)
#: rather than passed as flat varyings from this many per-triangle vec4s in one draw
#: (triangles x (data vec4s + the flags)), and :data:`PIXEL_FETCH_PER_SAMPLE` of them per
#: sample of the image (pixels x MSAA samples): llvmpipe keeps every triangle's inputs
#: until it rasterizes them, so past a few million vec4s the varyings cost more than a
#: fetch in every fragment, unless the fragments are as many. From ``python
#: benchmarks/draw_layout.py --part glshade`` (llvmpipe, 2 cores, loaded; fetched / flat
#: frame time): a 0.49M-triangle sphere at 256², 0.59 walia-singh (4 vec4s, 1.96M in all)
#: and 0.43 lee-jen (5, 2.45M); a 1M sphere 0.40-0.83 at 256² (MSAA 0 and 4) and 0.56-0.58
#: at 1024², but 1.03-1.36 at 1024² MSAA 4; the 235k-triangle bunny 1.07-1.37 (lee-jen
#: 1.18M), where the attributes stay.
PIXEL_FETCH_VEC4S = 1_500_000
PIXEL_FETCH_PER_SAMPLE = 2


#: ``controls = "auto"`` forms the control values on the GPU for a mesh of at least this
#: many triangles, or with at least this many lights, or for an image of at most this many
#: pixels, where the method can, the source fits the context and the values are formed at
#: the corners (not per pixel); numpy otherwise.
#: From ``python benchmarks/setup_speed.py --controls`` on llvmpipe (2 cores, loaded; MSAA
#: 4; GPU time over numpy's for the first image / a camera move with its draw): a
#: 62.5k-triangle sphere at 1024² 0.75 / 0.75 with 1 light, 0.85 / 0.89 with 4; 1M
#: triangles 0.93 / 0.72 with 1 light, but 0.80 / 1.54 with 4 (formed per pixel); a
#: 4k-triangle sphere at 1024² 1.15 / 1.23 with 1 light, 0.86 / 1.02 with 4, at 256²
#: 0.90 / 0.89 and 0.90 / 0.73. The batch's views of the 3.7k-triangle bunny at 256² (MSAA
#: 4, colour and depth; ``benchmarks/dataset_job.py --split --meshes small --views 60
#: --extra "--controls cpu"``, then ``auto``, quiet): the camera move 1.16 ms against
#: numpy's 2.48, the draw 9.98 / 9.68 ms, a view 19.67 / 21.21 ms.
AUTO_GPU_RULE = (50_000, 4, 256 * 256)


def auto_gpu(triangles: int, n_lights: int, pixels: int | None = None) -> bool:
    """Whether ``controls = "auto"`` asks for GPU control values (:data:`AUTO_GPU_RULE`;
    ``pixels``, the image's, None for a size not known)."""
    many, lights, small = AUTO_GPU_RULE
    return triangles >= many or n_lights >= lights or (pixels is not None and pixels <= small)


def choose_variant(
    settings: RenderSettings,
    lights: tuple[Light, ...],
    material: Material,
    frame: Frame,
    limits: GLLimits | None = None,
    draw_defines: dict | None = None,
    unnormalized: bool = False,
    overrides: dict | None = None,
    *,
    surface: tuple[bool, ...] = (False, False, False),
    triangles: int = 0,
    method: Method | None = None,
    uvs: bool = False,
) -> Variant:
    """The variant one mesh's draw needs, given the context's limits (None: Mesa
    llvmpipe's, :class:`~glshade.gpu.limits.GLLimits`).

    ``draw_defines`` are the method's per-mesh defines (:meth:`Method.draw_defines`).
    ``method`` is the method object of ``settings.method`` (looked up when None).
    ``triangles`` (the mesh's count) lets GPU controls form their values per pixel rather
    than at every vertex where that is less work (:data:`PER_PIXEL_RULE`), and a large
    mesh's per-triangle data be fetched per pixel (:data:`PIXEL_FETCH_VEC4S`, given the
    image's size and samples). ``uvs``: the mesh has texture coordinates (a method that
    needs them refuses a mesh without).
    ``overrides`` forces fields (``specular``, ``highlight_cull``, ``diffuse_cull``,
    ``lut``, ``screen``, ``finite_viewer``, ``texture``, ``vertex_fetch``, and with GPU
    controls ``per_pixel``) before the per-triangle size and
    the attribute-or-texture choice are derived from them.
    """
    if len(lights) > MAX_LIGHTS:
        raise RenderError(f"{len(lights)} lights given; glshade takes at most {MAX_LIGHTS}")
    limits = GLLimits() if limits is None else limits
    impl = method if method is not None else registry.get_method(settings.method, "render.method")
    culls = impl.culling
    uv = impl.uses("uv")
    if uv and not uvs:
        raise RenderError(
            f"method {impl.name!r} needs texture coordinates (needs 'uv'); this mesh has none"
        )
    uv_only = uv and not surface[1]  # the coordinates without a base-colour texture
    specular = material.has_specular and bool(lights)
    f = {
        "specular": specular,
        "finite_viewer": not frame.camera.orthographic,
        "screen": settings.barycentrics == "screen",
        # a method that replaces the specular term (or the whole model) has no x^n to tabulate
        "lut": settings.specular_lut
        and "specular" not in impl.replaces
        and impl.lighting_model.stock,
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
    n_spot = sum(li.type == "spot" for li in lights)
    n_point = len(lights) - n_dir - n_spot
    floats = impl.tri_floats(len(lights), f["specular"])
    uses_flags = f["highlight_cull"] or f["diffuse_cull"]
    auto = settings.controls == "auto"
    wanted = settings.controls == "gpu" or (
        auto and auto_gpu(triangles, len(lights), settings.size[0] * settings.size[1])
    )
    gpu = wanted and impl.gpu_controls and bool(floats)
    src, corners = 0, False
    if gpu:
        fields = {"n_dir": n_dir, "n_point": n_point, "n_spot": n_spot, **f}
        src, corners = impl.source_floats(fields), impl.source_corners(fields)
    # attributes: position, barycentrics, optional normal/flags, then per-triangle vec4s
    fixed = 2 + (impl.uses("normal") or normal_output) + uses_flags + sum(surface[:2]) + uv_only
    vec4s = -(-floats // 4)
    # fragment inputs, a vec4 slot each: barycentrics, position, flags, per-triangle data,
    # and the vertex colour and texture coordinates when present
    fragment = 4 * (3 + vec4s + sum(surface[:2]) + uv_only)
    top_varyings = limits.max_fragment_input_components
    fits_varyings = fragment <= top_varyings
    per_pixel = False
    given = texture, vertex_fetch
    if gpu:  # the source data are attributes; their values flat if they fit, else per pixel
        texture, vertex_fetch = False, False
        w, h = settings.size
        # more corners than pixels and more than one light: fewer evaluations per pixel
        fewer = len(lights) >= PER_PIXEL_RULE[0] and 3 * triangles > PER_PIXEL_RULE[1] * w * h
        per_pixel = not fits_varyings or fewer
        if force_per_pixel is not None:
            per_pixel = bool(force_per_pixel)
        src_vec4s = -(-src // 4)
        # the corners: two attributes (the next two positions), three flat vec3 per pixel
        unfit = fixed - uses_flags + src_vec4s + 2 * corners > limits.max_vertex_attribs or (
            per_pixel and 4 * (3 + src_vec4s + 3 * corners + sum(surface[:2])) > top_varyings
        )
        if auto and (unfit or per_pixel):  # "auto": numpy where the source does not fit,
            gpu, src, corners, per_pixel = False, 0, False, False  # and values per pixel
            texture, vertex_fetch = given
        elif unfit:
            raise RenderError(
                f"controls = gpu: {src} floats a triangle do not fit this context's vertex "
                "attributes and varyings; use controls = cpu"
            )
    if texture is None:
        texture = bool(floats) and fixed + vec4s > limits.max_vertex_attribs
        w, h = settings.size
        volume = triangles * (vec4s + uses_flags)
        samples = w * h * max(1, settings.samples)
        large = volume >= max(PIXEL_FETCH_VEC4S, PIXEL_FETCH_PER_SAMPLE * samples)
        if floats and large and vertex_fetch is None:
            texture, vertex_fetch = True, False  # a large mesh: fetched per pixel
    if vertex_fetch is None:  # from the texture once per vertex, then flat like attributes
        vertex_fetch = fits_varyings
    return Variant(
        method=impl,
        n_dir=n_dir,
        n_point=n_point,
        n_spot=n_spot,
        tri_floats=floats,
        texture=bool(texture) and bool(floats),
        vertex_fetch=bool(vertex_fetch),
        # rows of the per-triangle texture: no wider than the GL allows a texture to be
        texture_width=min(Variant.texture_width, limits.max_texture_size),
        draw_defines=tuple(sorted((draw_defines or {}).items())),
        unnormalized=unnormalized,
        vertex_color=surface[0],
        base_texture=surface[1],
        alpha_mask=len(surface) > 2 and surface[2],
        emissive=len(surface) > 3 and surface[3],
        alpha_blend=len(surface) > 4 and surface[4],
        gpu_controls=gpu,
        src_floats=src,
        src_corners=corners,
        per_pixel=per_pixel,
        normal_output=normal_output,
        uv=uv,
        **f,
    )
