"""Spot lights: the cone of glTF's ``KHR_lights_punctual`` and its optional distance
falloff, in float64 numpy (the oracle's and the uniforms' one formula).

A spot light shines from ``position`` along ``direction`` (where the light travels). A
surface point p sees it at the angle θ between the axis and ``p - position``; with
``cd = cos θ`` the light's diffuse and specular terms are multiplied by

    scale  = 1 / max(0.001, cos(inner) - cos(outer))
    offset = -cos(outer) * scale
    cone   = clamp(cd * scale + offset, 0, 1)^2

so 1 inside ``inner_angle``, 0 from ``outer_angle`` out, and glTF's smooth falloff between
(the formula the KHR extension gives as its reference implementation). ``attenuation =
"inverse-square"`` multiplies by 1 / d² (d in world units), and a ``range`` by the KHR
window ``clamp(1 - (d / range)^4, 0, 1)``; both are off by default, as glshade's point
lights have no distance falloff either (SPEC §3: Il = colour × intensity).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Protocol

import numpy as np

from glshade.errors import SceneError


class Light(Protocol):
    """What this module reads of a :class:`glshade.scene.model.Light` (which imports this
    module: a protocol keeps the imports one way)."""

    @property
    def type(self) -> str: ...
    @property
    def position(self) -> tuple[float, float, float]: ...
    @property
    def direction(self) -> tuple[float, float, float]: ...
    @property
    def inner_angle(self) -> float: ...
    @property
    def outer_angle(self) -> float: ...
    @property
    def attenuation(self) -> str: ...
    @property
    def range(self) -> float | None: ...
    @property
    def axis(self) -> np.ndarray: ...


#: ``Light.attenuation`` values.
ATTENUATIONS = ("none", "inverse-square")
#: glTF's floor on cos(inner) - cos(outer).
MIN_COS_SPAN = 0.001


def check_cone(inner: float, outer: float) -> None:
    """Refuse a cone outside ``0 <= inner < outer <= 90`` (degrees), naming the key."""
    if not 0.0 <= inner < 90.0:
        raise SceneError(
            f"light.inner_angle = {inner:g} must be in [0, 90) degrees (a half-angle from "
            "the spot's axis)"
        )
    if not 0.0 < outer <= 90.0:
        raise SceneError(
            f"light.outer_angle = {outer:g} must be in (0, 90] degrees (a half-angle from "
            "the spot's axis)"
        )
    if not inner < outer:
        raise SceneError(
            f"light.inner_angle = {inner:g} must be smaller than light.outer_angle = "
            f"{outer:g}; the falloff lies between them"
        )


def cone(inner: float, outer: float) -> tuple[float, float]:
    """(scale, offset) of the KHR cone for half-angles in degrees: the factor is
    ``clamp(cd * scale + offset, 0, 1)^2`` with cd the cosine from the axis."""
    ci, co = math.cos(math.radians(inner)), math.cos(math.radians(outer))
    scale = 1.0 / max(MIN_COS_SPAN, ci - co)
    return scale, -co * scale


def cone_factor(light: Light, points: np.ndarray) -> np.ndarray:
    """The cone factor of a spot light at world points (..., 3) float64 -> (...) float64
    (0 at the light's own position)."""
    v = np.asarray(points, dtype=np.float64) - np.asarray(light.position, dtype=np.float64)
    dist = np.sqrt(np.einsum("...k,...k->...", v, v))
    axis = np.asarray(light.direction, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    cd = np.einsum("...k,k->...", v, axis) / np.where(dist > 0, dist, 1.0)
    scale, offset = cone(light.inner_angle, light.outer_angle)
    return np.clip(cd * scale + offset, 0.0, 1.0) ** 2


def distance_factor(light: Light, points: np.ndarray) -> np.ndarray | float:
    """The distance falloff of a spot light at world points (..., 3): 1 / d² with
    ``attenuation = "inverse-square"`` (0 at d = 0), times the KHR range window."""
    if light.attenuation == "none" and light.range is None:
        return 1.0
    v = np.asarray(points, dtype=np.float64) - np.asarray(light.position, dtype=np.float64)
    d2 = np.einsum("...k,...k->...", v, v)
    out = np.ones(d2.shape)
    if light.attenuation == "inverse-square":
        out = np.divide(1.0, d2, out=np.zeros(d2.shape), where=d2 > 0)
    if light.range is not None:
        out = out * np.clip(1.0 - (d2 / light.range**2) ** 2, 0.0, 1.0)
    return out


def light_factor(light: Light, points: np.ndarray) -> np.ndarray:
    """(...) float64: what multiplies a light's diffuse and specular terms at world points
    (..., 3): 1 for directional and point lights, cone × distance falloff for a spot light."""
    if light.type != "spot":
        return np.ones(np.shape(points)[:-1])
    return np.asarray(cone_factor(light, points) * distance_factor(light, points))


def falloff_uniform(light: Light, scale: float) -> tuple[float, float, float]:
    """The shader's (1 / range, inverse-square, 1 / scale²) of a spot light whose
    positions are in the frame ``(p - offset) / scale``: range in that frame (0: none),
    1.0 for an inverse-square falloff else 0.0, and what turns a squared frame distance
    into a squared world one's reciprocal factor."""
    inv_range = 0.0 if light.range is None else scale / light.range
    return (inv_range, float(light.attenuation == "inverse-square"), 1.0 / (scale * scale))


def uniforms(
    lights: Iterable[Light], to_frame: Callable[[object], np.ndarray], scale: float
) -> dict[str, np.ndarray]:
    """The shader's spot-light uniforms (``u_spot_pos``, ``u_spot_axis``, ``u_spot_cone``,
    ``u_spot_falloff``) of the spot lights among ``lights``, in their order; ``to_frame``
    maps a world point (3,) into the shader's frame ``(p - offset) / scale``. Empty when
    there is no spot light."""
    spots = [li for li in lights if li.type == "spot"]
    if not spots:
        return {}
    return {
        "u_spot_pos": np.stack([to_frame(li.position) for li in spots]),
        "u_spot_axis": np.stack([li.axis for li in spots]),
        "u_spot_cone": np.array([cone(li.inner_angle, li.outer_angle) for li in spots]),
        "u_spot_falloff": np.array([falloff_uniform(li, scale) for li in spots]),
    }
