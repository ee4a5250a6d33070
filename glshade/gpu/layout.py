"""The GL upload layout: how one draw's arrays are laid out for the GPU (numpy only).

:class:`Staging` holds the per-triangle upload arrays that the numpy setup writes into
(one record per triangle read at the provoking vertex, or RGBA32F texels where the
attributes are too few) and knows their strides; :func:`corner_records` packs the
per-corner positions and normals. Nothing here talks to OpenGL: :mod:`glshade.gpu.renderer`
turns these arrays into buffers, textures and vertex arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from glshade.geometry import parallel
from glshade.methods.variant import Variant

#: Where an upload array goes: ``alloc(name, shape)`` -> an uninitialized float32 array of
#: that shape to form it in (in the GL buffer itself: :mod:`glshade.gpu.mapping`), or None
#: for a host array of its own. Names: ``"records"`` (:class:`Staging`), ``"corners"``
#: (:func:`corner_records`).
Alloc = Callable[[str, tuple[int, ...]], "np.ndarray | None"]


@dataclass(eq=False)
class Staging:
    """A draw's per-triangle upload arrays, written by
    :func:`glshade.geometry.setup.shading` in place and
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
    def of(cls, variant: Variant, m: int, alloc: Alloc | None = None) -> Staging:
        """The upload arrays of ``m`` triangles of ``variant``, zeros. With ``alloc`` the
        records may go where it says (:data:`Alloc`): then only the words past the floats
        and the spare record are zeroed, the floats being the setup's to write."""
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
        given = None if alloc is None else alloc("records", (m + 1, record))
        if given is None:
            st.records = np.zeros((m + 1, record), dtype=np.float32)
        else:
            given[:m, floats:] = 0.0
            given[m] = 0.0
            st.records = given
        return st

    @property
    def views(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(tri (m, floats) float32, flags (m,) uint32) views for
        :func:`glshade.geometry.setup.shading`."""
        m, k = self.m, self.floats
        tri: np.ndarray | None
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
        """Bytes from one vertex's record to the next (the attribute path only)."""
        assert self.records is not None, "the texture path has no vertex records"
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


def spare_corner_bytes(variant: Variant, floats: int) -> int:
    """Bytes of zero records after the per-corner records of ``floats`` float32 each: two
    where the source reads the triangle's corners (:attr:`Interface.src_corners`: the
    last vertices read the two records after their own), else none."""
    return 2 * floats * 4 if variant.src_corners else 0


def corner_records(variant: Variant, geom, alloc: Alloc | None = None) -> tuple[np.ndarray, list]:
    """(m, 3, k) float32 per-corner records of ``geom`` (a
    :class:`glshade.geometry.setup.Geometry`) — the position, and the vertex normal for
    methods that take it — and their attribute parts [(name, format, bytes)], formed where
    ``alloc`` says (:data:`Alloc`). The barycentric corner is not uploaded: the vertex
    shader takes it from ``gl_VertexID % 3``."""
    with_normal = variant.vertex_normals
    shape = (geom.count, 3, 6 if with_normal else 3)
    given = None if alloc is None else alloc("corners", shape)
    gv = np.empty(shape, dtype=np.float32) if given is None else given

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


# -- the GLSL side of the layout -----------------------------------------------------------
#: How the per-triangle data reach the shader, one name per way (see :class:`Interface`).
PASSINGS = ("none", "attributes", "texture-vertex", "texture-pixel", "gpu-vertex", "gpu-pixel")
#: The include under which a program reads its generated interface.
INTERFACE_INCLUDE = "interface.glsl"


@dataclass(frozen=True)
class Interface:
    """The GLSL interface of one program variant, written from its defines.

    The one place that knows how data reach the shader: the framework's attributes,
    varyings, uniforms and render targets, and the per-triangle data in the one way the
    variant passes them (:attr:`passing`):

    ``attributes``
        ``in_tri`` (and ``in_flags``) from the :class:`Staging` records at the provoking
        vertex, copied to flat varyings ``v_tri`` / ``v_flags``;
    ``texture-vertex``
        texels of ``u_tri`` (and ``u_flags``) fetched once per vertex at ``gl_VertexID / 3``
        and passed flat like attributes (too many for the attributes, few enough for the
        varyings);
    ``texture-pixel``
        fetched per pixel at ``gl_PrimitiveID`` (too many for the varyings as well);
    ``gpu-vertex``
        ``controls = "gpu"``: the source data ``in_src`` (read with ``src_float``) from which
        the method's ``method_triangle()`` writes ``v_tri`` / ``v_flags`` per vertex;
    ``gpu-pixel``
        the source passed flat as ``v_src`` and the values formed per pixel;

    and, with :attr:`src_corners`, the triangle's corners as ``src_corner(j)``: the
    provoking vertex's ``in_position`` and ``in_corner1``, ``in_corner2``, the next two
    records of the same position buffer (:meth:`VertexArray <glshade.gpu.vertex_array.VertexArray>`
    binds them there), passed flat as ``v_corner`` where the source is read per pixel;
    ``none``
        nothing per triangle.

    Whatever the way, the fragment stage reads the values with ``tri_vec4(k)``,
    ``tri_float(k)``, ``tri_vec3(k)`` and the flags with ``tri_flags()``. The text is
    included into ``shaders/shade.glsl`` as ``interface.glsl`` (:meth:`glsl`); it has no
    ``#if`` of its own: Python has decided every path.
    """

    n_dir: int = 0
    n_point: int = 0
    n_spot: int = 0
    passing: str = "none"
    tri_vec4s: int = 0
    src_vec4s: int = 0
    #: the source reads the triangle's corners, ``src_corner(j)`` (SRC_CORNERS)
    src_corners: bool = False
    #: per-triangle culling flags reach the fragment stage (computed or uploaded)
    flags: bool = False
    #: the variant culls at all (the --explain pass reads the flags a way or another)
    culls: bool = False
    texture_width: int = 4096
    vertex_normal: bool = False
    position: bool = False  # the interpolated position reaches the fragment stage
    screen: bool = False  # screen-space barycentrics
    light_uniforms: bool = False  # the shader forms L (and H) from the light uniforms
    specular: bool = False
    finite_viewer: bool = False
    #: the method needs the eye in every variant (its needs, or a lighting model of its own)
    view_vector: bool = False
    #: the texture coordinates are declared here (in_uv, v_uv): the method needs them and no
    #: base-colour texture declares them (shaders/material.glsl)
    uv: bool = False
    output_flags: bool = False  # the --explain pass: flags instead of colour
    #: extra render targets (name, attachment location): depth, normal, id, triangle
    outputs: tuple[tuple[str, int], ...] = ()
    method_normal: bool = False  # the method defines method_normal
    smooth_normal: bool = False  # the normal output interpolates the vertex normals

    @classmethod
    def of(cls, defines: dict) -> Interface:
        """The interface of a variant's ``defines`` (:attr:`Variant.defines` plus the
        output defines of :mod:`glshade.gpu.outputs`)."""
        d = defines
        culls = bool(d.get("HIGHLIGHT_CULL") or d.get("DIFFUSE_CULL"))
        gpu = bool(d.get("GPU_CONTROLS") and d.get("SRC_VEC4S"))
        per_pixel = gpu and bool(d.get("SRC_PER_PIXEL"))
        tri = int(d.get("TRI_VEC4S", 0) or 0)
        texture = bool(d.get("TRI_TEXTURE"))
        if gpu:
            passing = "gpu-pixel" if per_pixel else "gpu-vertex"
        elif texture:
            passing = "texture-vertex" if d.get("TRI_VERTEX_FETCH") else "texture-pixel"
        else:
            passing = "attributes" if (tri or culls) else "none"
        outputs = tuple(
            (name, int(d[key]))
            for name, key in (
                ("depth", "OUT_DEPTH"),
                ("distance", "OUT_DISTANCE"),
                ("normal", "OUT_NORMAL"),
                ("id", "OUT_ID"),
                ("triangle", "OUT_TRIANGLE"),
            )
            if d.get(key) is not None and d.get(key) is not False
        )
        return cls(
            n_dir=int(d.get("N_DIR", 0)),
            n_point=int(d.get("N_POINT", 0)),
            n_spot=int(d.get("N_SPOT", 0)),
            passing=passing,
            tri_vec4s=tri,
            src_vec4s=int(d.get("SRC_VEC4S", 0) or 0) if gpu else 0,
            src_corners=gpu and bool(d.get("SRC_CORNERS")),
            flags=culls and not per_pixel,
            culls=culls,
            texture_width=int(d.get("TRI_TEX_WIDTH", 4096)),
            vertex_normal=bool(d.get("VERTEX_NORMAL")),
            position=bool(d.get("NEEDS_POSITION")),
            screen=bool(d.get("SCREEN_BARY")),
            light_uniforms=bool(d.get("SHADE_NORMAL") or gpu),
            specular=bool(d.get("SPECULAR")),
            finite_viewer=bool(d.get("FINITE_VIEWER")),
            view_vector=bool(d.get("VIEW_VECTOR")),
            uv=bool(d.get("TEXCOORDS")) and not d.get("BASE_TEXTURE"),
            output_flags=bool(d.get("OUTPUT_FLAGS")),
            outputs=() if d.get("OUTPUT_FLAGS") else outputs,
            method_normal=bool(d.get("METHOD_NORMAL_FN")),
            smooth_normal=bool(d.get("OUT_VERTEX_NORMAL")) and not d.get("OUTPUT_FLAGS"),
        )

    @property
    def eye(self) -> bool:
        """``to_eye(p)`` and its uniform (``u_eye`` or ``u_view_dir``) are declared: for a
        specular term lit with the shared model, or where the method needs the eye."""
        return (self.light_uniforms and self.specular) or self.view_vector

    @property
    def n_lights(self) -> int:
        return self.n_dir + self.n_point + self.n_spot

    @property
    def out_position(self) -> bool:
        """The position also goes to the depth and face-normal outputs."""
        names = dict(self.outputs)
        face_normal = "normal" in names and not (self.method_normal or self.smooth_normal)
        return "depth" in names or "distance" in names or face_normal

    # -- the text ------------------------------------------------------------------------
    def glsl(self, stage: str) -> str:
        """The interface text of ``stage`` (``"VERTEX_SHADER"`` or ``"FRAGMENT_SHADER"``)."""
        vertex = stage == "VERTEX_SHADER"
        parts = [
            "// generated by glshade/gpu/layout.py (Interface) for this variant: "
            f"per-triangle data by {self.passing}",
            *self._defines(vertex),
            *self._framework(vertex),
            *self._lights(),
            *(self._vertex_data() if vertex else self._fragment_data()),
        ]
        return "\n".join(parts) + "\n"

    def _defines(self, vertex: bool) -> list[str]:
        """Derived defines the shared files and the methods test (decided here)."""
        out = [f"#define VARYING {'out' if vertex else 'in'}"]
        out += ["#define SCREEN_W(w) (w)"] if self.screen else ["#define SCREEN_W(w) 1.0"]
        if self.flags:
            out.append("#define USE_FLAGS")
        if self.eye:
            out.append("#define NEEDS_EYE")
        if self.out_position:
            out.append("#define OUT_POSITION")
        if self.smooth_normal:
            out.append("#define OUT_SMOOTH_NORMAL")
        if not self.tri_vec4s:
            out.append("#define TRI_VEC4S 0")
        return out

    def _framework(self, vertex: bool) -> list[str]:
        """Positions, barycentrics, normals and the render targets."""
        bary = "vec4" if self.screen else "vec3"
        out = []
        if self.out_position:  # centroid: never extrapolated past the triangle with MSAA
            out.append(f"centroid {'out' if vertex else 'in'} vec3 v_out_position;  // p * W")
        if self.smooth_normal:  # the vertex normal * W, for the normal output
            out.append(f"smooth {'out' if vertex else 'in'} vec3 v_out_normal;")
        if self.uv:  # the method's texture coordinates (uv * W; surface_uv() divides)
            out += ["in vec2 in_uv;"] if vertex else []
            out.append(f"smooth {'out' if vertex else 'in'} vec2 v_uv;")
        if vertex:
            out += ["uniform mat4 u_mvp;", "in vec3 in_position;"]
            out.append(f"smooth out {bary} v_bary;  // b * W and (screen) W = clip w")
            if self.vertex_normal:
                out.append("in vec3 in_normal;")
            if self.position:
                out.append("smooth out vec3 v_position;")
            return out
        out.append(f"smooth in {bary} v_bary;")
        if self.position:
            out.append("smooth in vec3 v_position;")
        if self.output_flags:
            out.append("out uvec2 f_flags;  // (culling flags, 1) per pixel, for --explain")
            return out
        out.append("layout(location = 0) out vec4 f_color;")
        for name, loc in self.outputs:
            out += _OUTPUTS[name].format(loc=loc).splitlines()
        if {"depth", "distance"} & set(dict(self.outputs)):
            out += _EYE_UNIFORMS.splitlines()
        return out

    def _lights(self) -> list[str]:
        """The light uniforms (directional first, then point, then spot) and the eye."""
        out = []
        if self.n_lights:
            out.append(f"uniform vec3 u_light_radiance[{self.n_lights}];")
        if self.n_spot:  # every method forms the spot factor (lighting.glsl: light_factor)
            n = self.n_spot
            out += [
                f"uniform vec3 u_spot_pos[{n}];  // the shader's frame",
                f"uniform vec3 u_spot_axis[{n}];  // unit, where the light travels",
                f"uniform vec2 u_spot_cone[{n}];  // KHR_lights_punctual's scale, offset",
                f"uniform vec3 u_spot_falloff[{n}];  // 1/range (0: none), 1/d^2 on, 1/scale^2",
            ]
        if self.light_uniforms:
            if self.n_dir:
                out.append(f"uniform vec3 u_light_dir[{self.n_dir}];  // unit, towards the light")
            if self.n_point:
                out.append(f"uniform vec3 u_light_pos[{self.n_point}];  // the shader's frame")
        if self.eye and self.finite_viewer:
            out.append("uniform vec3 u_eye;  // the shader's frame")
        elif self.eye:
            out.append("uniform vec3 u_view_dir;  // unit, towards the eye")
        return out

    def _vertex_data(self) -> list[str]:
        """Vertex stage: the per-triangle inputs and ``tri_pass()``, which hands them on."""
        n, s, way = self.tri_vec4s, self.src_vec4s, self.passing
        out: list[str] = []
        body: list[str] = []
        if way in ("gpu-vertex", "gpu-pixel"):
            out.append(f"in vec4 in_src[{s}];  // the provoking vertex's: this triangle's source")
            out += _SRC_ACCESSORS.format(array="in_src").splitlines()
        if self.src_corners:  # the provoking vertex's next two positions: its triangle's
            out += ["in vec3 in_corner1;", "in vec3 in_corner2;", *_CORNERS_VERTEX.splitlines()]
        elif way == "attributes":
            if n:
                out.append(f"in vec4 in_tri[{n}];")
            if self.flags:
                out.append("in uint in_flags;")
        elif way == "texture-vertex":
            out.append("uniform int u_tri_base;")
            if n:
                out.append("uniform sampler2D u_tri;")
            if self.flags:
                out.append("uniform usampler2D u_flags;")
        if way in ("attributes", "texture-vertex", "gpu-vertex"):
            if n:
                out.append(f"flat out vec4 v_tri[{n}];")
            if self.flags:
                out.append("flat out uint v_flags;")
        if way == "gpu-pixel":
            out.append(f"flat out vec4 v_src[{s}];")
            body.append(f"    for (int k = 0; k < {s}; ++k) v_src[k] = in_src[k];")
            if self.src_corners:
                out.append("flat out vec3 v_corner[3];")
                body.append("    for (int j = 0; j < 3; ++j) v_corner[j] = src_corner(j);")
        elif way == "gpu-vertex":
            out.append("void method_triangle();  // the method's: writes v_tri and v_flags")
            body.append("    method_triangle();  // every vertex; the provoking one counts")
        elif way == "texture-vertex":
            # a draw split to fit the texture height starts at triangle u_tri_base of the
            # mesh, and its texture at that triangle
            w = self.texture_width
            body.append("    int tri = gl_VertexID / 3 - u_tri_base;")
            if n:
                body.append(
                    f"    for (int k = 0; k < {n}; ++k) v_tri[k] = texelFetch(u_tri, "
                    f"ivec2((tri * {n} + k) % {w}, (tri * {n} + k) / {w}), 0);"
                )
            if self.flags:
                body.append(
                    f"    v_flags = texelFetch(u_flags, ivec2((tri) % {w}, (tri) / {w}), 0).r;"
                )
        elif way == "attributes":
            if n:
                body.append(f"    for (int k = 0; k < {n}; ++k) v_tri[k] = in_tri[k];")
            if self.flags:
                body.append("    v_flags = in_flags;")
        if self.uv:  # called after gl_Position is set: W as main's
            body.append("    v_uv = in_uv * SCREEN_W(gl_Position.w);")
        out.append("// hands this triangle's data on to the fragment stage (called by main)")
        out += ["void tri_pass() {", *body, "}"]
        return out

    def _fragment_data(self) -> list[str]:
        """Fragment stage: the accessors ``tri_vec4/tri_float/tri_vec3``, ``tri_flags``,
        ``src_float/src_vec3`` (GPU controls per pixel) and ``pixel_flags`` (--explain)."""
        n, s, way, w = self.tri_vec4s, self.src_vec4s, self.passing, self.texture_width
        out: list[str] = []
        if n and way == "texture-pixel":
            out += [
                "uniform sampler2D u_tri;",
                "vec4 tri_vec4(int k) {",
                f"    int i = gl_PrimitiveID * {n} + k;",
                f"    return texelFetch(u_tri, ivec2(i % {w}, i / {w}), 0);",
                "}",
            ]
        elif n:
            out += [f"flat in vec4 v_tri[{n}];", "vec4 tri_vec4(int k) { return v_tri[k]; }"]
        if n:
            out += [
                "float tri_float(int k) { return tri_vec4(k >> 2)[k & 3]; }",
                "vec3 tri_vec3(int k) { return vec3(tri_float(k), tri_float(k + 1), "
                "tri_float(k + 2)); }",
            ]
        if way == "gpu-pixel":
            out.append(f"flat in vec4 v_src[{s}];")
            out += _SRC_ACCESSORS.format(array="v_src").splitlines()
            if self.src_corners:
                out += [
                    "flat in vec3 v_corner[3];",
                    "vec3 src_corner(int j) { return v_corner[j]; }",
                ]
        if self.flags and way == "texture-pixel":
            out += [
                "uniform usampler2D u_flags;",
                "uint tri_flags() {",
                "    int i = gl_PrimitiveID;",
                f"    return texelFetch(u_flags, ivec2(i % {w}, i / {w}), 0).r;",
                "}",
            ]
        elif self.flags:
            out += ["flat in uint v_flags;", "uint tri_flags() { return v_flags; }"]
        if self.output_flags:  # the flags of this pixel's triangle, for --explain
            if self.flags:
                out.append("uint pixel_flags() { return tri_flags(); }")
            elif self.culls and way == "gpu-pixel":
                out += [
                    "uint method_flags();  // the method's: formed per pixel",
                    "uint pixel_flags() { return method_flags(); }",
                ]
            else:
                out.append("uint pixel_flags() { return 0u; }")
        return out


_SRC_ACCESSORS = """float src_float(int k) {{ return {array}[k >> 2][k & 3]; }}
vec3 src_vec3(int k) {{ return vec3(src_float(k), src_float(k + 1), src_float(k + 2)); }}"""

#: the vertex stage's corners of its triangle (the provoking vertex's are the triangle's)
_CORNERS_VERTEX = """vec3 src_corner(int j) {
    return j == 0 ? in_position : (j == 1 ? in_corner1 : in_corner2);
}"""

#: the uniforms of the depth and distance outputs
_EYE_UNIFORMS = """uniform vec3 u_out_eye;      // the shader's frame: (p - offset) / scale
uniform vec3 u_out_forward;  // unit view direction
uniform float u_out_scale;   // back to world units"""

#: the declarations of each extra render target (glshade/gpu/outputs.py names them)
_OUTPUTS = {
    "depth": "layout(location = {loc}) out uint f_depth;  // floatBitsToUint(z-depth)",
    "distance": "layout(location = {loc}) out uint f_distance;  // floatBitsToUint(ray length)",
    "normal": """layout(location = {loc}) out vec4 f_normal;
uniform mat3 u_out_normal_matrix;  // identity (world) or the view rotation (camera)""",
    "id": """layout(location = {loc}) out uint f_id;
uniform uint u_out_id;  // mesh index + 1""",
    "triangle": """layout(location = {loc}) out uint f_triangle;
uniform int u_out_tri_base;  // the first triangle of this draw call (a chunked draw)""",
}
