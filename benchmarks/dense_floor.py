"""Walia-Singh's error floor on dense spheres, with and without highlight culling.

    python benchmarks/dense_floor.py [--size 1024] [--segments 512,1024]

Renders UV spheres whose triangles are smaller than a pixel with walia-singh, lee-jen and
phong (``samples = 0``, one directional light, perspective) and prints each method's RMSE
and worst pixel against the exact-normal ``reference``, in 8-bit steps, over the pixels both
cover. walia-singh is rendered twice: with highlight culling (the default: a culled
specular term may move a pixel by less than half a step, SPEC §3) and without, where it
equals unnormalized Lee-Jen. The numbers are errors, not timings: they do not depend on
the machine's load.
"""

from __future__ import annotations

import argparse

import numpy as np

import glshade
from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=1024, help="square image size (default 1024)")
    p.add_argument("--segments", default="512,1024", help="sphere segments (rings = half)")
    args = p.parse_args()
    mat = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.7, specular=0.5, shininess=16)
    cam = Camera("perspective", eye=(0.4, 0.3, 4.0), target=(0, 0, 0), up=(0, 1, 0), fov=32)
    light = (Light(direction=(-1, -0.8, -2)),)
    runs = [
        ("walia-singh", {}),
        ("walia-singh", {"highlight_culling": False}),
        ("lee-jen", {}),
        ("phong", {}),
    ]
    print("| triangles | method | RMSE (steps) | worst pixel (steps) |")
    print("| ---: | --- | ---: | ---: |")
    with glshade.Renderer() as r:
        for seg in (int(s) for s in args.segments.split(",")):
            mesh = glshade.builtin("sphere", segments=seg, rings=seg // 2)

            def scene(method, extra, mesh=mesh):
                settings = RenderSettings(
                    method=method, size=(args.size, args.size), samples=0, **extra
                )
                return Scene((SceneMesh(mesh, material=mat),), light, cam, settings)

            ref = r.render(scene("reference", {}))
            for method, extra in runs:
                img = r.render(scene(method, extra))
                both = img.mask & ref.mask
                err = np.abs(img.color[..., :3] - ref.color[..., :3]).max(axis=-1)[both] * 255
                label = method + (" (no culling)" if extra else "")
                rmse = np.sqrt(np.mean(err**2))
                print(f"| {len(mesh.faces):,} | {label} | {rmse:.4f} | {err.max():.3f} |")


if __name__ == "__main__":
    main()
