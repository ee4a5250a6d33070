"""What to render: materials, lights, camera, settings and meshes (SPEC §3-§5).

These dataclasses are the one description of a scene that the TOML reader
(:mod:`glshade.scene.loader`), the CLI and the Python API all build. Each validates its own
values on construction and raises :class:`~glshade.errors.SceneError` naming the field,
the value and what is allowed.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import TypedDict, Unpack

import numpy as np

from glshade.errors import SceneError
from glshade.meshes.mesh import Mesh
from glshade.methods import registry
from glshade.numeric import FLOAT32_MAX
from glshade.scene.lens import Camera
from glshade.scene.lighting import Light, Material
from glshade.scene.validate import _choice, _number, _vector

#: ``reference``: exact analytic normals of a builtin surface (for the bench).
REFERENCE = registry.REFERENCE
NORMAL_MODES = ("auto", "mean", "area", "angle", "file")
#: The default ``weld`` tolerance of meshes read from files (glshade.geometry.normals.
#: WELD_DEFAULT, repeated here so that the scene model imports no geometry); meshes made in
#: code (builtins, arrays) weld ``"exact"`` unless told otherwise: their positions are
#: computed, not stored.
WELD_DEFAULT = 1e-6
MIDPOINT_MODES = ("adaptive", "linear", "quadratic")
BARYCENTRICS = ("perspective", "screen")
CULL_MODES = ("none", "back", "auto")
#: Where light- and eye-dependent per-triangle values are formed: numpy at setup (the
#: default and the oracle) or the vertex stage from the six keypoint normals.
CONTROLS = ("cpu", "gpu", "auto")


def __getattr__(name: str) -> tuple[str, ...]:
    """``METHODS`` (every registered method that shades any mesh: the five of SPEC §3,
    then the entry-point and run-time ones) and ``ALL_METHODS`` (those plus
    ``reference``), looked up in the method registry when asked."""
    if name == "METHODS":
        return registry.method_names(reference=False)
    if name == "ALL_METHODS":
        return registry.method_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class RenderSettings:
    """How to render: the ``[render]`` table of a scene file (docs/scenes.md).

    Parameters
    ----------
    method : str
        Any registered shading method (``glshade.ALL_METHODS``): ``flat``, ``gouraud``,
        ``phong``, ``lee-jen``, ``walia-singh``, ``reference`` (analytic builtins only),
        ``hybrid``, ``schlick`` or one of your own.
    size : (int, int)
        Width and height in pixels, each >= 1 (the GL's limits are checked at render).
    samples : int
        MSAA samples; 0 shades every pixel at its centre. The GL takes 0 and powers of two
        up to its ``GL_MAX_SAMPLES``.
    background : (4,) float
        Linear RGBA of the pixels no triangle covers.
    barycentrics : {"perspective", "screen"}
        Perspective-correct, or screen-linear over the original triangle (the paper's
        screen-space areas).
    cull : {"none", "back", "auto"}
        Face culling; lighting is one-sided either way. ``auto`` culls back faces only
        where that cannot change a pixel: per draw, a closed, outward-wound, opaque mesh
        wholly beyond the near plane (:func:`glshade.gpu.bind.face_cull`); a batch gives
        mesh files and builtins ``auto``.
    controls : {"cpu", "gpu", "auto"}
        Where walia-singh's control values are formed: in float64 numpy (the default, the
        oracle's twin) or in the vertex stage from the keypoint normals (relights and
        camera moves are then uniforms only); ``auto`` takes the GPU where it measured
        faster and the source fits the context
        (:data:`glshade.methods.variant.AUTO_GPU_RULE`), else numpy.
    highlight_culling, diffuse_culling : bool
        The paper's culling of highlight (and diffuse) work that cannot move an 8-bit
        pixel by half a step.
    specular_lut : bool
        Take ``x^n`` from a linear-filtered table of ``lut_size`` entries instead of ``pow``.
    lut_size : int
        2 to 16384.
    shadow_map_size : int
        Texels along each side of a shadow map (a point light's six faces each), 16 to
        8192; default 2048.
    ground : bool
        Add a plane under the scene's bounding box that receives shadows
        (:mod:`glshade.scene.ground`).

    Raises
    ------
    SceneError
        A value of the wrong type or out of range, naming the key (``render.samples``); an
        unregistered method is a ``MethodError``, a kind of SceneError, that lists the
        registered ones.

    Examples
    --------
    >>> import glshade
    >>> settings = glshade.RenderSettings(method="phong", size=(800, 600), samples=0)
    >>> settings.method, settings.size, settings.controls
    ('phong', (800, 600), 'cpu')
    >>> glshade.RenderSettings(samples=-1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: render.samples = -1 must be a whole number >= 0 ...
    """

    method: str = "walia-singh"
    size: tuple[int, int] = (512, 512)
    samples: int = 4
    background: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    barycentrics: str = "perspective"
    cull: str = "none"
    controls: str = "cpu"
    highlight_culling: bool = True
    diffuse_culling: bool = True
    specular_lut: bool = False
    lut_size: int = 4096
    shadow_map_size: int = 2048
    ground: bool = False

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "method", registry.check_name(self.method, "render.method"))
        size = self.size
        if (
            isinstance(size, (str, bytes))
            or not isinstance(size, (Sequence, np.ndarray))
            or len(size) != 2
        ):
            raise SceneError(f"render.size = {size!r} must be [width, height]")
        for i, x in enumerate(size):
            if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < 1:
                raise SceneError(f"render.size[{i}] = {x!r} must be a whole number >= 1")
        s(self, "size", (int(size[0]), int(size[1])))
        if (
            isinstance(self.samples, bool)
            or not isinstance(self.samples, (int, np.integer))
            or self.samples < 0
        ):
            raise SceneError(
                f"render.samples = {self.samples!r} must be a whole number >= 0 "
                "(0 = no MSAA, shade at pixel centres)"
            )
        s(self, "samples", int(self.samples))
        s(self, "background", _vector("render.background", self.background, 4, f32=True))
        s(self, "barycentrics", _choice("render.barycentrics", self.barycentrics, BARYCENTRICS))
        s(self, "cull", _choice("render.cull", self.cull, CULL_MODES))
        s(self, "controls", _choice("render.controls", self.controls, CONTROLS))
        for name in ("highlight_culling", "diffuse_culling", "specular_lut", "ground"):
            if not isinstance(getattr(self, name), bool):
                raise SceneError(f"render.{name} = {getattr(self, name)!r} must be true or false")
        if (
            isinstance(self.lut_size, bool)
            or not isinstance(self.lut_size, (int, np.integer))
            or not 2 <= self.lut_size <= 16384
        ):
            raise SceneError(
                f"render.lut_size = {self.lut_size!r} must be a whole number from 2 to 16384"
            )
        texels = self.shadow_map_size
        if (
            isinstance(texels, bool)
            or not isinstance(texels, (int, np.integer))
            or not 16 <= texels <= 8192
        ):
            raise SceneError(
                f"render.shadow_map_size = {texels!r} must be a whole number from 16 to 8192"
            )
        s(self, "shadow_map_size", int(texels))


class RenderChanges(TypedDict, total=False):
    """Keyword arguments that set :class:`RenderSettings` fields (``Scene.with_render``,
    :func:`from_mesh`); each is checked by ``RenderSettings`` as usual."""

    method: str
    size: tuple[int, int]
    samples: int
    background: tuple[float, float, float, float]
    barycentrics: str
    cull: str
    controls: str
    highlight_culling: bool
    diffuse_culling: bool
    specular_lut: bool
    lut_size: int
    shadow_map_size: int
    ground: bool


@dataclass(frozen=True, eq=False)
class SceneMesh:
    """One mesh in a scene: how its normals are built, its material and its placement.

    ``mesh`` is the mesh placed; the mesh given is kept as ``given``. The geometry stage
    welds it and repairs its winding where it :attr:`orients`
    (:func:`glshade.geometry.orient.oriented`). ``material=None`` takes the file's material keys
    (``mesh.material``) over the defaults. ``orient=None`` repairs the winding of meshes
    read from files (``mesh.source``) and keeps that of meshes made in code; ``weld=None``
    is :data:`WELD_DEFAULT` for files and ``"exact"`` for meshes made in code. See
    :mod:`glshade.scene.placement` for ``translate``, ``rotate``, ``scale``, ``matrix``.

    Parameters
    ----------
    mesh : Mesh
        The triangles, as made or read (:func:`glshade.builtin`, :func:`glshade.load_mesh`).
    normals : {"auto", "file", "mean", "area", "angle"}
        The vertex-normal rule: ``auto`` takes the file's normals where the mesh has them,
        else ``mean`` (the paper's rule); ``area`` and ``angle`` weight the faces.
    midpoints : {"adaptive", "linear", "quadratic"}
        The edge-midpoint normals of lee-jen and walia-singh: the paper's arch test per
        edge, or one rule forced.
    material : Material or None
        None takes the mesh file's material keys over the defaults.
    crease_angle : float or None
        Degrees in [0, 180]: a corner sums only the faces within this angle of its own.
    weld : float or "exact" or None
        Vertices closer than this fraction of the bounding-box diagonal (at most 0.1) share
        a normal; ``"exact"`` welds equal positions only.
    orient : bool or None
        Repair inconsistent winding before the normals are computed.
    translate : (3,) float or None
    rotate : (4,) float or None
        Axis and angle in degrees.
    scale : float or (3,) float or None
        Every factor > 0.
    matrix : 4×4 nested sequence or None
        Rows of an invertible placement matrix, instead of the three above.

    Raises
    ------
    SceneError
        A value out of range, a mesh that is not a :class:`~glshade.Mesh`,
        ``normals="file"`` for a mesh without normals, or a placement that is not
        invertible, naming the key (``meshes.normals``).

    Examples
    --------
    >>> import glshade
    >>> torus = glshade.builtin("torus")
    >>> matte = glshade.Material(specular=0)
    >>> placed = glshade.SceneMesh(torus, material=matte, translate=(1, 0, 0))
    >>> placed.mesh.bounds[:, 0], placed.given is torus, placed.normal_rule
    (array([-0.35,  2.35]), True, 'mean')
    >>> glshade.SceneMesh(torus, normals="file")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: meshes.normals = "file": torus has no vertex normals of its own; ...
    """

    mesh: Mesh
    normals: str = "auto"
    midpoints: str = "adaptive"
    material: Material | None = None
    crease_angle: float | None = None
    weld: float | str | None = None
    orient: bool | None = None
    translate: tuple[float, float, float] | None = None
    rotate: tuple[float, float, float, float] | None = None
    scale: float | tuple[float, float, float] | None = None
    matrix: tuple | None = None
    given: Mesh | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        s = object.__setattr__
        if not isinstance(self.mesh, Mesh):
            raise SceneError(f"meshes: expected a glshade.Mesh, got {type(self.mesh).__name__}")
        s(self, "normals", _choice("meshes.normals", self.normals, NORMAL_MODES))
        s(self, "midpoints", _choice("meshes.midpoints", self.midpoints, MIDPOINT_MODES))
        if self.material is None:
            s(self, "material", Material(**self.mesh.material))
        if not isinstance(self.material, Material):
            raise SceneError("meshes.material must be a glshade.Material")
        if self.crease_angle is not None:
            s(self, "crease_angle", _number("meshes.crease_angle", self.crease_angle, 0.0, 180.0))
        if self.weld is None:
            s(self, "weld", WELD_DEFAULT if self.mesh.source is not None else "exact")
        if isinstance(self.weld, str):
            if self.weld != "exact":
                raise SceneError(
                    f'meshes.weld = {self.weld!r} is not allowed; use "exact" or a tolerance '
                    "relative to the mesh's bounding-box diagonal, e.g. 1e-6"
                )
        else:
            s(self, "weld", _number("meshes.weld", self.weld, 0.0, 0.1))
        if self.orient is not None and not isinstance(self.orient, bool):
            raise SceneError(f"meshes.orient = {self.orient!r} must be true or false")
        if self.normals == "file" and self.mesh.normals is None:
            raise SceneError(
                f'meshes.normals = "file": {self.mesh.name} has no vertex normals of its own; '
                'use "auto", "mean", "area" or "angle"'
            )
        if self.normals == "file" and self.crease_angle is not None:
            raise SceneError(
                'meshes.crease_angle applies to computed normals, not normals = "file"'
            )
        if self.given is not None:
            return  # a copy (dataclasses.replace) of one already placed
        from glshade.scene.placement import place, placement_matrix

        model = placement_matrix(self.translate, self.rotate, self.scale, self.matrix)
        s(self, "given", self.mesh)
        s(self, "mesh", place(self.mesh, model))

    @property
    def normal_rule(self) -> str:
        """The rule that makes the vertex normals: ``normals``, with ``auto`` resolved to
        ``file`` when the mesh has normals (and no ``crease_angle`` asks to compute them)
        and to ``mean`` otherwise."""
        if self.normals != "auto":
            return self.normals
        if self.mesh.normals is not None and self.crease_angle is None:
            return "file"
        return "mean"

    def report(self) -> dict:
        """What this mesh's setup uses, for ``--explain``: the normal rule and options, and
        what the file held (``used``) and what glshade does not shade (``ignored``)."""
        rule = self.normal_rule
        normals = f"{rule} (auto)" if self.normals == "auto" else rule
        if rule != "file":
            normals += f", weld {self.weld}"
            if self.crease_angle is not None:
                normals += f", crease angle {self.crease_angle:g} degrees"
        used = list(self.mesh.report.get("used", ()))
        ignored = list(self.mesh.report.get("ignored", ()))
        if self.mesh.normals is not None and rule != "file":
            ignored.append(f"the file's vertex normals (normals = {rule!r})")
        oriented = getattr(self, "_reoriented", False)
        return {
            "normals": normals,
            "orient": "repaired" if oriented else ("checked" if self.orients else "off"),
            "used": used,
            "ignored": ignored,
        }

    @property
    def orients(self) -> bool:
        """Whether the geometry stage repairs this mesh's winding: ``orient``, or, when
        None, for meshes read from files."""
        return bool(self.orient or (self.orient is None and self.mesh.source is not None))

    @property
    def normal_options(self) -> dict:
        """Keyword arguments of :func:`glshade.geometry.normals.vertex_normals` for this mesh."""
        return {
            "file_normals": self.mesh.normals,
            "crease_angle": self.crease_angle,
            "weld": self.weld,
        }


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything one render needs: meshes, lights, a camera and the render settings.

    A scene is frozen; :meth:`with_render` and :func:`dataclasses.replace` make changed
    copies. :func:`glshade.load_scene` reads one from a TOML file and
    :func:`glshade.from_mesh` makes one around a single mesh.

    Parameters
    ----------
    meshes : sequence of SceneMesh or Mesh
        At least one; a bare :class:`~glshade.Mesh` is wrapped in a default SceneMesh.
    lights : sequence of Light
        The default is one directional light; ``()`` gives ambient light only. A render
        takes at most 16 (more is a ``RenderError``).
    camera : Camera or None
        None frames the scene's bounds automatically.
    render : RenderSettings

    Raises
    ------
    SceneError
        No mesh, something other than a sequence where one belongs, an item of the wrong
        type, or a scene whose brightest possible pixel
        ``Cm·ka + Σ Il·(kd·Cm + ks·Cs)`` is beyond float32.

    Examples
    --------
    >>> import glshade
    >>> scene = glshade.Scene(
    ...     meshes=(glshade.builtin("sphere"),),
    ...     lights=(glshade.Light(), glshade.Light("point", position=(2, 2, 3))),
    ...     render=glshade.RenderSettings(size=(64, 64)),
    ... )
    >>> type(scene.meshes[0]).__name__, len(scene.lights), scene.camera is None
    ('SceneMesh', 2, True)
    >>> scene.with_render(method="phong").render.method
    'phong'
    >>> glshade.Scene(meshes=())
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: meshes: the scene has no mesh; add a [[meshes]] table
    """

    meshes: tuple[SceneMesh, ...]
    lights: tuple[Light, ...] = (Light(),)
    camera: Camera | None = None
    render: RenderSettings = field(default_factory=RenderSettings)

    def __post_init__(self) -> None:
        meshes = _items("meshes", self.meshes, "glshade.SceneMesh or glshade.Mesh")
        if not meshes:
            raise SceneError("meshes: the scene has no mesh; add a [[meshes]] table")
        meshes = tuple(m if isinstance(m, SceneMesh) else SceneMesh(m) for m in meshes)
        object.__setattr__(self, "meshes", meshes)
        lights = _items("lights", self.lights, "glshade.Light")
        for light in lights:
            if not isinstance(light, Light):
                raise SceneError(f"lights: expected glshade.Light, got {type(light).__name__}")
        object.__setattr__(self, "lights", lights)
        if self.camera is not None and not isinstance(self.camera, Camera):
            raise SceneError("camera must be a glshade.Camera or None")
        if not isinstance(self.render, RenderSettings):
            raise SceneError("render must be glshade.RenderSettings")
        _check_float32_range(self)

    def with_render(self, **changes: Unpack[RenderChanges]) -> Scene:
        """A copy with some render settings changed, e.g. ``scene.with_render(method="phong")``."""
        return replace(self, render=replace(self.render, **changes))

    @property
    def points(self) -> np.ndarray:
        """(n, 3) float64 every vertex a face uses, of all meshes (a single mesh's own
        array, not a copy: read it, do not write it)."""
        if len(self.meshes) == 1:
            return self.meshes[0].mesh.used_vertices
        return np.concatenate([m.mesh.used_vertices for m in self.meshes])

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float64 bounds of all meshes."""
        b = np.stack([m.mesh.bounds for m in self.meshes])
        return np.stack([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])


def _items(where: str, value: object, kinds: str) -> tuple:
    """A scene's list of meshes or lights as a tuple, else a SceneError (None, a single
    object, a string or a mapping where a sequence belongs)."""
    if isinstance(value, (str, bytes, dict)) or not isinstance(value, Iterable):
        raise SceneError(
            f"{where} = {value!r:.80} must be a list (or tuple) of {kinds}, "
            f"not {type(value).__name__}"
        )
    return tuple(value)


def _check_float32_range(scene: Scene) -> None:
    """Refuse what is finite here but not in the float32 shader: a brightest possible
    pixel ``Cm ka + Σ Il (kd Cm + ks Cs)`` beyond the float32 range (inf, then NaN, on the
    GPU)."""
    radiance = np.array([li.radiance for li in scene.lights]).reshape(-1, 3)
    total = radiance.sum(axis=0)
    for i, item in enumerate(scene.meshes):
        mat = item.material
        assert mat is not None, "SceneMesh.__post_init__ fills in a missing material"
        cm, cs = np.asarray(mat.color), np.asarray(mat.specular_color)
        top = float(np.max(cm * mat.ambient + total * (mat.diffuse * cm + mat.specular * cs)))
        if not top <= FLOAT32_MAX:
            raise SceneError(
                f"meshes[{i}]: the brightest pixel Cm·ka + Σ Il·(kd·Cm + ks·Cs) = {top:.4g} is "
                f"beyond the float32 range (±{FLOAT32_MAX:.4g}) the GPU shades in; lower "
                "the light intensities or the material's colour and coefficients"
            )


def from_mesh(mesh: Mesh, **render: Unpack[RenderChanges]) -> Scene:
    """A scene of one mesh with the default material and light, framed automatically.

    Parameters
    ----------
    mesh : Mesh
        The triangles (:func:`glshade.builtin`, :func:`glshade.load_mesh`, or made in code).
    **render
        Fields of :class:`RenderSettings`: ``method``, ``size``, ``samples``, ...

    Returns
    -------
    Scene
        One :class:`SceneMesh` of ``mesh``, one default directional light, no camera
        (auto-framed), and those render settings.

    Raises
    ------
    SceneError
        A render setting out of range (``render.size``), or a mesh that is not a Mesh.
    TypeError
        A keyword that is not a field of :class:`RenderSettings`.

    Examples
    --------
    >>> import glshade
    >>> scene = glshade.from_mesh(glshade.builtin("torus"), size=(64, 64), samples=0)
    >>> scene.render.size, scene.render.samples, scene.render.method, scene.camera
    ((64, 64), 0, 'walia-singh', None)
    """
    return Scene(meshes=(SceneMesh(mesh),), render=RenderSettings(**render))
