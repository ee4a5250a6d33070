"""How closely the numpy oracle's minified texture sampling matches the GPU's.

    python benchmarks/texture_lod.py                    # sizes 32, 48 and 64
    python benchmarks/texture_lod.py --sizes 48 --methods phong

Renders tests/data/BoxTextured.gltf (a 256² texture) small enough that the texture is
minified, under each minification filter, method, view and size, on the GPU and with
:func:`glshade.cpu.render`, and prints the largest difference (linear RGB) over the
pixels one in from the silhouette and off the triangle edges, its 99th percentile and
the share of pixels that differ by more than 1e-4, once with the oracle's level of
detail as the specification defines it (``LOD_RULE = "spec"``) and once with Mesa
llvmpipe's approximation (``"llvmpipe"``). With a nearest-texel filter a few pixels
whose coordinate falls on a texel boundary may take the neighbouring texel (ties).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy import ndimage

import glshade
from glshade import Camera, Light, RenderSettings, Scene, SceneMesh, cpu
from glshade.meshes import load_meshes
from glshade.meshes import texture as tex

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
VIEWS = {
    "ortho": Camera(
        "orthographic", eye=(1.5, 1.2, 2.0), target=(0, 0, 0), up=(0, 1, 0), height=2.0
    ),
    "persp-a": Camera("perspective", eye=(1.5, 1.2, 2.0), target=(0, 0, 0), up=(0, 1, 0), fov=50),
    "persp-b": Camera("perspective", eye=(2.5, 0.4, 1.0), target=(0, 0, 0), up=(0, 1, 0), fov=40),
}
FILTERS = (
    "LINEAR_MIPMAP_LINEAR",
    "NEAREST_MIPMAP_LINEAR",
    "LINEAR_MIPMAP_NEAREST",
    "NEAREST_MIPMAP_NEAREST",
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[32, 48, 64])
    ap.add_argument("--methods", nargs="+", default=["phong", "gouraud", "walia-singh"])
    args = ap.parse_args()
    renderer = glshade.Renderer()
    (part,) = load_meshes(DATA / "BoxTextured.gltf")
    errors: dict[tuple[str, str], list[np.ndarray]] = {}
    print(f"renderer: {renderer.limits.renderer}")
    for min_filter in FILTERS:
        mesh = replace(part, sampler=replace(part.sampler, min_filter=min_filter))
        for method in args.methods:
            for cam in VIEWS.values():
                for size in args.sizes:
                    scene = Scene(
                        (SceneMesh(mesh),),
                        (Light(direction=(-0.3, -0.4, -1.0)),),
                        cam,
                        RenderSettings(method=method, size=(size, size), samples=0),
                    )
                    got = renderer.render(scene)
                    for rule in tex.LOD_RULES:
                        tex.LOD_RULE = rule
                        oracle = cpu.render(scene)
                        inner = ndimage.binary_erosion(oracle.covered, iterations=1)
                        inner &= ~oracle.ambiguous & got.mask
                        err = np.abs(got.color[..., :3] - oracle.color[..., :3]).max(axis=-1)
                        errors.setdefault((min_filter, rule), []).append(err[inner])
                    tex.LOD_RULE = "spec"
    print(f"{'filter':24} {'rule':9} {'max |diff|':>10} {'p99':>9} {'> 1e-4':>8}")
    for (min_filter, rule), parts in errors.items():
        e = np.concatenate(parts)
        share = f"{100 * (e > 1e-4).mean():.1f}%"
        print(f"{min_filter:24} {rule:9} {e.max():10.3g} {np.percentile(e, 99):9.3g} {share:>8}")


if __name__ == "__main__":
    main()
