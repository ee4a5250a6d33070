"""Lighting models: the function of (N, L, V, light, material) a method lights with.

Every method lights through one lighting model, :attr:`glshade.Method.lighting_model`; the
default is :data:`BLINN_PHONG`, SPEC §3's ``kd Cm max(0, N.L) + ks Cs (d > 0) max(0,
N.H)^n``, compiled from ``shaders/lighting.glsl`` exactly as it always was. A method may
bring its own (a view-dependent diffuse, a microfacet specular): a
:class:`LightingModel` names a GLSL file defining

.. code-block:: glsl

    vec3 lighting_model(vec3 N, vec3 L, vec3 V, int light, Material m)

(the reflected radiance of light ``light`` per unit of its radiance; the framework adds the
ambient ``Cm ka`` and multiplies by the light's radiance and, for a spot light, its cone
factor) and its float64 numpy twin, ``evaluate(N, L, V, light, material) -> (..., 3)``,
for the oracle. The same model then lights the method's ``reference``
(:func:`glshade.methods.registry.reference_for`): its errors are measured against that
model on the exact normals, not against the stock one.

Nothing here imports the rest of glshade (the method base class imports this module).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

#: the GLSL function a lighting model's file defines, and its parameters
GLSL_SIGNATURE = "vec3 lighting_model(vec3 N, vec3 L, vec3 V, int light, Material m)"
#: |L + V| below which H is undefined and the stock specular term is 0 (lighting.glsl)
HALF_EPS = 1e-6


@dataclass(frozen=True)
class ModelMaterial:
    """The material a lighting model's numpy ``evaluate`` reads (the GLSL ``Material``).

    Attributes
    ----------
    color : (3,) or (n, 3) float64
        Cm: the material colour, per pixel where vertex colours or a texture vary it.
    ambient, diffuse, specular, shininess : float
        ka, kd, ks and n (ks is 0 in a matte variant, as the GLSL struct's).
    specular_color : (3,) float64
        Cs.
    """

    color: np.ndarray
    ambient: float
    diffuse: float
    specular: float
    shininess: float
    specular_color: np.ndarray

    @classmethod
    def of(cls, material, color=None) -> ModelMaterial:
        """From a :class:`glshade.Material` (``color``: a per-pixel Cm instead of its own);
        ks is 0 where the material has no highlight, as the shader's matte variant."""
        cm = np.asarray(material.color if color is None else color, dtype=np.float64)
        return cls(
            color=cm,
            ambient=float(material.ambient),
            diffuse=float(material.diffuse),
            specular=float(material.specular) if material.has_specular else 0.0,
            shininess=float(material.shininess),
            specular_color=np.asarray(material.specular_color, dtype=np.float64),
        )


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...k,...k->...", a, b)


def blinn_phong(N: np.ndarray, L: np.ndarray, V: np.ndarray, light, m: ModelMaterial) -> np.ndarray:
    """SPEC §3's term of one light: ``kd Cm d + ks Cs s`` (float64).

    Parameters
    ----------
    N, L, V : (..., 3) float64
        Unit normal, and unit vectors to the light and to the eye.
    light : glshade.Light
        Not read (the framework multiplies by its radiance and cone).
    m : ModelMaterial

    Returns
    -------
    (..., 3) float64
        ``d = clamp(N.L, 0, 1)``, ``s = (d > 0) clamp(N.H, 0, 1)^n`` (0 where ``|L + V|``
        is below 1e-6), as ``blinn_phong`` in ``shaders/model.glsl`` and
        :func:`glshade.cpu.lighting`.
    """
    d = np.clip(_dot(N, L), 0.0, 1.0)
    out = m.diffuse * d[..., None] * m.color
    if m.specular > 0.0:
        h = L + V
        hl = np.linalg.norm(h, axis=-1)
        H = h / np.where(hl > HALF_EPS, hl, 1.0)[..., None]
        x = np.clip(_dot(N, H), 0.0, 1.0)
        s = np.where((d > 0) & (hl > HALF_EPS), x**m.shininess, 0.0)
        out = out + m.specular * s[..., None] * m.specular_color
    return out


@dataclass(frozen=True)
class LightingModel:
    """A lighting model a method declares (:attr:`glshade.Method.lighting_model`).

    Parameters
    ----------
    name : str
        Lower-case letters, digits and ``-``; the method's reference with this model is
        the method ``reference-<name>``.
    glsl : str
        The GLSL file defining ``vec3 lighting_model(vec3 N, vec3 L, vec3 V, int light,
        Material m)`` (read from ``package``); empty for :data:`BLINN_PHONG`, the shared
        model of ``shaders/lighting.glsl``.
    evaluate : callable or None
        ``evaluate(N, L, V, light, material) -> (..., 3) float64``: the numpy twin (N, L,
        V (..., 3) unit vectors, ``light`` a :class:`glshade.Light`, ``material`` a
        :class:`ModelMaterial`), for the oracle (:mod:`glshade.cpu`).
    package : str or None
        Where ``glsl`` lives (default: the package of the method declaring the model).
    defines : mapping
        Defines the model's GLSL reads (compiled into the method's programs and its
        reference's; give them a prefix of the model's own).
    """

    name: str
    glsl: str = ""
    evaluate: Callable | None = None
    package: str | None = None
    defines: Mapping[str, object] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def stock(self) -> bool:
        """The shared model of ``shaders/lighting.glsl`` (no file of its own)."""
        return not self.glsl

    @property
    def glsl_name(self) -> str:
        """How compiler messages name the model's file: ``<package>/<glsl>``."""
        return f"{self.package}/{self.glsl}" if self.glsl else "shaders/lighting.glsl"

    def check(self, owner: str) -> None:
        """A ValueError naming ``owner`` (the method) where the model is malformed."""
        if not isinstance(self.name, str) or not re.fullmatch(r"[a-z][a-z0-9-]*", self.name):
            raise ValueError(
                f"{owner}: lighting model name {self.name!r} must be lower-case letters, "
                "digits and '-'"
            )
        if not isinstance(self.glsl, str):
            raise ValueError(f"{owner}: lighting model glsl = {self.glsl!r}; use a file name")
        if self.evaluate is not None and not callable(self.evaluate):
            raise ValueError(
                f"{owner}: lighting model evaluate = {self.evaluate!r}; use a function"
            )
        if not isinstance(self.defines, Mapping):
            raise ValueError(f"{owner}: lighting model defines = {self.defines!r}; use a dict")


#: SPEC §3's model, every method's unless it declares its own
BLINN_PHONG = LightingModel(name="blinn-phong", evaluate=blinn_phong)
