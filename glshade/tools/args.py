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


def parse_light(text: str) -> Light:
    """``directional:X,Y,Z[:INTENSITY]`` (direction the light travels) or
    ``point:X,Y,Z[:INTENSITY]`` (position)."""
    parts = text.split(":")
    kind = parts[0].strip().lower()
    kind = {"dir": "directional", "d": "directional", "p": "point"}.get(kind, kind)
    if kind not in ("directional", "point") or len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(
            f"light {text!r}: use directional:X,Y,Z[:INTENSITY] or point:X,Y,Z[:INTENSITY]"
        )
    try:
        xyz = tuple(float(v) for v in parts[1].split(","))
        intensity = float(parts[2]) if len(parts) == 3 else 1.0
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"light {text!r}: numbers expected ({exc})") from None
    if len(xyz) != 3:
        raise argparse.ArgumentTypeError(f"light {text!r}: give three coordinates X,Y,Z")
    try:
        if kind == "directional":
            return Light("directional", direction=xyz, intensity=intensity)
        return Light("point", position=xyz, intensity=intensity)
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
