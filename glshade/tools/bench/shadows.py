"""The ``shadows`` sweep of ``glshade bench --only shadows``: what shadow maps cost and how
far they are from the ray-cast oracle, per light type and map size.

Per row (one light type, one map size), a torus on a ground plane lit by that light:

- ``frame_ms_off``: the frame without shadows; ``frame_ms_on``: with the map looked up (the
  lights still: the map stays); ``frame_ms_moving``: the map drawn again every frame (the
  lights moved), all medians of interleaved rounds at the bench's size;
- ``err_max``: the largest colour error against :func:`glshade.cpu.render` (visibility by
  ray casting) at the pixels whose ray-cast visibility is the same as that of every pixel
  within 3 pixels (away from the filtered edge), and ``edge_share``: the share of covered
  pixels more than half an 8-bit step off anywhere (the filtered edge itself), at
  :data:`ORACLE_SIZE`.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import replace

import numpy as np

from glshade.scene.lighting import Light
from glshade.scene.model import Camera, RenderSettings, Scene, SceneMesh

#: The oracle's image side (numpy ray casting: pixels x triangles).
ORACLE_SIZE = 96
#: Map sizes of a full and a quick run.
MAP_SIZES, QUICK_MAP_SIZES = (1024, 2048, 4096), (512, 2048)
LIGHTS = {
    "directional": Light(direction=(0.7, -1.0, 0.4), shadows=True),
    "spot": Light(
        "spot",
        position=(-1.5, 3.5, 1.5),
        direction=(1.5, -3.5, -1.5),
        outer_angle=35,
        shadows=True,
    ),  # fmt: skip
    "point": Light("point", position=(-1.0, 2.5, 1.0), shadows=True),
}
CAMERA = Camera("perspective", eye=(2.5, 3.5, 4.5), target=(0, 0, 0), fov=40)


def shadow_scene(light: Light, size: int, map_size: int, method: str, mesh: str) -> Scene:
    """A torus (or ``mesh``, a builtin) on a ground plane under ``light``."""
    from glshade.meshes import builtin

    settings = RenderSettings(
        method=method, size=(size, size), samples=0, ground=True, shadow_map_size=map_size
    )
    return Scene((SceneMesh(builtin(mesh)),), (light,), CAMERA, settings)


def _steady(mask: np.ndarray, vis: np.ndarray, radius: int = 3) -> np.ndarray:
    """Covered pixels whose visibility equals that of every pixel within ``radius``."""
    v = np.where(mask, vis, -1.0)
    pad = np.pad(v, radius, mode="edge")
    h, w = v.shape
    ok = mask.copy()
    for dy in range(2 * radius + 1):
        for dx in range(2 * radius + 1):
            ok &= pad[dy : dy + h, dx : dx + w] == v
    return ok


def oracle_error(renderer, scene: Scene) -> tuple[float, float]:
    """(largest error away from the filtered edge, share of covered pixels off by more
    than half an 8-bit step) of ``scene`` against the ray-cast oracle."""
    from glshade import cpu
    from glshade.geometry import raycast
    from glshade.scene.ground import with_ground

    gpu = renderer.render(scene)
    oracle = cpu.render(scene)
    full = with_ground(scene)
    tris = np.concatenate([m.mesh.vertices[m.mesh.faces] for m in full.meshes])
    t_min = cpu.SHADOW_EPS * float(np.linalg.norm(np.ptp(tris.reshape(-1, 3), axis=0)))
    pts = np.einsum("hwk,hwkc->hwc", oracle.bary, tris[np.maximum(oracle.tri, 0)])
    vis = raycast.visibility(scene.lights[0], pts, tris, t_min)
    both = oracle.covered & gpu.mask & ~oracle.ambiguous
    err = np.abs(gpu.color[..., :3] - oracle.color[..., :3]).max(axis=-1)
    steady = _steady(both, vis)
    far = float(err[steady].max()) if steady.any() else float("nan")
    return far, float((err[both] > 0.5 / 255).mean())


def _moving_ms(renderer, prepared, rounds: int) -> float:
    """Median frame time with the shadow maps drawn again before each frame."""
    ts = []
    for _ in range(rounds):
        prepared.shadows.dirty = True
        t = time.perf_counter()
        renderer.draw(prepared, frames=1, finish=True)
        ts.append((time.perf_counter() - t) * 1e3)
    return statistics.median(ts)


def sweep_shadows(bench, method: str = "walia-singh", mesh: str = "torus") -> list[dict]:
    """One row per light type and map size (see the module's docstring)."""
    from glshade.tools.bench.timing import frame_times

    r, cfg = bench.r, bench.cfg
    sizes = QUICK_MAP_SIZES if cfg.rounds <= QUICK_ROUNDS else MAP_SIZES
    rows = []
    for kind, light in LIGHTS.items():
        for map_size in sizes:
            bench.step(f"shadows {kind} {map_size}")
            on = shadow_scene(light, cfg.size, map_size, method, mesh)
            off = replace(on, lights=(replace(light, shadows=False),))
            with r.prepare(on) as p_on, r.prepare(off) as p_off:
                t_off, t_on = frame_times(r, [p_off, p_on], cfg.rounds, cfg.frames)
                moving = _moving_ms(r, p_on, cfg.rounds)
                triangles = p_on.triangles
            far, edge = oracle_error(r, shadow_scene(light, ORACLE_SIZE, map_size, method, mesh))
            rows.append(
                {
                    "light": kind,
                    "map_size": map_size,
                    "method": method,
                    "size": cfg.size,
                    "triangles": triangles,
                    "frame_ms_off": t_off["frame_ms"],
                    "frame_ms_on": t_on["frame_ms"],
                    "frame_ms_moving": moving,
                    "err_max": far,
                    "edge_share": edge,
                }
            )
    return rows


#: A quick run's rounds (glshade.tools.bench.config.QUICK) or fewer: the quick map sizes.
QUICK_ROUNDS = 3
