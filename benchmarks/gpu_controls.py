"""Where walia-singh's time goes with numpy or GPU control values: the figures behind
``PER_PIXEL_RULE`` and the README's camera-move paragraph.

    python benchmarks/gpu_controls.py [--rounds 5] [--only corners,move,numpy]

- ``corners``: ``controls = "gpu"`` with the values formed at every corner against per
  pixel (``variant_overrides={"per_pixel": ...}``), frame time without MSAA, the two
  interleaved: the 1M-triangle sphere at 1024² and 256², the bunny at 256² and a
  4k-triangle sphere at 1024², with 1 and 4 lights.
- ``move``: a camera move on the 1M-triangle sphere at 1024², split into ``set_camera``,
  ``draw`` and ``read``: walia-singh with numpy and GPU control values and phong, with 4
  samples and without.
- ``numpy``: the numpy camera move's parts at 1M triangles, one call each (no block
  threads): ``eye_terms``, then the directional kernel with and without the diffuse rows.

Medians of ``--rounds`` runs, milliseconds, wall clock.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _median_ms(fn, rounds: int) -> float:
    ts = []
    for _ in range(rounds):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return 1e3 * statistics.median(ts)


def _scene(mesh, size, lights, camera=None, **render):
    from glshade.scene.model import RenderSettings, Scene, SceneMesh

    settings = RenderSettings(size=(size, size), **render)
    return Scene((SceneMesh(mesh),), lights, camera, settings)


def corners(r, rounds: int) -> None:
    from glshade.meshes import builtin, load_mesh
    from glshade.scene.model import Camera
    from glshade.tools.bench.measure import _lights

    million = builtin("sphere", segments=1000, rings=501)
    cam = Camera(eye=(0.0, 0.3, 3.2))
    cases = [
        ("sphere 1M", million, 1024, cam),
        ("sphere 1M", million, 256, cam),
        ("bunny", load_mesh(ROOT / "examples" / "bunny.obj"), 256, None),
        ("sphere 4k", builtin("sphere", segments=64, rings=32), 1024, cam),
    ]
    print("| mesh | triangles | size | lights | at the corners ms | per pixel ms |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name, mesh, size, camera in cases:
        for n in (1, 4):
            scene = _scene(mesh, size, _lights(n), camera, samples=0, controls="gpu")
            ps = [r.prepare(scene, variant_overrides={"per_pixel": v}) for v in (False, True)]
            try:
                for p in ps:
                    r.draw(p)
                samples: list[list[float]] = [[], []]
                for _ in range(rounds):
                    for i, p in enumerate(ps):
                        t = time.perf_counter()
                        r.draw(p, frames=2)
                        samples[i].append((time.perf_counter() - t) / 2)
            finally:
                for p in ps:
                    p.release()
            a, b = (1e3 * statistics.median(s) for s in samples)
            print(f"| {name} | {len(mesh.faces)} | {size}² | {n} | {a:.1f} | {b:.1f} |")


def move(r, rounds: int) -> None:
    from glshade.meshes import builtin
    from glshade.scene.model import Camera, Light

    mesh = builtin("sphere", segments=1000, rings=501)
    light = (Light(direction=(-1.0, -1.0, -1.0)),)
    eyes = [(3 * np.sin(a), 1.0, 3 * np.cos(a)) for a in np.linspace(0.0, 1.0, rounds + 1)]
    cams = [Camera(eye=e, fov=40.0) for e in eyes]
    print("| method | controls | samples | set_camera ms | draw ms | read ms |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for samples in (4, 0):
        for method, controls in (("walia-singh", "cpu"), ("walia-singh", "gpu"), ("phong", "cpu")):
            scene = _scene(
                mesh, 1024, light, cams[0], samples=samples, method=method, controls=controls
            )
            with r.prepare(scene) as p:
                r.set_camera(p, cams[0])  # the framing, computed on the first move
                r.draw(p)
                r.read(p)
                parts: list[list[float]] = [[], [], []]
                for cam in cams[1:]:
                    steps = (lambda c=cam: r.set_camera(p, c), lambda: r.draw(p), lambda: r.read(p))
                    for k, step in enumerate(steps):
                        parts[k].append(_median_ms(step, 1))
            cells = " | ".join(f"{statistics.median(x):.0f}" for x in parts)
            print(f"| {method} | {controls} | {samples} | {cells} |")


def numpy_parts(rounds: int) -> None:
    from glshade.geometry import controls, setup
    from glshade.meshes import builtin
    from glshade.scene.model import Camera, Light, RenderSettings, Scene, SceneMesh

    mesh = builtin("sphere", segments=1000, rings=501)
    scene = Scene(
        (SceneMesh(mesh),),
        (Light(direction=(-1.0, -1.0, -1.0)),),
        Camera(eye=(0.0, 1.0, 3.0)),
        RenderSettings(size=(1024, 1024)),
    )
    plan = setup.plan_scene(scene)
    geom = setup.geometry(plan.draws[0].item, plan.offset, True, plan.scale)
    kn = np.ascontiguousarray(geom.keypoints.transpose(2, 1, 0))  # (3, 6, m)
    corners_ = np.ascontiguousarray(geom.triangles.transpose(2, 1, 0))  # (3, 3, m)
    view = controls.view_of(plan.frame, plan.offset, plan.scale)
    terms = controls.eye_terms(kn, corners_, view)
    L = np.asarray(scene.lights[0].to_light)
    out = np.empty((12, kn.shape[2]))

    def kernel(diffuse: bool):
        return lambda: controls.directional_controls(
            kn, L, view, True, terms, out=out, diffuse=diffuse
        )

    rows = [
        (
            "eye terms (V and n.V at the six keypoints)",
            lambda: controls.eye_terms(kn, corners_, view),
        ),
        ("directional kernel, diffuse and specular rows", kernel(True)),
        ("directional kernel, specular rows only (a camera move)", kernel(False)),
    ]
    print(f"| one call each (no block threads), {kn.shape[2]} triangles | ms |")
    print("| --- | ---: |")
    for label, fn in rows:
        print(f"| {label} | {_median_ms(fn, rounds):.0f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--only", default="corners,move,numpy")
    args = ap.parse_args(argv)
    only = set(args.only.split(","))
    from glshade.gpu.renderer import Renderer

    with Renderer() as r:
        import os

        print(f"# {r.limits.renderer}, {os.cpu_count()} cores, medians of {args.rounds}\n")
        if "corners" in only:
            corners(r, args.rounds)
            print()
        if "move" in only:
            move(r, args.rounds)
            print()
    if "numpy" in only:
        numpy_parts(args.rounds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
