"""Materials and lights of a scene (SPEC §3, §8): frozen dataclasses that validate their
own values (:mod:`glshade.scene.validate`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import glshade.scene.spot as spot
from glshade.errors import SceneError
from glshade.numeric import FLOAT32_MAX, scaled_norm, unit
from glshade.scene.spot import ATTENUATIONS
from glshade.scene.validate import _choice, _flag, _number, _vector

LIGHT_TYPES = ("directional", "point", "spot")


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
    shadows : bool
        Cast shadows (SPEC §8): the light's diffuse and specular terms are multiplied by
        its visibility, from a shadow map made only where something in the scene can
        occlude what it lights (:mod:`glshade.geometry.shadowing`). Default False.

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
    shadows: bool = False

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "shadows", _flag("light.shadows", self.shadows))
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
