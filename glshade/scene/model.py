"""What to render: materials, lights, camera, settings and meshes (SPEC §3-§5).

These dataclasses are the one description of a scene that the TOML reader
(:mod:`glshade.scene.loader`), the CLI and the Python API all build. Each validates its own
values on construction and raises :class:`~glshade.errors.SceneError` naming the field,
the value and what is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import TypedDict, Unpack

import numpy as np

import glshade.scene.spot as spot
from glshade.errors import SceneError
from glshade.meshes.mesh import Mesh
from glshade.methods import registry
from glshade.numeric import FLOAT32_MAX, scaled_norm, unit
from glshade.scene.spot import ATTENUATIONS

#: ``reference``: exact analytic normals of a builtin surface (for the bench).
REFERENCE = registry.REFERENCE
NORMAL_MODES = ("auto", "mean", "area", "angle", "file")
#: The default ``weld`` tolerance of meshes read from files (glshade.geometry.normals.
#: WELD_DEFAULT, repeated here so that the scene model imports no geometry); meshes made in
#: code (builtins, arrays) weld ``"exact"`` unless told otherwise: their positions are
#: computed, not stored.
WELD_DEFAULT = 1e-6
MIDPOINT_MODES = ("adaptive", "linear", "quadratic")
LIGHT_TYPES = ("directional", "point", "spot")
PROJECTIONS = ("perspective", "orthographic")
BARYCENTRICS = ("perspective", "screen")
CULL_MODES = ("none", "back")
#: Where light- and eye-dependent per-triangle values are formed: numpy at setup (the
#: default and the oracle) or the vertex stage from the six keypoint normals.
CONTROLS = ("cpu", "gpu")


def __getattr__(name: str) -> tuple[str, ...]:
    """``METHODS`` (every registered method that shades any mesh: the five of SPEC §3,
    then the entry-point and run-time ones) and ``ALL_METHODS`` (those plus
    ``reference``), looked up in the method registry when asked."""
    if name == "METHODS":
        return registry.method_names(reference=False)
    if name == "ALL_METHODS":
        return registry.method_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _choice(where: str, value: object, allowed: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise SceneError(f"{where} = {value!r} is not allowed; use one of: {', '.join(allowed)}")
    return value


def _number(
    where: str,
    value: object,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    f32: bool = False,
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SceneError(f"{where} = {value!r} must be a number")
    try:
        x = float(value)
    except OverflowError:  # a Python int beyond the float64 range
        raise SceneError(f"{where} = {value!r} must be finite") from None
    if not math.isfinite(x):
        raise SceneError(f"{where} = {value!r} must be finite")
    if f32 and abs(x) > FLOAT32_MAX:
        raise SceneError(
            f"{where} = {value!r} is beyond the float32 range (±{FLOAT32_MAX:.4g}) the GPU "
            "shades in; use a smaller value"
        )
    if lo is not None and (x <= lo if lo_open else x < lo):
        raise SceneError(f"{where} = {value!r} must be {'>' if lo_open else '>='} {lo:g}")
    if hi is not None and x > hi:
        raise SceneError(f"{where} = {value!r} must be <= {hi:g}")
    return x


def _vector(
    where: str,
    value: object,
    n: int,
    lo: float | None = None,
    hi: float | None = None,
    f32: bool = False,
) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise SceneError(f"{where} = {value!r} must be a list of {n} numbers")
    if isinstance(value, np.ndarray) and value.ndim != 1:
        raise SceneError(f"{where} = {value.tolist()!r} must be a list of {n} numbers")
    if len(value) != n:
        raise SceneError(f"{where} = {list(value)!r} must have {n} numbers, not {len(value)}")
    return tuple(_number(f"{where}[{i}]", x, lo, hi, f32=f32) for i, x in enumerate(value))


@dataclass(frozen=True)
class Material:
    """A Phong material: ``I = Cm·ka + Σ Il·(kd·Cm·d + ks·Cs·s)`` (SPEC §3).

    Every method shades with the same model; only how ``d`` and ``s`` are interpolated
    differs. All values are linear and must fit the float32 range the GPU shades in.

    Parameters
    ----------
    color : (3,) float
        ``Cm``, the linear RGB colour, each >= 0. Vertex colours and a base-colour texture
        multiply it per pixel.
    ambient : float
        ``ka`` >= 0.
    diffuse : float
        ``kd`` >= 0.
    specular : float
        ``ks`` >= 0; 0 makes the material matte, and a matte scene compiles no specular
        code.
    shininess : float
        The exponent ``n`` of the highlight, in (0, 1e6].
    specular_color : (3,) float
        ``Cs``, each >= 0.

    Raises
    ------
    SceneError
        A value of the wrong type, negative, non-finite or beyond float32, naming the key
        (``material.shininess``).

    Examples
    --------
    >>> import glshade
    >>> blue = glshade.Material(color=(0.2, 0.4, 0.9), shininess=30)
    >>> blue.color, blue.ambient, blue.diffuse, blue.specular, blue.shininess
    ((0.2, 0.4, 0.9), 0.1, 0.7, 0.5, 30.0)
    >>> glshade.Material(specular=0).has_specular
    False
    >>> glshade.Material(shininess=0)
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: material.shininess = 0 must be > 0
    """

    color: tuple[float, float, float] = (0.8, 0.8, 0.8)
    ambient: float = 0.1
    diffuse: float = 0.7
    specular: float = 0.5
    shininess: float = 40.0
    specular_color: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        s = object.__setattr__
        # every value here is uploaded as float32: checked against its range
        s(self, "color", _vector("material.color", self.color, 3, 0.0, f32=True))
        s(self, "ambient", _number("material.ambient", self.ambient, 0.0, f32=True))
        s(self, "diffuse", _number("material.diffuse", self.diffuse, 0.0, f32=True))
        s(self, "specular", _number("material.specular", self.specular, 0.0, f32=True))
        s(self, "shininess", _number("material.shininess", self.shininess, 0.0, 1e6, lo_open=True))
        s(
            self,
            "specular_color",
            _vector("material.specular_color", self.specular_color, 3, 0.0, f32=True),
        )

    @property
    def has_specular(self) -> bool:
        """Whether this material can show a highlight at all (ks > 0 and Cs not black)."""
        return self.specular > 0.0 and max(self.specular_color) > 0.0


@dataclass(frozen=True)
class Light:
    """A directional, point or spot light.

    Parameters
    ----------
    type : {"directional", "point", "spot"}
        A directional light shines along ``direction`` everywhere; a point light from
        ``position``; a spot light from ``position`` along ``direction``, within a cone
        (glTF's ``KHR_lights_punctual``, see :mod:`glshade.scene.spot`).
    direction : (3,) float
        Where a directional or spot light travels (so ``(-1, -1, -1)``, the default,
        comes from the upper right front); any non-zero length. Ignored by point lights.
    position : (3,) float
        A point or spot light's position in world units. Ignored by directional lights.
    inner_angle, outer_angle : float
        A spot light's cone: half-angles from its axis in degrees, ``0 <= inner < outer
        <= 90``; fully lit inside ``inner_angle``, dark outside ``outer_angle``, glTF's
        smooth falloff between (defaults 0 and 45, glTF's). Ignored by other lights.
    attenuation : {"none", "inverse-square"}
        A spot light's distance falloff: none (the default, as for point lights) or
        1 / d² with d in world units (glTF's physical falloff).
    range : float or None
        A spot light's range (> 0, world units): glTF's window
        ``clamp(1 - (d / range)^4, 0, 1)`` multiplies it; None (default) for none.
    color : (3,) float
        Linear RGB, each >= 0.
    intensity : float
        >= 0; ``Il = color × intensity`` (SPEC §3).

    Raises
    ------
    SceneError
        An unknown type, a zero direction, a negative or non-finite value, or a
        ``color × intensity`` beyond float32, naming the key (``light.direction``).

    Examples
    --------
    >>> import glshade
    >>> glshade.Light("point", position=(2, 2, 3), intensity=0.5).radiance
    array([0.5, 0.5, 0.5])
    >>> glshade.Light(direction=(-1, -1, -1)).to_light  # unit, from the surface to the light
    array([0.57735027, 0.57735027, 0.57735027])
    >>> glshade.Light(direction=(0, 0, 0))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: light.direction = [0.0, 0.0, 0.0] has zero length; ...
    """

    type: str = "directional"
    direction: tuple[float, float, float] = (-1.0, -1.0, -1.0)
    position: tuple[float, float, float] = (0.0, 0.0, 5.0)
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    inner_angle: float = 0.0
    outer_angle: float = 45.0
    attenuation: str = "none"
    range: float | None = None

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "type", _choice("light.type", self.type, LIGHT_TYPES))
        s(self, "inner_angle", _number("light.inner_angle", self.inner_angle))
        s(self, "outer_angle", _number("light.outer_angle", self.outer_angle))
        s(self, "attenuation", _choice("light.attenuation", self.attenuation, ATTENUATIONS))
        if self.range is not None:
            s(self, "range", _number("light.range", self.range, 0.0, lo_open=True, f32=True))
        if self.type == "spot":
            spot.check_cone(self.inner_angle, self.outer_angle)
        elif self.attenuation != "none" or self.range is not None:
            raise SceneError(
                f"light.attenuation and light.range apply to spot lights only, not to a "
                f'{self.type} light; remove them or use type = "spot"'
            )
        s(self, "direction", _vector("light.direction", self.direction, 3))
        s(self, "position", _vector("light.position", self.position, 3))
        s(self, "color", _vector("light.color", self.color, 3, 0.0, f32=True))
        s(self, "intensity", _number("light.intensity", self.intensity, 0.0, f32=True))
        radiance = max(self.color) * self.intensity
        if radiance > FLOAT32_MAX:
            raise SceneError(
                f"light.color × light.intensity = {radiance:.4g} is beyond the float32 range "
                f"(±{FLOAT32_MAX:.4g}) the GPU shades in; lower the intensity"
            )
        if self.type != "point" and not scaled_norm(np.asarray(self.direction)) > 0.0:
            raise SceneError(
                f"light.direction = {list(self.direction)!r} has zero length; "
                "give the direction the light travels, e.g. [-1, -1, -1]"
            )

    @property
    def radiance(self) -> np.ndarray:
        """(3,) float64: colour x intensity (Il of SPEC §3)."""
        return np.asarray(self.color, dtype=np.float64) * self.intensity

    @property
    def to_light(self) -> np.ndarray:
        """(3,) float64 unit L of a directional light (surface towards the light)."""
        return -unit(np.asarray(self.direction, dtype=np.float64))

    @property
    def axis(self) -> np.ndarray:
        """(3,) float64 unit ``direction``: a spot light's axis, where it travels."""
        return unit(np.asarray(self.direction, dtype=np.float64))


#: The calibration fields of a :class:`Camera` (pixels at the render size).
INTRINSICS = ("fx", "fy", "cx", "cy")


@dataclass(frozen=True)
class Camera:
    """A look-at camera: perspective with ``fov`` (degrees, vertical; 40 when nothing
    else is given) or with a calibration ``fx, fy, cx, cy``, or orthographic with
    ``height`` (world units).

    The calibration is in pixels of the render size: x right, y down, measured from the
    image's top-left corner, so the pixel of row i and column j has its centre at
    (j + 0.5, i + 0.5) and ``cx = w / 2`` is the middle of the image (nerfstudio's reading;
    :func:`glshade.scene.poses.from_opencv` converts OpenCV's integer-centred pixels). A
    point at camera coordinates (x, y, z) (x right, y down, z forward) lands at
    ``(fx x / z + cx, fy y / z + cy)``. ``fov`` and the calibration exclude each other;
    with a calibration ``fov`` is None.

    A scene with ``camera=None`` is framed automatically instead (a perspective camera on
    the +z axis of the scene's bounding sphere, fov 40°).

    Parameters
    ----------
    projection : {"perspective", "orthographic"}
    eye, target : (3,) float
        Where the camera is and what it looks at; they must differ.
    up : (3,) float
        Any vector across the view direction (not parallel to it).
    fov : float or None
        Perspective: the vertical field of view in degrees, in (0, 179]; 40 unless a
        calibration is given.
    height : float
        Orthographic: the vertical extent of the view in world units, > 0.
    fx, fy, cx, cy : float or None
        Perspective: the calibration, in pixels of the render size (all four or none).
    near, far : float or None
        Clip planes, > 0 with ``far > near``; None takes them from the scene's bounding
        sphere. A ``near`` in front of the whole scene is moved up to it; one that clips
        the scene must keep ``near / far >= 1e-5``.

    Raises
    ------
    SceneError
        An unknown projection, a value out of range, ``eye == target``, a zero ``up`` or
        one parallel to the view, naming the key (``camera.up``).

    Examples
    --------
    >>> import glshade
    >>> camera = glshade.Camera("perspective", eye=(3, 1, 3), target=(0, 0, 0), fov=30)
    >>> camera.forward  # unit, from the eye towards the target
    array([-0.6882472 , -0.22941573, -0.6882472 ])
    >>> glshade.Camera("orthographic", height=2.3).orthographic
    True
    >>> glshade.Camera(up=(0, 0, 1))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: camera.up = [0.0, 0.0, 1.0] is parallel to the view direction ...
    """

    projection: str = "perspective"
    eye: tuple[float, float, float] = (0.0, 0.0, 4.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float | None = None
    height: float = 2.5
    near: float | None = None
    far: float | None = None
    fx: float | None = None
    fy: float | None = None
    cx: float | None = None
    cy: float | None = None

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "projection", _choice("camera.projection", self.projection, PROJECTIONS))
        s(self, "eye", _vector("camera.eye", self.eye, 3))
        s(self, "target", _vector("camera.target", self.target, 3))
        s(self, "up", _vector("camera.up", self.up, 3))
        given = [k for k in INTRINSICS if getattr(self, k) is not None]
        if given:
            if len(given) < 4:
                missing = ", ".join(k for k in INTRINSICS if k not in given)
                raise SceneError(
                    f"camera.{given[0]} needs all of fx, fy, cx, cy (pixels at the render "
                    f"size); {missing} missing"
                )
            if self.projection != "perspective":
                raise SceneError(
                    "camera.fx, fy, cx, cy describe a perspective camera; remove them or "
                    'use projection = "perspective"'
                )
            if self.fov is not None:
                raise SceneError(
                    f"camera.fov = {self.fov!r} and camera.fx, fy, cx, cy exclude each other; "
                    "give the field of view or the calibration"
                )
            for k in ("fx", "fy"):
                s(self, k, _number(f"camera.{k}", getattr(self, k), 0.0, lo_open=True))
            for k in ("cx", "cy"):
                s(self, k, _number(f"camera.{k}", getattr(self, k)))
        else:
            fov = 40.0 if self.fov is None else self.fov
            s(self, "fov", _number("camera.fov", fov, 0.0, 179.0, lo_open=True))
        s(self, "height", _number("camera.height", self.height, 0.0, lo_open=True))
        if self.near is not None:
            s(self, "near", _number("camera.near", self.near, 0.0, lo_open=True))
        if self.far is not None:
            s(self, "far", _number("camera.far", self.far, 0.0, lo_open=True))
        if self.near is not None and self.far is not None and not self.far > self.near:
            raise SceneError(f"camera.far = {self.far} must be greater than near = {self.near}")
        fwd = self.forward
        if not np.any(fwd):
            raise SceneError(
                f"camera.eye = {list(self.eye)} equals camera.target; "
                "the camera needs a direction to look in"
            )
        up = unit(np.asarray(self.up))
        if not np.any(up):
            raise SceneError(f"camera.up = {list(self.up)} has zero length; use e.g. [0, 1, 0]")
        # both unit: |f × u| is the sine of their angle, the same at every scale
        if not np.linalg.norm(np.cross(fwd, up)) > 1e-12:
            raise SceneError(
                f"camera.up = {list(self.up)} is parallel to the view direction "
                f"{fwd.tolist()}; choose an up vector across it"
            )

    @property
    def forward(self) -> np.ndarray:
        """(3,) float64 unit viewing direction, eye towards target (0 when they are equal);
        formed after scaling both points by their max-abs, so that it has a direction at
        any finite scale (1e200 and 1e-300 included)."""
        e = np.asarray(self.eye, dtype=np.float64)
        t = np.asarray(self.target, dtype=np.float64)
        big = max(float(np.abs(e).max()), float(np.abs(t).max()))
        if big == 0.0:
            return np.zeros(3)
        return unit(t / big - e / big)

    @property
    def orthographic(self) -> bool:
        return self.projection == "orthographic"

    @property
    def calibrated(self) -> bool:
        """Whether the camera is given by ``fx, fy, cx, cy`` (else ``fov`` or ``height``)."""
        return self.fx is not None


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
    cull : {"none", "back"}
        Face culling; lighting is one-sided either way.
    controls : {"cpu", "gpu"}
        Where walia-singh's control values are formed: in float64 numpy (the default, the
        oracle's twin) or in the vertex stage from the keypoint normals (relights and
        camera moves are then uniforms only).
    highlight_culling, diffuse_culling : bool
        The paper's culling of highlight (and diffuse) work that cannot move an 8-bit
        pixel by half a step.
    specular_lut : bool
        Take ``x^n`` from a linear-filtered table of ``lut_size`` entries instead of ``pow``.
    lut_size : int
        2 to 16384.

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
        for name in ("highlight_culling", "diffuse_culling", "specular_lut"):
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
        """(n, 3) float64 every vertex a face uses, of all meshes."""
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
