"""Where pn-triangles' and bishop-weimer's errors come from, against phong.

    python benchmarks/literature_errors.py [--size 256] [--segments 16,64,256]

Renders UV spheres (``segments`` around, half as many rings) with phong, pn-triangles and
bishop-weimer, shiny and matte, under a perspective and an orthographic eye, and prints
each method's RMSE against the exact-normal ``reference`` in 8-bit steps (the largest
channel difference per pixel, over the pixels both cover, as the bench measures it). Then
the PN edge normal of an S-shaped edge (z = sin x from -1 to 1) beside the linear rule's
and the true normal at the edge's midpoint. Errors, not timings: they do not depend on the
machine's load.
"""

from __future__ import annotations

import argparse

import numpy as np

import glshade
from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh
from glshade.methods.pn_triangles import edge_normals

METHODS = ("phong", "pn-triangles", "bishop-weimer")


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=256, help="square image size (default 256)")
    p.add_argument("--segments", default="16,64,256", help="sphere segments (rings = half)")
    args = p.parse_args()
    cams = {
        "perspective": Camera("perspective", eye=(0, 0, 3.2), fov=40.0),
        "orthographic": Camera("orthographic", eye=(0, 0, 3.2), height=2.2),
    }
    mats = {"shiny": Material(), "matte": Material(specular=0.0)}
    r = glshade.Renderer()
    print(f"{'triangles':>9} {'camera':12} {'material':8} " + " ".join(f"{m:>13}" for m in METHODS))
    for seg in (int(s) for s in args.segments.split(",")):
        mesh = glshade.builtin("sphere", segments=seg, rings=seg // 2)
        for cname, cam in cams.items():
            for mname, mat in mats.items():
                settings = RenderSettings(method="reference", size=(args.size,) * 2, samples=0)
                scene = Scene((SceneMesh(mesh, material=mat),), (Light(direction=(-1, -1, -1)),),
                              cam, settings)  # fmt: skip
                ref = r.render(scene)
                errs = []
                for m in METHODS:
                    img = r.render(scene.with_render(method=m))
                    both = img.mask & ref.mask
                    d = np.abs(img.color - ref.color)[both][:, :3].max(axis=1)
                    errs.append(255 * float(np.sqrt(np.mean(d**2))))
                n = len(mesh.faces)
                print(f"{n:9d} {cname:12} {mname:8} " + " ".join(f"{e:13.3f}" for e in errs))
    # an S-shaped edge: equal end normals, the chord steeper than either
    n = _unit([-np.cos(1.0), 0.0, 1.0])
    tri = np.array([[[-1, 0, -np.sin(1.0)], [1, 0, np.sin(1.0)], [0, 1, 0]]])
    pn = edge_normals(tri, np.array([[n, n, [0, 0, 1.0]]]), np.array([[0, 0, 1.0]]))[0, 2]
    print("z = sin x, x from -1 to 1, the normal at the edge's midpoint:")
    print(f"  pn-triangles (N0 + N1 + n_01) / 4: {np.round(_unit(2 * n + pn), 3)}")
    print(f"  linear normalize(N0 + N1):         {np.round(n, 3)}")
    print(f"  true:                              {np.round(_unit([-1.0, 0, 1.0]), 3)}")


if __name__ == "__main__":
    main()
