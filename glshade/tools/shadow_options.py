"""``--shadows``, ``--shadow-map-size`` and ``--ground``: the shadow options the
commands share (``render``, ``compare``, ``batch``)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # ``glshade --help`` builds these options without importing numpy
    from glshade.scene.model import Scene


def add_shadow_arguments(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """Add the three options to a parser or argument group."""
    p.add_argument(
        "--shadows",
        action="store_true",
        help="every light casts shadows (a shadow map where something can occlude what it "
        "lights; see --explain)",
    )
    p.add_argument(
        "--shadow-map-size",
        type=int,
        metavar="N",
        help="texels along a shadow map's side (16 to 8192; default the scene's, else 2048)",
    )
    p.add_argument(
        "--ground",
        action="store_true",
        help="add a ground plane under the scene's bounding box that receives shadows",
    )


def apply_shadow_options(args: argparse.Namespace, scene: Scene) -> Scene:
    """``scene`` with the shadow options of ``args`` applied (each checked by the scene's
    own dataclasses: a bad value is a SceneError naming the key)."""
    from dataclasses import replace

    if getattr(args, "shadows", False):
        scene = replace(scene, lights=tuple(replace(li, shadows=True) for li in scene.lights))
    size = getattr(args, "shadow_map_size", None)
    if size is not None:
        scene = replace(scene, render=replace(scene.render, shadow_map_size=size))
    if getattr(args, "ground", False):
        scene = replace(scene, render=replace(scene.render, ground=True))
    return scene
