"""Meshes: the builtin shapes, mesh files, and the hard-case catalogue (:mod:`.hard`)."""

from glshade.meshes import hard
from glshade.meshes.builtins import (
    BUILTINS,
    builtin,
    builtin_parameters,
    icosphere,
    sphere,
    torus,
    wave,
    zigzag,
)
from glshade.meshes.io import SUPPORTED_EXTENSIONS, load_mesh, load_meshes

__all__ = [
    "BUILTINS",
    "SUPPORTED_EXTENSIONS",
    "builtin",
    "builtin_parameters",
    "hard",
    "icosphere",
    "load_mesh",
    "load_meshes",
    "sphere",
    "torus",
    "wave",
    "zigzag",
]
