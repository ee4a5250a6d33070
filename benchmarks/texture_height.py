"""A mesh whose per-triangle texture outgrows GL_MAX_TEXTURE_SIZE rows, rendered for real.

    python benchmarks/texture_height.py                 # 1 408 000 triangles, 16 lights
    python benchmarks/texture_height.py --segments 200 --rings 100

walia-singh with 16 specular directional lights keeps 48 RGBA32F texels per triangle in
rows of 4096: past 16384 rows (llvmpipe's GL_MAX_TEXTURE_SIZE), about 1.4M triangles, one
texture cannot hold them, and the draw is split into calls over triangle ranges. Prints
the triangle count, the number of draw calls, whether the covered pixels show more than
the ambient colour (they showed only it before the split), the wall time and the peak RSS.
Needs about 4 GB of memory at the default size.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

import glshade
from glshade import Light, Material, RenderSettings, Scene, SceneMesh, builtin


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, default=1000)
    ap.add_argument("--rings", type=int, default=705)
    ap.add_argument("--size", type=int, default=64)
    args = ap.parse_args()
    mesh = builtin("sphere", segments=args.segments, rings=args.rings)
    lights = tuple(
        Light("directional", direction=(-1.0, -0.1 * i, -1.0), intensity=0.1) for i in range(16)
    )
    settings = RenderSettings(method="walia-singh", size=(args.size, args.size), samples=0)
    scene = Scene((SceneMesh(mesh),), lights=lights, render=settings)
    t0 = time.perf_counter()
    with glshade.Renderer() as r, r.prepare(scene) as prepared:
        r.draw(prepared)
        res = r.read(prepared)
        d = prepared.stats().draws[0]
        calls = d.draw_calls
        rows = r.limits.max_texture_size
    seconds = time.perf_counter() - t0
    mat = Material()
    ambient = np.asarray(mat.color) * mat.ambient
    lit = res.color[res.mask][:, :3]
    print(f"triangles {len(mesh.faces)}, texture path {d.texture_path}, draw calls {calls} "
          f"(GL_MAX_TEXTURE_SIZE {rows})")  # fmt: skip
    print(f"covered {int(res.mask.sum())} px, brightest {float(lit.max()):.3f}, "
          f"ambient only {bool(np.allclose(lit, ambient, atol=1e-6))}")  # fmt: skip
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    print(f"{seconds:.1f} s, peak RSS {peak:.1f} GB")


if __name__ == "__main__":
    main()
