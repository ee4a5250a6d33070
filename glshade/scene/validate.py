"""The value checks the scene's dataclasses share: each raises one
:class:`~glshade.errors.SceneError` naming the key, the value and what is allowed."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from glshade.errors import SceneError
from glshade.numeric import FLOAT32_MAX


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


def _flag(where: str, value: object) -> bool:
    if not isinstance(value, bool):
        raise SceneError(f"{where} = {value!r} must be true or false")
    return value
