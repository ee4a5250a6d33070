"""The bench's sizes and scenes: the sweeps, the ``--quick`` and full sizes, the cameras,
lights and meshes every method renders alike."""

from __future__ import annotations

import math
from dataclasses import dataclass

from glshade.methods import registry

SWEEPS = (
    "tessellation",
    "lights",
    "options",
    "resolution",
    "setup",
    "highlights",
    "controls",
    "floor",
)
#: the sweeps of ``--mesh FILE``: that mesh's frame time, errors and relight per method, and
#: its numpy setup throughput
MESH_SWEEPS = ("mesh", "mesh-setup")
#: sweeps run only when ``--only`` names them (the numpy oracle's ray casting is slow)
OPT_IN_SWEEPS = ("shadows",)
#: the methods the option pairs compare (the per-pixel ones of SPEC §3)
PER_PIXEL = ("phong", "lee-jen", "walia-singh")
#: the setup sweep's rows when ``--methods`` is not given: (method, camera)
DEFAULT_SETUP_ROWS = (
    ("phong", "sphere"),
    ("lee-jen", "sphere"),
    ("walia-singh", "sphere"),
    ("walia-singh", "sphere-ortho"),
)
TARGETS = (1.0 / 255.0, 4.0 / 255.0)


def default_methods() -> tuple[str, ...]:
    """Every registered method (built-in first, then entry points and run-time ones)."""
    return registry.method_names()


@dataclass(frozen=True)
class Config:
    """Sizes of one bench run (``--quick`` or full)."""

    size: int
    rounds: int
    frames: int
    sphere_levels: tuple[int, ...]  # UV sphere segments (rings = segments // 2)
    wave_levels: tuple[int, ...]  # wave resolution (2 r^2 triangles)
    mid_sphere: int
    lights: tuple[int, ...]
    resolutions: tuple[int, ...]
    setup_segments: int  # sphere(segments, segments // 2 + 1): 2 s (s // 2) triangles
    setup_repeats: int
    relight_repeats: int
    controls_lights: tuple[int, ...] = (1, 4, 16)  # the controls sweep's light counts


FULL = Config(
    size=1024,
    rounds=5,
    frames=3,
    sphere_levels=(8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 362),
    wave_levels=(4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 181, 256),
    mid_sphere=96,
    lights=(1, 2, 4, 8),
    resolutions=(128, 256, 512, 1024),
    setup_segments=1000,
    setup_repeats=5,
    relight_repeats=9,
)
QUICK = Config(
    size=128,
    rounds=2,
    frames=1,
    sphere_levels=(8, 16, 32),
    wave_levels=(4, 8, 16),
    mid_sphere=16,
    lights=(1, 2, 4, 8),
    resolutions=(64, 128),
    setup_segments=100,
    setup_repeats=1,
    relight_repeats=2,
    controls_lights=(1, 4),
)


# -- scenes ------------------------------------------------------------------------------
def _cameras():
    from glshade.scene.model import Camera

    return {
        "sphere": Camera("perspective", eye=(0.0, 0.0, 3.2), fov=40.0),
        "sphere-ortho": Camera("orthographic", eye=(0.0, 0.0, 3.2), height=2.2),
        "wave": Camera("perspective", eye=(0.0, -2.1, 2.3), fov=42.0, up=(0.0, 0.0, 1.0)),
        "torus": Camera("perspective", eye=(0.0, 2.2, 2.4), fov=42.0),
        "icosphere": Camera("perspective", eye=(0.0, 0.0, 3.2), fov=40.0),
    }


KEY_LIGHT = (-1.0, -1.0, -1.0)


def _lights(n: int, intensity: float | None = None):
    """n directional lights spread over the front hemisphere (total intensity 1)."""
    from glshade.scene.model import Light

    if n == 1:
        return (Light(direction=KEY_LIGHT, intensity=intensity or 1.0),)
    out = []
    for i in range(n):
        a = 2.0 * math.pi * i / n + 0.3
        d = (-math.cos(a), -math.sin(a), -1.2)
        out.append(Light(direction=d, intensity=intensity or 1.0 / n))
    return tuple(out)


def _mesh(surface: str, level: int):
    from glshade.meshes import builtin

    if surface == "sphere":
        return builtin("sphere", segments=level, rings=max(2, level // 2))
    if surface == "wave":
        return builtin("wave", resolution=level, amplitude=0.25, frequency=3.0)
    if surface == "torus":
        return builtin("torus", segments=level, rings=max(3, level // 2))
    if surface == "icosphere":
        return builtin("icosphere", level=level)
    raise ValueError(surface)


def scene_for(mesh, method: str, size: int, camera, lights, material=None, **render):
    """A one-mesh bench scene shaded at pixel centres (``samples = 0``)."""
    from glshade.scene.model import Material, RenderSettings, Scene, SceneMesh

    mat = material if material is not None else Material()
    settings = RenderSettings(method=method, size=(size, size), samples=0, **render)
    return Scene((SceneMesh(mesh, material=mat),), tuple(lights), camera, settings)


def _mesh_million():
    """The 1M-triangle sphere of the setup sweep: 1000 segments x 501 rings."""
    from glshade.meshes import builtin

    return builtin("sphere", segments=1000, rings=501)
