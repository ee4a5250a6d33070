"""Start-up: ``glshade --help`` and the first 1024² image of the bunny, whole processes,
beside pyrender's script for the same image.

    benchmarks/peers-setup.sh                         # once: pyrender in .venv-peers
    .venv/bin/python benchmarks/first_image.py        # 5 interleaved pairs
    .venv/bin/python benchmarks/first_image.py --pairs 9 --base /work/main/.venv/bin/glshade
    .venv/bin/python benchmarks/first_image.py --phases   # where glshade's first image goes

Every run is a fresh process timed wall-clock from this one. glshade runs as its users
type it, ``glshade render --mesh examples/bunny.obj --size 1024x1024 --samples 4 -o X.png``;
pyrender as the script its users write (trimesh load, a scene with a directional light and
a camera, one ``OffscreenRenderer(1024, 1024)`` with its default MSAA 4, ``render``, a PIL
PNG), run by the peers' interpreter (``--peers-python``, default ``.venv-peers/bin/python``
with ``PYOPENGL_PLATFORM=egl``). The engines alternate, the order flipped every pair; the
report gives medians, min-max and glshade's time as a share of pyrender's. ``--base``
adds another glshade (e.g. a tree before a change) to the same rounds;
``--no-shader-cache`` adds glshade with Mesa's on-disk shader cache off
(``MESA_SHADER_CACHE_DISABLE=true``), which tells what the cache across processes buys.

The runs get this environment without ``PYTHONDONTWRITEBYTECODE`` (see :func:`user_env`).

``--phases`` instead runs the first image in fresh glshade processes with a timer per
step (imports, GL context, mesh file, setup and program compile, draw, read, PNG write)
and prints the medians.
"""

from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dataset_job import user_env  # noqa: E402  (this folder is on sys.path: a script)

ROOT = Path(__file__).resolve().parent.parent
BUNNY = ROOT / "examples" / "bunny.obj"
SIZE = 1024

PHASES = """
import time
t = [time.perf_counter()]
import glshade
from glshade.gpu.renderer import Renderer
from glshade.imaging.outputs_io import write_outputs
t.append(time.perf_counter())
r = Renderer()
t.append(time.perf_counter())
mesh = glshade.load_mesh({mesh!r})
t.append(time.perf_counter())
p = r.prepare(glshade.from_mesh(mesh, size=({size}, {size}), samples=4))
t.append(time.perf_counter())
r.draw(p)
t.append(time.perf_counter())
res = r.read(p, color="srgb8")
t.append(time.perf_counter())
write_outputs(res, {out!r}, (("color", None),))
t.append(time.perf_counter())
print(" ".join(f"{{b - a:.6f}}" for a, b in zip(t, t[1:])))
"""
PHASE_NAMES = (
    "imports (glshade, numpy, moderngl)",
    "GL context",
    "mesh file",
    "setup + program compile",
    "first draw (shader JIT)",
    "8-bit read",
    "PNG write",
)


def pyrender_image(mesh_path: str, out: str, size: int) -> None:
    """The pyrender user's script for one image (runs in the peers' interpreter)."""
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
    light = np.eye(4)
    light[:3, :3] = [[0.7071, -0.4082, 0.5774], [0.0, 0.8165, 0.5774], [-0.7071, -0.4082, 0.5774]]
    scene.add(pyrender.DirectionalLight(color=np.ones(3), intensity=3.0), pose=light)
    cam = np.eye(4)
    cam[:3, 3] = centre + [0.0, 0.0, radius / math.sin(math.radians(20.0)) / 0.9]
    scene.add(pyrender.PerspectiveCamera(yfov=math.radians(40.0)), pose=cam)
    renderer = pyrender.OffscreenRenderer(size, size)  # MSAA 4 by default
    color, _ = renderer.render(scene)
    Image.fromarray(color).save(out)
    renderer.delete()


def _run(cmd: list[str], env: dict) -> tuple[float, str]:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"first_image: {' '.join(cmd[:2])} failed:\n{done.stderr[-2000:]}")
    return wall, done.stdout


def _report(times: dict[str, list[float]], against: str) -> None:
    ref = statistics.median(times[against])
    print(f"| run | median s | min-max s | / {against} |")
    print("| --- | ---: | ---: | ---: |")
    for name, t in times.items():
        m = statistics.median(t)
        print(f"| {name} | {m:.3f} | {min(t):.3f}-{max(t):.3f} | {m / ref:.2f} |")


def phases(args, env: dict, work: Path) -> None:
    python = str(Path(args.glshade).parent / "python")
    code = PHASES.format(mesh=str(BUNNY), size=SIZE, out=str(work / "p.png"))
    rows: list[list[float]] = []
    walls = []
    for _ in range(args.pairs):
        wall, out = _run([python, "-c", code], env)
        walls.append(wall)
        rows.append([float(x) for x in out.split()])
    print(f"glshade's first {SIZE}x{SIZE} MSAA-4 image of the bunny, one fresh process each, ")
    print(f"median of {args.pairs} (s)")
    print("| step | median s |")
    print("| --- | ---: |")
    for k, name in enumerate(PHASE_NAMES):
        print(f"| {name} | {statistics.median(r[k] for r in rows):.3f} |")
    print(
        f"| whole process (interpreter start and exit included) | {statistics.median(walls):.3f} |"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--glshade", default=str(Path(sys.executable).parent / "glshade"))
    ap.add_argument("--base", help="another glshade executable to time in the same rounds")
    ap.add_argument("--no-shader-cache", action="store_true", help="also: Mesa's cache off")
    ap.add_argument("--peers-python", default=str(ROOT / ".venv-peers" / "bin" / "python"))
    ap.add_argument("--phases", action="store_true", help="glshade's first image, by step")
    ap.add_argument("--pyrender-image", metavar="OUT", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.pyrender_image:
        pyrender_image(str(BUNNY), args.pyrender_image, SIZE)
        return 0
    env = user_env()
    with tempfile.TemporaryDirectory(prefix="glshade-first-image-") as tmp:
        work = Path(tmp)
        if args.phases:
            phases(args, env, work)
            return 0
        if not Path(args.peers_python).exists():
            ap.error(f"{args.peers_python} not found: run benchmarks/peers-setup.sh first")
        render = ["render", "--mesh", str(BUNNY), "--size", f"{SIZE}x{SIZE}", "--samples", "4"]
        runs: dict[str, tuple[list[str], dict]] = {
            "glshade --help": ([args.glshade, "--help"], env),
            "glshade render": ([args.glshade, *render, "-o", str(work / "g.png")], env),
            "pyrender script": (
                [args.peers_python, __file__, "--pyrender-image", str(work / "p.png")],
                env,
            ),
        }
        if args.base:
            runs["base glshade --help"] = ([args.base, "--help"], env)
            runs["base glshade render"] = ([args.base, *render, "-o", str(work / "b.png")], env)
        if args.no_shader_cache:
            off = dict(env, MESA_SHADER_CACHE_DISABLE="true")
            runs["glshade render, Mesa shader cache off"] = (
                [args.glshade, *render, "-o", str(work / "n.png")],
                off,
            )
        for cmd, e in runs.values():  # warm-up: page cache, Mesa's shader cache
            _run(cmd, e)
        times: dict[str, list[float]] = {name: [] for name in runs}
        order = list(runs)
        for k in range(args.pairs):
            for name in order if k % 2 == 0 else order[::-1]:
                cmd, e = runs[name]
                times[name].append(_run(cmd, e)[0])
        print(
            f"whole processes, {SIZE}x{SIZE} MSAA 4, the bunny (3 674 triangles), "
            f"{args.pairs} interleaved rounds"
        )
        _report(times, "pyrender script")
    return 0


if __name__ == "__main__":
    sys.exit(main())
