"""The hard-case gallery: every case of :mod:`glshade.meshes.hard` under every method.

:func:`hard_case_scene` turns one :class:`~glshade.meshes.hard.HardCase` into a
:class:`~glshade.scene.model.Scene` (the case's overrides on top of the scene defaults), and
:func:`render_gallery` renders the whole catalogue into one labelled grid image, one row
per case and one column per method (``glshade demo`` writes it as ``hard-cases.png``).
Cases that must be refused (``expect = "error"``) get a dark red tile labelled with the
error class instead of an image.

Module import is light (numpy only); the GL context is the caller's renderer.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from glshade.errors import GlshadeError
from glshade.meshes.hard import HardCase, catalogue
from glshade.scene.model import METHODS, Camera, Light, Material, RenderSettings, Scene, SceneMesh

#: Tile of a case that is refused with an error (linear RGBA, opaque dark red).
ERROR_TILE = (0.12, 0.01, 0.01, 1.0)


def hard_case_scene(
    case: HardCase,
    method: str,
    size: tuple[int, int] = (96, 96),
    samples: int = 0,
) -> Scene:
    """The scene of one hard case, rendered with ``method``.

    Parameters
    ----------
    case : HardCase
        From :func:`glshade.meshes.hard.catalogue`.
    method : str
        One of :data:`glshade.scene.model.ALL_METHODS` (``reference`` only renders analytic
        builtins).
    size : (int, int)
        Width and height in pixels.
    samples : int
        MSAA samples; 0 shades every pixel at its centre (what the tests compare).

    Returns
    -------
    Scene
        One mesh with the case's material, its lights (the default light when it names
        none) and its camera (auto-framed when it has none).

    Raises
    ------
    SceneError
        For the cases whose settings are invalid (``case.expect == "error"``), naming the
        key (``light.direction``, ``material.shininess``).
    """
    lights = tuple(Light(**light) for light in case.lights) if case.lights else (Light(),)
    material = Material(**case.material)
    camera = Camera(**case.camera) if case.camera is not None else None
    w, h = size
    render = RenderSettings(method=method, size=(w, h), samples=samples)
    return Scene(
        meshes=(SceneMesh(case.mesh, material=material),),
        lights=lights,
        camera=camera,
        render=render,
    )


def _error_tile(size: tuple[int, int]) -> np.ndarray:
    w, h = size
    return np.broadcast_to(np.asarray(ERROR_TILE, dtype=np.float32), (h, w, 4)).copy()


def render_cases(
    renderer,
    cases: Sequence[HardCase] | None = None,
    methods: Sequence[str] = METHODS,
    size: tuple[int, int] = (96, 96),
    samples: int = 4,
    progress: bool = False,
) -> tuple[list[np.ndarray], list[str]]:
    """Render cases x methods; returns the tiles (row-major) and their labels.

    A tile is the render's linear RGBA, or :data:`ERROR_TILE` (label ``"SceneError"`` and
    so on) where building or rendering the scene raised a :class:`GlshadeError`.
    """
    from glshade.tools.progress import Progress

    cases = list(catalogue() if cases is None else cases)
    tiles: list[np.ndarray] = []
    labels: list[str] = []
    with Progress(len(cases) * len(methods), "hard cases", enabled=progress) as bar:
        for case in cases:
            for method in methods:
                try:
                    scene = hard_case_scene(case, method, size, samples)
                    tiles.append(renderer.render(scene).color)
                    labels.append(method)
                except GlshadeError as exc:
                    tiles.append(_error_tile(size))
                    labels.append(type(exc).__name__)
                bar.update(label=f"{case.name} {method}")
    return tiles, labels


def render_gallery(
    renderer,
    path: str | Path,
    methods: Sequence[str] = METHODS,
    size: tuple[int, int] = (96, 96),
    samples: int = 4,
    progress: bool = False,
) -> Path:
    """Render every hard case with every method into one labelled grid PNG.

    Parameters
    ----------
    renderer : glshade.Renderer
    path : str or Path
        Where to write the image (atomically; sRGB PNG, or ``.npy`` for the float grid).
    methods : sequence of str
        The columns, in order.
    size : (int, int)
        Tile width and height.
    samples : int
        MSAA samples per pixel (4 smooths the edges; 0 for exact pixel centres).
    progress : bool
        Draw a progress bar on stderr.

    Returns
    -------
    Path
        ``path``.
    """
    from glshade.imaging.grid import grid
    from glshade.imaging.save import save_image

    cases = catalogue()
    tiles, labels = render_cases(renderer, cases, methods, size, samples, progress)
    image = grid(tiles, labels, ncols=len(methods), row_titles=[c.name for c in cases])
    return save_image(path, image)
