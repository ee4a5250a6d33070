"""The data outputs' pass under MSAA: the program less its colour shading against the
whole program, in one process, interleaved.

    .venv/bin/python benchmarks/data_pass.py
    .venv/bin/python benchmarks/data_pass.py --rounds 9 --methods walia-singh --outputs depth

With MSAA and any output besides colour (depth, normal, the mask...), a render draws the
mesh twice: the colour multisampled, then the data outputs single-sampled at the pixel
centres (``glshade.gpu.outputs``). That second pass draws with the draw's program compiled
with ``DATA_PASS`` (no colour shading: the compiler drops the method's lighting and the
varyings only it read). Here each case is drawn both ways — ``whole`` swaps in the
draw's own program for the data pass, as glshade drew before — and the frame (both
passes, ending in ``glFinish``) is timed, the two alternating within every round; the
outputs of both are compared array by array (they must be equal bit for bit). Meshes:
the shipped bunny (3 674 triangles) and the bunny subdivided three times (235 136), 256²,
a perspective camera, one light.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def meshes():
    import trimesh

    from glshade.meshes.mesh import Mesh

    tm = trimesh.load(ROOT / "examples" / "bunny.obj", force="mesh", process=False)
    yield Mesh(np.asarray(tm.vertices), np.asarray(tm.faces), name="bunny"), "bunny"
    for _ in range(3):
        tm = tm.subdivide()
    yield Mesh(np.asarray(tm.vertices), np.asarray(tm.faces), name="bunny x64"), "bunny x64"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--methods", default="walia-singh,lee-jen,phong,gouraud")
    ap.add_argument("--outputs", default="depth", help="besides color (default depth)")
    args = ap.parse_args(argv)
    import glshade
    from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh
    from glshade.gpu import outputs as outputs_mod

    lean = outputs_mod.data_pass_defines

    def whole(defines):
        return dict(defines)

    outs = f"color,{args.outputs}"
    print(
        f"{args.size}², MSAA {args.samples}, outputs {outs}: ms per frame (both passes), "
        f"median (min-max) of {args.rounds} rounds of {args.frames}"
    )
    print("| mesh | method | whole program | less its colour | ratio | outputs equal |")
    print("| --- | --- | ---: | ---: | ---: | --- |")
    cam = Camera("perspective", eye=(0.6, 0.8, 2.6), fov=40.0)
    light = (Light(direction=(-1.0, -1.0, -1.0)),)
    with glshade.Renderer() as r:
        for mesh, label in meshes():
            for method in args.methods.split(","):
                settings = RenderSettings(
                    method=method, size=(args.size, args.size), samples=args.samples
                )
                scene = Scene((SceneMesh(mesh, material=Material()),), light, cam, settings)
                with r.prepare(scene, outputs=outs) as p:
                    got = {}
                    for name, fn in (("whole", whole), ("lean", lean)):
                        outputs_mod.data_pass_defines = fn
                        r.draw(p)  # warm-up, compiles
                        res = r.read(p)
                        got[name] = {"depth": res.depth, **res.outputs}
                    same = all(
                        np.array_equal(got["whole"][k], got["lean"][k]) for k in got["whole"]
                    )
                    ts: dict[str, list[float]] = {"whole": [], "lean": []}
                    for k in range(args.rounds):
                        order = [("whole", whole), ("lean", lean)]
                        for name, fn in order if k % 2 == 0 else order[::-1]:
                            outputs_mod.data_pass_defines = fn
                            t = time.perf_counter()
                            r.draw(p, frames=args.frames)
                            ts[name].append((time.perf_counter() - t) / args.frames * 1e3)
                    outputs_mod.data_pass_defines = lean
                a, b = ts["whole"], ts["lean"]
                ma, mb = statistics.median(a), statistics.median(b)
                print(
                    f"| {label} | {method} | {ma:.1f} ({min(a):.1f}-{max(a):.1f}) | "
                    f"{mb:.1f} ({min(b):.1f}-{max(b):.1f}) | {mb / ma:.2f} | "
                    f"{'yes' if same else 'NO'} |",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
