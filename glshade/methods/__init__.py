"""Shading methods as objects (SPEC §3, §6): one module and one GLSL file per method.

A method is a :class:`Method`: its name, what it needs (vertex normals, keypoints, the
surface position), its per-triangle numpy setup, its GLSL, and optionally its float64
numpy evaluation for the oracle. The registry (:mod:`.registry`) holds the built-in
methods, the entry-point group ``glshade.methods`` and those given to
:func:`register_method`; every place that takes a method name asks it.

The public API a method module needs: :class:`Method`, :class:`SetupArgs`,
:class:`Shading` (all from here) and :func:`register_method`. docs/methods.md walks through
writing one.
"""

from glshade.methods.base import Method, SetupArgs, Shading
from glshade.methods.lighting import BLINN_PHONG, LightingModel, ModelMaterial
from glshade.methods.registry import (
    GROUP,
    REFERENCE,
    MethodError,
    all_methods,
    check_name,
    get_method,
    method_names,
    reference_for,
    register_method,
    unregister_method,
)

__all__ = [
    "BLINN_PHONG",
    "GROUP",
    "REFERENCE",
    "LightingModel",
    "Method",
    "MethodError",
    "ModelMaterial",
    "SetupArgs",
    "Shading",
    "all_methods",
    "check_name",
    "get_method",
    "method_names",
    "reference_for",
    "register_method",
    "unregister_method",
]
