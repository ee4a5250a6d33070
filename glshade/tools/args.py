"""Parsers for the option values the commands share (``--size``, ``--light``, ``--param``).

A module of its own so that ``glshade.tools.cli`` and the subcommands it registers
(``batch``, ``bench``) can all use them without importing each other.
"""

from __future__ import annotations

import argparse

from glshade.errors import SceneError
from glshade.scene.model import Light


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` (or a single N for N x N) -> (width, height)."""
    parts = text.lower().split("x")
    try:
        if len(parts) == 1:
            n = int(parts[0])
            return (n, n)
        if len(parts) == 2:
            return (int(parts[0]), int(parts[1]))
    except ValueError:
        pass
    raise argparse.ArgumentTypeError(f"size {text!r} must be WxH, e.g. 512x512")


#: How ``--light`` is written, for the messages and the help texts.
LIGHT_SYNTAX = "directional:X,Y,Z[:I], point:X,Y,Z[:I] or spot:X,Y,Z:DX,DY,DZ:INNER,OUTER[:I]"


def parse_light(text: str) -> Light:
    """``directional:X,Y,Z[:INTENSITY]`` (direction the light travels),
    ``point:X,Y,Z[:INTENSITY]`` (position) or
    ``spot:X,Y,Z:DX,DY,DZ:INNER,OUTER[:INTENSITY]`` (position, the direction it shines,
    the cone's half-angles in degrees)."""
    parts = text.split(":")
    kind = parts[0].strip().lower()
    kind = {"dir": "directional", "d": "directional", "p": "point", "s": "spot"}.get(kind, kind)
    counts = (4, 5) if kind == "spot" else (2, 3)
    if kind not in ("directional", "point", "spot") or len(parts) not in counts:
        raise argparse.ArgumentTypeError(f"light {text!r}: use {LIGHT_SYNTAX}")

    def numbers(i: int, n: int, what: str) -> tuple[float, ...]:
        try:
            got = tuple(float(v) for v in parts[i].split(","))
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"light {text!r}: numbers expected ({exc})") from None
        if len(got) != n:
            raise argparse.ArgumentTypeError(f"light {text!r}: give {what}")
        return got

    x, y, z = numbers(1, 3, "three coordinates X,Y,Z")
    xyz = (x, y, z)
    intensity = numbers(len(parts) - 1, 1, "one intensity")[0] if len(parts) == counts[1] else 1.0
    try:
        if kind == "directional":
            return Light("directional", direction=xyz, intensity=intensity)
        if kind == "point":
            return Light("point", position=xyz, intensity=intensity)
        dx, dy, dz = numbers(2, 3, "three direction components DX,DY,DZ")
        axis = (dx, dy, dz)
        inner, outer = numbers(3, 2, "the cone's two half-angles INNER,OUTER in degrees")
        return Light(
            "spot",
            position=xyz,
            direction=axis,
            inner_angle=inner,
            outer_angle=outer,
            intensity=intensity,
        )
    except SceneError as exc:
        raise argparse.ArgumentTypeError(f"light {text!r}: {exc}") from None


def parse_param(text: str) -> tuple[str, object]:
    """``key=value`` for builtin mesh parameters; the value is an int, float or string."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"parameter {text!r} must be key=value, e.g. level=3")
    for cast in (int, float):
        try:
            return key, cast(value)
        except ValueError:
            pass
    return key, value
