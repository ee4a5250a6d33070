"""The dataset job as users run it: glshade batch beside a pyrender script, whole processes.

    benchmarks/peers-setup.sh                        # once: pyrender in .venv-peers
    .venv/bin/python benchmarks/dataset_job.py       # 200 views, 3 interleaved rounds
    .venv/bin/python benchmarks/dataset_job.py --views 50 --rounds 1

The job: N views around a mesh at 256x256 with MSAA 4 on both sides, each view's colour
written as a PNG and its depth as a float ``.npy``. glshade runs as its command line does,
``glshade batch MESH --views N --size 256x256 --samples 4 --outputs color,depth:npy -o DIR``
(``--workers`` as given, default 1); pyrender as the loop its users write (load with trimesh,
one ``OffscreenRenderer``, a pose per view, ``render`` -> PIL PNG + ``np.save``), run by the
peers' interpreter (``--peers-python``, default ``.venv-peers/bin/python`` with
``PYOPENGL_PLATFORM=egl``). Two meshes: the shipped bunny (3 674 triangles) and the bunny
subdivided three times (235 136 triangles, written once as a PLY that both sides read).

Every run is a fresh process timed wall-clock from the parent, start-up, imports, file
reads and writes included; the engines alternate within each round (the order flips every
round) and the report gives the median with the min-max of the rounds, and glshade's
wall time as a share of pyrender's median.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUNNY = ROOT / "examples" / "bunny.obj"
FOV = 40.0


def fibonacci_eyes(centre, radius: float, n: int):
    """``n`` eyes on a sphere around ``centre`` (Fibonacci lattice), far enough that a
    ``FOV``-degree camera frames the bounding sphere of ``radius``."""
    import numpy as np

    dist = radius / math.sin(math.radians(FOV) / 2) / 0.9
    k = np.arange(n) + 0.5
    y = 1.0 - 2.0 * k / n
    r = np.sqrt(np.maximum(0.0, 1.0 - y * y))
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    dirs = np.stack([r * np.cos(phi), y, r * np.sin(phi)], axis=1)
    return np.asarray(centre) + dist * dirs


def look_at_c2w(eye, target):
    """(4, 4) camera-to-world, OpenGL axes; up is +y unless the view is along it."""
    import numpy as np

    eye, target = np.asarray(eye, float), np.asarray(target, float)
    back = eye - target
    back /= np.linalg.norm(back)
    up = np.array([0.0, 1.0, 0.0]) if abs(back[1]) < 0.999 else np.array([0.0, 0.0, 1.0])
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, np.cross(back, right), back, eye
    return m


def pyrender_job(mesh_path: str, views: int, out: str, size: int) -> None:
    """The pyrender user's loop (runs in the peers' interpreter)."""
    import numpy as np
    import pyrender
    import trimesh
    from PIL import Image

    tm = trimesh.load(mesh_path, force="mesh", process=False)
    lo, hi = tm.vertices.min(axis=0), tm.vertices.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = float(np.linalg.norm(tm.vertices - centre, axis=1).max())
    scene = pyrender.Scene(ambient_light=np.full(3, 0.1))
    scene.add(pyrender.Mesh.from_trimesh(tm, smooth=True))
    # pyrender reads integer colours as 0-255: floats
    light = pyrender.DirectionalLight(color=np.ones(3, dtype=np.float64), intensity=3.0)
    scene.add(light, pose=look_at_c2w(centre + np.array([1.0, 1.0, 1.0]), centre))
    cam = scene.add(pyrender.PerspectiveCamera(yfov=math.radians(FOV)))
    renderer = pyrender.OffscreenRenderer(size, size)  # MSAA 4 by default
    Path(out).mkdir(parents=True, exist_ok=True)
    for k, eye in enumerate(fibonacci_eyes(centre, radius, views)):
        scene.set_pose(cam, look_at_c2w(eye, centre))
        color, depth = renderer.render(scene)
        Image.fromarray(color).save(Path(out) / f"{k:04d}.png")
        np.save(Path(out) / f"{k:04d}.depth.npy", depth)
    renderer.delete()


def large_mesh(folder: Path) -> Path:
    """The bunny subdivided three times (235 136 triangles), as a PLY."""
    import trimesh

    path = folder / "bunny-x64.ply"
    if not path.exists():
        tm = trimesh.load(BUNNY, force="mesh", process=False)
        for _ in range(3):
            tm = tm.subdivide()
        tm.export(path)
    return path


def _timed(cmd: list[str], env: dict) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"dataset_job: {cmd[0]} failed:\n{done.stderr[-2000:]}")
    return wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--views", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--workers", type=int, default=1, help="glshade batch --workers")
    ap.add_argument("--glshade", default=str(Path(sys.executable).parent / "glshade"))
    ap.add_argument("--peers-python", default=str(ROOT / ".venv-peers" / "bin" / "python"))
    ap.add_argument("--extra", default="", help="more glshade batch options, one string")
    ap.add_argument(
        "--pyrender-job", nargs=3, metavar=("MESH", "VIEWS", "OUT"), help=argparse.SUPPRESS
    )
    args = ap.parse_args(argv)
    if args.pyrender_job:
        mesh, views, out = args.pyrender_job
        pyrender_job(mesh, int(views), out, args.size)
        return 0
    if not Path(args.peers_python).exists():
        ap.error(f"{args.peers_python} not found: run benchmarks/peers-setup.sh first")
    env = dict(os.environ, PYOPENGL_PLATFORM="egl")
    work = Path(tempfile.mkdtemp(prefix="glshade-dataset-job-"))
    try:
        meshes = {
            "bunny (3 674 triangles)": BUNNY,
            "bunny x64 (235 136 triangles)": large_mesh(work),
        }
        times: dict[tuple[str, str], list[float]] = {}
        for r in range(args.rounds):
            for label, mesh in meshes.items():
                out_g, out_p = work / f"g{r}", work / f"p{r}"
                glshade_cmd = [
                    args.glshade,
                    "batch",
                    str(mesh),
                    "--views",
                    str(args.views),
                    "--size",
                    f"{args.size}x{args.size}",
                    "--samples",
                    "4",
                    "--outputs",
                    "color,depth:npy",
                    "-o",
                    str(out_g),
                    "--workers",
                    str(args.workers),
                    "-q",
                    *args.extra.split(),
                ]
                pyrender_cmd = [
                    args.peers_python,
                    str(Path(__file__).resolve()),
                    "--size",
                    str(args.size),
                    "--pyrender-job",
                    str(mesh),
                    str(args.views),
                    str(out_p),
                ]
                order = [("glshade", glshade_cmd), ("pyrender", pyrender_cmd)]
                for engine, cmd in order if r % 2 == 0 else order[::-1]:
                    wall = _timed(cmd, env)
                    times.setdefault((label, engine), []).append(wall)
                    print(f"  round {r + 1} {label} {engine}: {wall:.2f} s", file=sys.stderr)
                pngs = (len(list(out_g.rglob("*.png"))), len(list(out_p.glob("*.png"))))
                if pngs != (args.views, args.views):
                    raise SystemExit(
                        f"dataset_job: PNGs written {pngs}, expected {args.views} each"
                    )
                shutil.rmtree(out_g)
                shutil.rmtree(out_p)
        print(
            f"{args.views} views at {args.size}x{args.size}, MSAA 4, colour PNG + depth .npy, "
            f"wall s per whole process, median (min-max) of {args.rounds} rounds"
        )
        print("| mesh | glshade batch | pyrender script | glshade / pyrender |")
        print("| --- | ---: | ---: | ---: |")
        for label in meshes:
            g, p = times[(label, "glshade")], times[(label, "pyrender")]
            mg, mp = statistics.median(g), statistics.median(p)
            print(
                f"| {label} | {mg:.2f} ({min(g):.2f}-{max(g):.2f}) | "
                f"{mp:.2f} ({min(p):.2f}-{max(p):.2f}) | {mg / mp:.2f} |"
            )
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
