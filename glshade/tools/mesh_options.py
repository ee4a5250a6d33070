"""The CLI's repeatable ``--mesh FILE`` and the ``--translate/--rotate/--scale`` after each.

``args.mesh`` becomes a list of ``{"file": FILE, "translate": (x, y, z), ...}``, one per
``--mesh``, each placement flag applying to the ``--mesh`` just before it. A negative first
number needs the ``=`` form (``--translate=-2,0,0``): argparse reads ``-2,0,0`` as a flag.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from glshade.errors import SceneError
from glshade.scene.model import SceneMesh


class MeshAction(argparse.Action):
    """``--mesh FILE``, repeatable: each adds ``{"file": FILE}`` to ``args.mesh``."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        entries = list(getattr(namespace, self.dest, None) or [])
        entries.append({"file": values})
        setattr(namespace, self.dest, entries)


class PlaceAction(argparse.Action):
    """``--translate/--rotate/--scale``: numbers for the ``--mesh`` given just before."""

    sizes = {"translate": (3,), "rotate": (4,), "scale": (1, 3)}

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: str | Sequence[Any] | None,
        option_string: str | None = None,
    ) -> None:
        assert isinstance(values, str)  # nargs=None: one string, never a list
        entries = getattr(namespace, "mesh", None)
        if not entries:
            parser.error(f"{option_string} must follow the --mesh FILE it places")
        key = self.dest
        try:
            numbers = [float(x) for x in values.split(",")]
        except ValueError:
            parser.error(f"{option_string} {values!r}: comma-separated numbers expected")
        if len(numbers) not in self.sizes[key]:
            shown = " or ".join(str(n) for n in self.sizes[key])
            parser.error(f"{option_string} {values!r}: give {shown} numbers")
        if key in entries[-1]:
            parser.error(f"{option_string} given twice for --mesh {entries[-1]['file']}")
        entries[-1][key] = numbers[0] if len(numbers) == 1 else tuple(numbers)


def add_placement_arguments(p: argparse.ArgumentParser) -> None:
    """The three placement flags (the ``--mesh`` flag itself takes ``action=MeshAction``)."""
    for flag, metavar, what in (
        ("--translate", "X,Y,Z", "move the --mesh before it (--translate=-1,0,0)"),
        ("--rotate", "AX,AY,AZ,DEG", "turn the --mesh before it about an axis (degrees)"),
        ("--scale", "S|SX,SY,SZ", "scale the --mesh before it (> 0)"),
    ):
        p.add_argument(flag, action=PlaceAction, metavar=metavar, help=what)


def mesh_items(entries: list[dict]) -> tuple[SceneMesh, ...]:
    """The scene meshes of the ``--mesh`` entries (one per part of each file)."""
    from glshade.meshes import load_meshes

    out = []
    for entry in entries:
        place = {k: v for k, v in entry.items() if k != "file"}
        try:
            out += [SceneMesh(part, **place) for part in load_meshes(entry["file"])]
        except SceneError as exc:
            message = str(exc).replace("meshes.", "--")
            raise SceneError(f"--mesh {entry['file']}: {message}") from None
    return tuple(out)
