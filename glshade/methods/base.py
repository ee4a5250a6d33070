"""What a shading method is: one object that says what it needs and provides.

A method is an instance of :class:`Method` (usually of a subclass, one module per method,
with its GLSL file beside it). It declares, in one place:

- its ``name`` (the spelling of ``method = "..."``, ``--method``, ``--methods a,b``) and a
  one-line ``description``;
- what the vertex stage must bring: per-corner vertex normals (``vertex_normal``), the six
  keypoint normals of the setup (``keypoints``), the interpolated surface position
  (``position``);
- whether it lights through the shared model's ``shade_normal`` (``lighting``), which of
  its terms it replaces (``replaces``: ``"specular"`` and/or ``"diffuse"``), whether its
  per-triangle data depend on the lights (``relights``) and whether it uses the
  per-triangle culling flags (``culling``);
- its per-triangle data: :meth:`tri_floats` and the numpy that fills them
  (:meth:`setup`);
- its GLSL (:meth:`glsl_source`) and defines (:meth:`defines`, :meth:`draw_defines`,
  :meth:`uniforms`);
- optionally its float64 numpy evaluation (:meth:`evaluate`) for the oracle
  (:mod:`glshade.cpu`).

The GLSL contract (docs/methods.md has the details): the method's file is included once
into ``shaders/shade.glsl`` for each stage, after the shared lighting model and the
per-triangle accessors, and defines

- vertex stage: ``void method_vertex(vec3 position, float W)`` (write the method's own
  varyings, each multiplied by ``W``; ``VARYING`` is ``out`` here and ``in`` in the
  fragment stage, so one declaration serves both);
- fragment stage: ``vec3 method_shade(vec3 b, vec3 p, float inv_w)`` — the linear RGB of
  the pixel from its barycentrics ``b``, position ``p`` (only meaningful where the
  method asked for it) and ``inv_w`` (multiply the method's varyings by it); and, when
  :attr:`Method.normal` is true, ``vec3 method_normal(vec3 b, vec3 p, float inv_w)``,
  its unit shading normal (for normal outputs).

Nothing here imports GL or the rest of glshade: the registry and the scene model can
depend on this module without a cycle. That is why :class:`SetupArgs` types what it holds
with protocols (:class:`VariantView`, :class:`GeometryView`, :class:`LightView`,
:class:`MaterialView`, :class:`FrameView`) rather than with the classes glshade passes
(see :class:`SetupArgs`).
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from importlib import resources
from typing import TYPE_CHECKING, Protocol

import numpy as np

from glshade.errors import RenderError
from glshade.methods.lighting import BLINN_PHONG, LightingModel

if TYPE_CHECKING:  # numpy-only modules that import nothing of glshade's methods or scene
    from glshade.geometry.normals import CornerRows

POSITIONS = ("never", "lighting", "always")
TERMS = ("diffuse", "specular")
#: what a method may declare it needs (:attr:`Method.needs`); each reaches its GLSL in every
#: variant: ``to_eye(p)`` (the eye uniforms), the interpolated position ``p`` (always, not
#: only where the lighting varies), the vertex normal ``in_normal``, the mesh's texture
#: coordinates (``in_uv``, ``surface_uv()``; a mesh without them is refused)
NEEDS = ("eye", "position", "normal", "uv")
#: defines the generated interface derives from the variant (glshade/gpu/layout.py) and the
#: lighting-model switch: a method's own defines may not set them, and the hint says what to
#: declare instead
DERIVED_DEFINES = {
    "NEEDS_EYE": "declare needs = frozenset({'eye'}) instead",
    "LIGHTING_MODEL": "declare lighting_model = LightingModel(...) instead",
    "VARYING": "",
    "SCREEN_W": "",
    "USE_FLAGS": "",
    "OUT_POSITION": "",
    "OUT_SMOOTH_NORMAL": "",
}
#: the select define of every method that is not built in (``PLUGIN_<NAME>``)
PLUGIN_PREFIX = "PLUGIN_"
#: the flag attributes a method declares, each a bool
FLAGS = (
    "vertex_normal",
    "keypoints",
    "lighting",
    "relights",
    "eye_dependent",
    "culling",
    "normal",
    "gpu_controls",
)


@dataclass
class Shading:
    """What one draw uploads besides the per-corner geometry.

    Attributes
    ----------
    tri : (m, tri_floats) float64 or float32, or None
        Per-triangle data (often a float32 view into the upload arrays it was written to).
    flags : (m,) uint32 or None
        Per-triangle culling flags (two bits a light: diffuse, highlight).
    stats : dict
        Shares of triangles culled, per light (``diffuse_culled``, ``highlight_culled``).
    """

    tri: np.ndarray | None
    flags: np.ndarray | None
    stats: dict = field(default_factory=dict)


# -- what a setup reads ---------------------------------------------------------------------
# Protocols, not the classes themselves: Variant (glshade.methods.variant) and Geometry
# (glshade.geometry.setup) are built on Method, and Light, Material and Frame live in the
# scene model, which imports the registry, which imports this module; importing any of
# them here, even for type checking only, would close an import cycle. Each protocol names
# what the methods read; the classes glshade passes satisfy them, as any stand-in a plugin's
# tests build may.


class VariantView(Protocol):
    """What a setup reads of its :class:`glshade.methods.variant.Variant`."""

    @property
    def method(self) -> Method: ...
    @property
    def n_dir(self) -> int: ...
    @property
    def n_point(self) -> int: ...
    @property
    def specular(self) -> bool: ...
    @property
    def finite_viewer(self) -> bool: ...
    @property
    def highlight_cull(self) -> bool: ...
    @property
    def diffuse_cull(self) -> bool: ...
    @property
    def tri_floats(self) -> int: ...
    @property
    def gpu_controls(self) -> bool: ...
    @property
    def src_floats(self) -> int: ...
    @property
    def unnormalized(self) -> bool: ...
    @property
    def uses_flags(self) -> bool: ...


class GeometryView(Protocol):
    """What a setup reads of its :class:`glshade.geometry.setup.Geometry` (shapes there)."""

    @property
    def corners(self) -> CornerRows: ...
    @property
    def face(self) -> np.ndarray: ...
    @property
    def count(self) -> int: ...
    @property
    def normals(self) -> np.ndarray: ...
    @property
    def triangles(self) -> np.ndarray: ...
    @property
    def keypoints(self) -> np.ndarray | None: ...
    def keypoint_block(self, sl: slice) -> np.ndarray: ...


class LightView(Protocol):
    """What a setup reads of a :class:`glshade.Light` (hashable: the highlight-culling
    bound is cached per light and material)."""

    def __hash__(self) -> int: ...

    @property
    def type(self) -> str: ...
    @property
    def direction(self) -> tuple[float, float, float]: ...
    @property
    def position(self) -> tuple[float, float, float]: ...
    @property
    def color(self) -> tuple[float, float, float]: ...
    @property
    def intensity(self) -> float: ...
    @property
    def radiance(self) -> np.ndarray: ...
    @property
    def to_light(self) -> np.ndarray: ...


class MaterialView(Protocol):
    """What a setup reads of a :class:`glshade.Material` (hashable, as :class:`LightView`)."""

    def __hash__(self) -> int: ...

    @property
    def color(self) -> tuple[float, float, float]: ...
    @property
    def ambient(self) -> float: ...
    @property
    def diffuse(self) -> float: ...
    @property
    def specular(self) -> float: ...
    @property
    def shininess(self) -> float: ...
    @property
    def specular_color(self) -> tuple[float, float, float]: ...


class CameraView(Protocol):
    """What a setup reads of a :class:`glshade.Camera`."""

    @property
    def orthographic(self) -> bool: ...


class FrameView(Protocol):
    """What a setup reads of a :class:`glshade.scene.camera.Frame`."""

    @property
    def camera(self) -> CameraView: ...
    @property
    def eye(self) -> np.ndarray: ...
    @property
    def forward(self) -> np.ndarray: ...
    @property
    def centre(self) -> np.ndarray: ...
    @property
    def scale(self) -> float: ...


@dataclass
class SetupArgs:
    """Everything :meth:`Method.setup` may read for one draw (numpy, float64 in).

    :func:`glshade.geometry.setup.shading` fills it with glshade's own classes (named
    below); the fields are typed with the protocols above, which say what of them a
    method reads, because this module sits below those classes: the registry and the
    scene model import it. Moving this class beside them would not help, since
    :meth:`Method.setup` names it and a method's override cannot narrow that type.

    Attributes
    ----------
    variant : glshade.methods.variant.Variant (a VariantView)
        The compiled paths (``specular``, ``finite_viewer``, ``uses_flags`` ...).
    geom : glshade.geometry.setup.Geometry (a GeometryView)
        Positions (recentred), face, vertex and (when asked) keypoint normals.
    lights : tuple of glshade.Light (LightView)
        Directional first, then point (the shader's order).
    material : glshade.Material (a MaterialView)
    frame : glshade.scene.camera.Frame (a FrameView)
    offset : (3,) float64
        The recentring: world = position * scale + offset.
    tri : (m, k) array or None
        Where to write the per-triangle data (k >= tri_floats), e.g. float32 upload views.
    flags : (m,) uint32 or None
        Where to write the culling flags (when ``variant.uses_flags``).
    cache : dict
        Kept between a setup and the relights of the same geometry and frame.
    on_block : callable or None
        ``on_block(slice)``: call it as each block of triangles is written, in order, so
        that a relight can upload finished blocks early (optional to honour).
    """

    variant: VariantView
    geom: GeometryView
    lights: tuple[LightView, ...]
    material: MaterialView
    frame: FrameView
    offset: np.ndarray
    tri: np.ndarray | None
    flags: np.ndarray | None
    cache: dict
    on_block: Callable[[slice], object] | None = None
    scale: float = 1.0  # the rescaling (see offset)
    #: Only the eye moved since the last setup into these arrays (same lights): a method
    #: may rewrite only what follows the eye (walia-singh: its specular values).
    eye_only: bool = False


class Method:
    """A shading method (see the module docstring for the contract).

    Subclass it, set the class attributes, override what differs, and register an
    instance (entry point group ``glshade.methods`` or :func:`glshade.register_method`).

    Attributes
    ----------
    name : str
        Lower-case name, letters, digits and ``-`` (e.g. ``"walia-singh"``).
    description : str
        One line, for ``glshade info`` and the docs.
    glsl : str
        File name of the method's GLSL, read from :attr:`package` with
        :mod:`importlib.resources`.
    package : str or None
        The package holding :attr:`glsl` (default: the package of the module that defines
        the class).
    define : str or None
        The define that selects the method in the program (default ``METHOD_<NAME>``).
    vertex_normal : bool
        Upload the unit vertex normals per corner as the vertex attribute ``in_normal``.
    keypoints : bool
        The setup computes the six keypoint normals (edge midpoints, SPEC §1).
    position : {"never", "lighting", "always"}
        Interpolate the surface position for the fragment stage: never, only where the
        lighting varies over the surface (point lights, or a specular term with a
        perspective eye), or always.
    lighting : bool
        Calls the shared ``shade_normal(N, p)`` (or ``shade_diffuse`` /
        ``shade_specular``), so the light direction and eye uniforms are declared.
    replaces : frozenset of {"diffuse", "specular"}
        Terms of the shared model the method's GLSL replaces: ``float method_diffuse(float
        NdotL)`` and/or ``float method_specular(float NdotH)`` (both get values in [0, 1]).
    relights : bool
        The per-triangle data depend on the lights: a relight reruns :meth:`setup`.
    eye_dependent : bool
        The per-triangle data depend on the eye (a camera change reruns :meth:`setup`).
    culling : bool
        Uses the per-triangle highlight and diffuse culling flags (SPEC §3).
    normal : bool
        The GLSL defines ``method_normal`` (its per-pixel shading normal).
    gpu_controls : bool
        The method can form its light- and eye-dependent per-triangle data in the shader
        (``render.controls = "gpu"``): :meth:`source_floats` per triangle go up once, its
        GLSL defines ``method_triangle()`` (vertex stage, writing ``v_tri`` and ``v_flags``
        from ``src_float(k)``) and, for a light count whose values outgrow the varyings,
        forms them per pixel under ``SRC_PER_PIXEL``; a relight or camera move is then
        uniforms only (:meth:`light_uniforms`).
    needs : frozenset of {"eye", "position", "normal", "uv"}
        What the method's GLSL reads, in every variant (matte or specular, directional or
        point, orthographic or perspective): ``to_eye(p)`` and the eye uniforms, the
        interpolated position ``p`` (as ``position = "always"``), the vertex normal
        ``in_normal`` (as ``vertex_normal = True``), the texture coordinates (``in_uv`` in
        the vertex stage, ``surface_uv()`` in the fragment stage).
    lighting_model : LightingModel
        The lighting model its GLSL and its numpy evaluation light with (default
        :data:`~glshade.methods.lighting.BLINN_PHONG`, SPEC §3); its errors are measured
        against the same model on exact normals (``reference-<model>``).
    origin : str
        Where it came from (``builtin``, ``entry point <dist>``, ``register_method``); set
        by the registry.
    """

    name: str = ""
    description: str = ""
    glsl: str = ""
    package: str | None = None
    define: str | None = None
    vertex_normal: bool = False
    keypoints: bool = False
    position: str = "lighting"
    lighting: bool = True
    replaces: frozenset = frozenset()
    relights: bool = False
    eye_dependent: bool = False
    culling: bool = False
    normal: bool = False
    gpu_controls: bool = False
    needs: frozenset = frozenset()
    lighting_model: LightingModel = BLINN_PHONG
    origin: str = ""

    def uses(self, need: str) -> bool:
        """Whether the method's GLSL gets ``need`` (one of :data:`NEEDS`) in every variant:
        declared in :attr:`needs`, or implied (``vertex_normal``, ``position = "always"``,
        a lighting model of its own reads the eye)."""
        if need == "normal":
            return self.vertex_normal or need in self.needs
        if need == "position":
            return self.position == "always" or need in self.needs
        if need == "eye":
            return not self.lighting_model.stock or need in self.needs
        if need == "uv":
            return need in self.needs
        raise ValueError(f"unknown need {need!r}; use one of {NEEDS}")

    # -- identity --------------------------------------------------------------------------
    @property
    def select_define(self) -> str:
        """The define that selects this method's GLSL: ``METHOD_<NAME>`` (or its
        :attr:`define`) for a built-in method; for any other (an entry point, a run-time
        registration) ``PLUGIN_<NAME>``, whatever its :attr:`define` says, so that no
        plugin can select, or be mistaken for, a built-in method (a plugin named
        ``walia`` is ``PLUGIN_WALIA``, walia-singh is ``METHOD_WALIA``)."""
        own = re.sub(r"[^A-Z0-9]", "_", self.name.upper())
        if self.origin and self.origin != "builtin":
            return PLUGIN_PREFIX + own
        return self.define or "METHOD_" + own

    def __repr__(self) -> str:
        return f"<glshade method {self.name!r} ({self.origin or 'unregistered'})>"

    # -- GLSL ------------------------------------------------------------------------------
    @property
    def glsl_name(self) -> str:
        """How compiler messages name the file: ``<package>/<glsl>``."""
        return f"{self._package()}/{self.glsl}"

    def _package(self) -> str:
        if self.package:
            return self.package
        module = type(self).__module__
        mod = sys.modules.get(module)
        pkg = getattr(mod, "__package__", None)
        return pkg or module.rpartition(".")[0] or module

    def glsl_source(self) -> str:
        """The text of the method's GLSL file (from :attr:`package`)."""
        path = resources.files(self._package()) / self.glsl
        if not self.glsl or not path.is_file():
            raise FileNotFoundError(self.glsl_name)
        return path.read_text()

    def lighting_source(self) -> str:
        """The text of the lighting model's GLSL file (a stock model has none: a comment)."""
        model = self.lighting_model
        if model.stock:
            return "// the stock lighting model: shade_normal of lighting.glsl\n"
        path = resources.files(model.package or self._package()) / model.glsl
        if not path.is_file():
            raise FileNotFoundError(model.glsl_name)
        return path.read_text()

    def defines(self, variant) -> dict[str, object]:
        """Method-specific defines of a variant (beyond :attr:`select_define`)."""
        return {}

    def draw_defines(self, item) -> dict[str, object]:
        """Defines one mesh's draw needs (may refuse the mesh with a GlshadeError)."""
        return {}

    def uniforms(self, item, offset: np.ndarray, scale: float = 1.0) -> dict[str, object]:
        """Uniform values of one mesh's draw beyond the shared ones (name -> value); the
        shader's positions are ``(world - offset) / scale``."""
        return {}

    def light_uniforms(self, variant, lights: tuple, material) -> dict[str, object]:
        """Uniforms that follow the lights (set at every draw, so a relight changes them)."""
        return {}

    # -- per-triangle data ----------------------------------------------------------------
    def depends_on_eye(self, variant) -> bool:
        """Whether this variant's per-triangle data depend on the eye (a camera move
        reruns :meth:`setup`); :attr:`eye_dependent` unless a method says more."""
        return self.eye_dependent and not variant.gpu_controls

    def depends_on_lights(self, variant) -> bool:
        """Whether this variant's per-triangle data depend on the lights (a relight reruns
        :meth:`setup`)."""
        return self.relights and not variant.gpu_controls

    def source_floats(self, variant_fields: dict) -> int:
        """Per-triangle floats uploaded for ``controls = "gpu"`` (:attr:`gpu_controls`),
        from the variant's fields (``n_dir``, ``n_point``, ``specular``,
        ``finite_viewer``)."""
        return 0

    def source_corners(self, variant_fields: dict) -> bool:
        """Whether the ``controls = "gpu"`` source also needs the triangle's three corners,
        which the shader then reads as ``src_corner(j)`` (the provoking vertex reads them
        from the position buffer: they are not uploaded again)."""
        return False

    def tri_floats(self, n_lights: int, specular: bool) -> int:
        """Per-triangle float count (0: nothing per triangle)."""
        return 0

    def setup(self, args: SetupArgs) -> Shading:
        """Fill the per-triangle data (``args.tri``) in numpy; the relight step too when
        :attr:`relights`. The default has nothing per triangle."""
        return Shading(None, None)

    # -- oracle ----------------------------------------------------------------------------
    #: ``evaluate(px) -> (n, 3) float64`` linear RGB at the pixels of
    #: :class:`glshade.cpu.Pixels` ``px``; None when the method has no numpy evaluation
    #: (then the bench and compare still run it; only the oracle tests skip it).
    evaluate: Callable | None = None


def own_defines(method: Method, framework: dict, *extra: dict) -> dict[str, object]:
    """A method's own defines (``defines(variant)``, ``draw_defines(item)``) merged, after
    checking that a method which is not built in sets none of the framework's (``framework``:
    those the variant already has) and no method's select define (``METHOD_*``,
    ``PLUGIN_*``): a plugin's defines are its own, and cannot change another method's
    program or pass for it. A clash is a RenderError naming the define."""
    out: dict[str, object] = {}
    for d in extra:
        out.update(d)
    if method.origin == "builtin":
        return out
    for key in out:
        if key in DERIVED_DEFINES:
            hint = DERIVED_DEFINES[key] or "glshade writes it from the variant"
            raise RenderError(
                f"method {method.name!r} ({method.origin}): define {key!r} belongs to "
                f"glshade; {hint}"
            )
        taken = key in framework or key.startswith(("METHOD_", PLUGIN_PREFIX))
        if taken or not isinstance(key, str):
            raise RenderError(
                f"method {method.name!r} ({method.origin}): define {key!r} belongs to "
                "glshade or another method; give the method's own defines a prefix of its "
                f"own (e.g. {re.sub(r'[^A-Z0-9]', '_', method.name.upper())}_...)"
            )
    return out


def check_method(method: object) -> Method:
    """``method`` as a :class:`Method` (a subclass is instantiated), or a ValueError
    saying what is wrong with it."""
    if isinstance(method, type) and issubclass(method, Method):
        method = method()
    if not isinstance(method, Method):
        raise ValueError(f"{method!r} is not a glshade.Method")
    name = method.name
    if not isinstance(name, str) or not re.fullmatch(r"[a-z][a-z0-9-]*", name):
        raise ValueError(
            f"method name {name!r} must be lower-case letters, digits and '-', "
            "starting with a letter"
        )
    if not isinstance(method.position, str) or method.position not in POSITIONS:
        raise ValueError(f"method {name!r}: position = {method.position!r}; use one of {POSITIONS}")
    replaces = method.replaces
    if isinstance(replaces, str) or not isinstance(replaces, (set, frozenset, tuple, list)):
        raise ValueError(
            f"method {name!r}: replaces = {replaces!r}; use a set of {TERMS} (frozenset() for none)"
        )
    bad = set(replaces) - set(TERMS)
    if bad:
        raise ValueError(f"method {name!r}: replaces {sorted(bad)}; allowed: {TERMS}")
    for flag in FLAGS:
        if not isinstance(getattr(method, flag), bool):
            raise ValueError(
                f"method {name!r}: {flag} = {getattr(method, flag)!r}; use True or False"
            )
    for text in ("description", "glsl"):
        if not isinstance(getattr(method, text), str):
            raise ValueError(f"method {name!r}: {text} = {getattr(method, text)!r}; use a string")
    needs = method.needs
    if isinstance(needs, str) or not isinstance(needs, (set, frozenset, tuple, list)):
        raise ValueError(f"method {name!r}: needs = {needs!r}; use a set of {NEEDS}")
    if set(needs) - set(NEEDS):
        raise ValueError(
            f"method {name!r}: needs {sorted(set(needs) - set(NEEDS))}; allowed: {NEEDS}"
        )
    model = method.lighting_model
    if not isinstance(model, LightingModel):
        raise ValueError(
            f"method {name!r}: lighting_model = {model!r}; use a glshade.LightingModel"
        )
    model.check(f"method {name!r}")
    if not model.stock and model.package is None:  # the model's file beside the method's
        method.lighting_model = replace(model, package=method._package())
    if method.define is not None and not isinstance(method.define, str):
        raise ValueError(f"method {name!r}: define = {method.define!r}; use a string or None")
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", method.select_define):
        raise ValueError(f"method {name!r}: define {method.select_define!r} is not a GLSL name")
    return method
