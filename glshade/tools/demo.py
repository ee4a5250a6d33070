"""The built-in scenes of ``glshade demo``: the paper's Figures 3 and 4 as comparison grids.

* Figure 3 — the zigzag surface (8 triangles). Its interior vertex normals are all exactly
  (0, 0, 1), so Gouraud and Phong see a flat plane; Lee-Jen's biquadratic normals and
  Walia-Singh's biquadratic intensity show the zigzag.
* Figure 4 — the 136-triangle UV sphere (17 segments x 5 rings) under a highlight, compared
  against the exact-normal ``reference``.
"""

from __future__ import annotations

from pathlib import Path

from glshade.meshes import builtin
from glshade.scene.model import Camera, Light, Material, RenderSettings, Scene, SceneMesh

TILE = (256, 256)


def figure3_scene(size: tuple[int, int] = TILE, samples: int = 4) -> Scene:
    """The zigzag of the paper's Figure 3, seen obliquely, one light and a highlight."""
    return Scene(
        meshes=(
            SceneMesh(
                builtin("zigzag"),
                material=Material(
                    color=(0.85, 0.55, 0.3), ambient=0.08, diffuse=0.75, specular=0.4, shininess=20
                ),
            ),
        ),
        lights=(Light("directional", direction=(0.6, 0.35, -1.0)),),
        camera=Camera(
            "perspective", eye=(0.0, -4.2, 3.6), target=(0.0, 0.0, -0.1), up=(0.0, 0.0, 1.0), fov=42
        ),
        render=RenderSettings(size=size, samples=samples),
    )


def figure4_scene(size: tuple[int, int] = TILE, samples: int = 4) -> Scene:
    """The paper's 136-triangle sphere with a highlight, orthographic view."""
    return Scene(
        meshes=(
            SceneMesh(
                builtin("sphere", segments=17, rings=5),
                material=Material(
                    color=(0.25, 0.45, 0.85), ambient=0.08, diffuse=0.7, specular=0.6, shininess=30
                ),
            ),
        ),
        lights=(Light("directional", direction=(-1.0, -1.0, -1.6)),),
        camera=Camera(
            "orthographic",
            eye=(0.0, 0.0, 4.0),
            target=(0.0, 0.0, 0.0),
            up=(0.0, 1.0, 0.0),
            height=2.3,
        ),
        render=RenderSettings(size=size, samples=samples),
    )


def run_demo(
    out: Path,
    renderer,
    size: tuple[int, int] = TILE,
    samples: int = 4,
    progress: bool = True,
    gallery: bool = True,
) -> list[Path]:
    """Write figure3.png, figure4.png (and hard-cases.png) into ``out``; returns the paths."""
    from glshade.tools.compare import compare
    from glshade.tools.progress import Progress

    out = Path(out)
    # (file, scene, heat maps against, heat-map scale: None = the largest difference)
    jobs = [
        ("figure3.png", figure3_scene(size, samples), "lee-jen", None),
        ("figure4.png", figure4_scene(size, samples), "reference", 12 / 255),
    ]
    written = []
    with Progress(len(jobs) + int(gallery), "demo", enabled=progress) as bar:
        for name, scene, against, vmax in jobs:
            res = compare(scene, against=against, renderer=renderer, vmax=vmax)
            written.append(res.save(out / name))
            bar.update(label=name)
        if gallery:
            from glshade.tools.gallery import render_gallery

            written.append(render_gallery(renderer, out / "hard-cases.png"))
            bar.update(label="hard-cases.png")
    return [Path(p) for p in written]
