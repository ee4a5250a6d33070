"""Uniform writing and the texture units: the leaf that binding, upload and readback share.

It imports nothing else of :mod:`glshade.gpu` but the limits, so the modules that set
uniforms (:mod:`~glshade.gpu.bind`, :mod:`~glshade.gpu.upload`,
:mod:`~glshade.gpu.readback`) depend on it and not on one another.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import numpy as np

from glshade.gpu import limits as gl_limits

if TYPE_CHECKING:
    import moderngl

#: Texture units: the specular lookup table, the texture path's per-triangle data and
#: flags (each chunk's, bound as it is drawn), and the mesh's base-colour texture.
UNIT_LUT, UNIT_TRI, UNIT_FLAGS, UNIT_BASE_COLOR = 0, 1, 2, 3


def uniform(prog: moderngl.Program, name: str) -> moderngl.Uniform:
    """``prog[name]`` as the plain uniform it is: glshade's shaders declare no uniform
    blocks, and names no attribute or varying this way (a KeyError if ``prog`` lacks it)."""
    return cast("moderngl.Uniform", prog[name])


def set_uniform(prog: moderngl.Program, name: str, value: Any) -> None:
    """Write a uniform if the program kept it (the compiler drops unused ones).

    An array is written as float32 bytes, refused (RenderError) when a value is beyond
    float32 (:func:`~glshade.gpu.limits.float32_uniform`); anything else is assigned as
    moderngl's ``Uniform.value``.
    """
    u = cast("moderngl.Uniform | None", prog.get(name, None))  # see uniform()
    if u is None:
        return
    if isinstance(value, np.ndarray):  # float64 maths: refused if beyond float32
        u.write(np.ascontiguousarray(gl_limits.float32_uniform(name, value)).tobytes())
    else:
        u.value = value
