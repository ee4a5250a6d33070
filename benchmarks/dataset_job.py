"""The dataset job as users run it: glshade batch beside a pyrender script, whole processes.

    benchmarks/peers-setup.sh                        # once: pyrender in .venv-peers
    .venv/bin/python benchmarks/dataset_job.py       # 200 views, 3 interleaved rounds
    .venv/bin/python benchmarks/dataset_job.py --views 50 --rounds 1
    .venv/bin/python benchmarks/dataset_job.py --base /work/main/.venv/bin/glshade \
        --also-workers 2                              # before/after, and 2 workers
    .venv/bin/python benchmarks/dataset_job.py --split --views 40   # where a view goes
    .venv/bin/python benchmarks/dataset_job.py --floor --views 40   # how near half it can be
    .venv/bin/python benchmarks/dataset_job.py --facing --views 30  # back faces on the host

The job: N views around a mesh at 256x256 with MSAA 4 on both sides, each view's colour
written as a PNG and its depth as a float ``.npy``. glshade runs as its command line does,
``glshade batch MESH --views N --size 256x256 --samples 4 --outputs color,depth:npy -o DIR``
(``--workers`` only where given: batch's own default otherwise); pyrender as the loop its
users write (load with trimesh, one ``OffscreenRenderer``, a pose per view, ``render`` ->
PIL PNG + ``np.save``), run by the
peers' interpreter (``--peers-python``, default ``.venv-peers/bin/python`` with
``PYOPENGL_PLATFORM=egl``). Two meshes: the shipped bunny (3 674 triangles) and the bunny
subdivided three times (235 136 triangles, written once as a PLY that both sides read).

Every run is a fresh process (after one untimed warm-up run of each glshade, and without
``PYTHONDONTWRITEBYTECODE``, see :func:`user_env`) timed wall-clock from the parent,
start-up, imports, file reads and writes included; the engines alternate within each
round (the order flips every round) and the report gives the median with the min-max of
the rounds, and glshade's wall time as a share of pyrender's median. ``--base`` adds
another glshade executable (the same job from another tree), ``--also-workers N`` this
glshade with ``--workers N`` and ``--also-extra OPTIONS`` this glshade with more batch
options (``--also-extra='--cull none'``) to the same rounds. A second table gives each
glshade's time after its last view: from the manifest's last record to the process's end.

``--floor`` runs instead, in this process, per mesh: the batch's views (``Worker.run_many``),
then the same prepared scene drawn with the raster floor (the MSAA-4 geometry with colour
writes off, no data pass) and the fragment floor (a constant colour), each per view — once
as the batch renders a mesh file (``cull = "auto"``) and once with ``--cull none`` — and
pyrender's job, whose loop times its views after the first inside its process: how near
half of pyrender's view glshade's floors are.

``--facing`` runs instead, in this process, the batch worker's views of the large mesh
(``--meshes small``: the bunny; the test's floor of triangles lowered to 0) in chunks that
alternate between back faces left out on the host (:mod:`glshade.gpu.facing`) and every
face sent to the GL, and prints per view the wall and the process's CPU time (both cores:
what two batch processes share), median (min-max) of ``--rounds`` chunks each, and the
main thread's CPU time (the vertex stage and the triangle setup run there).

``--split`` runs instead, in this process, the batch worker's own code on the large mesh
one view at a time with a timer around each step (the scene for the view, the camera move,
the draw with its data pass, the 8-bit colour pass and read, the depth read, the PNG and
``.npy`` writes) and prints the mean per view, then the same views through the batch's
own loop, whose writes overlap the next view's draw.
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
    t0 = None
    for k, eye in enumerate(fibonacci_eyes(centre, radius, views)):
        scene.set_pose(cam, look_at_c2w(eye, centre))
        color, depth = renderer.render(scene)
        Image.fromarray(color).save(Path(out) / f"{k:04d}.png")
        np.save(Path(out) / f"{k:04d}.depth.npy", depth)
        if k == 0:
            t0 = time.perf_counter()  # the views after the first: the loop's own pace
    if t0 is not None and views > 1:
        print(f"pyrender-view-seconds {(time.perf_counter() - t0) / (views - 1)}", file=sys.stderr)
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


class _Phases:
    """Seconds per named phase, from wrappers put around the functions of a view."""

    def __init__(self) -> None:
        self.seconds: dict[str, list[float]] = {}
        self._undo: list = []

    def wrap(self, owner, name: str, phase: str) -> None:
        fn = getattr(owner, name)

        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                self.seconds.setdefault(phase, []).append(time.perf_counter() - t0)

        setattr(owner, name, timed)
        self._undo.append((owner, name, fn))

    def undo(self) -> None:
        for owner, name, fn in reversed(self._undo):
            setattr(owner, name, fn)
        self._undo.clear()


def split(mesh: Path, views: int, size: int, extra: list[str]) -> None:
    """One process, the batch worker's own code, one view at a time (no overlap), each
    phase timed: where a view's wall time goes (mean ms over the views after the first);
    then the same views through ``Worker.run_many``, the batch's loop, whose writes
    overlap the next view's draw."""
    import numpy as np

    import glshade.imaging.outputs_io as oio
    from glshade.gpu import readback, renderer
    from glshade.gpu.renderer import Renderer
    from glshade.tools.batch import workers

    out = Path(tempfile.mkdtemp(prefix="glshade-split-"))
    try:
        args = batch_args(mesh, views, size, out, extra)

        jobs = plan_jobs(args)
        ph = _Phases()
        ph.wrap(workers, "build_scene", "scene for the view (Python)")
        ph.wrap(Renderer, "prepare", "prepare (first view)")
        ph.wrap(Renderer, "set_camera", "camera move")
        ph.wrap(Renderer, "draw", "draw (+ data pass), glFinish")
        ph.wrap(readback.Encoder8, "encode", "read: 8-bit colour pass + read")
        ph.wrap(renderer, "read_planes", "read: depth")
        ph.wrap(oio, "save_png8", "PNG encode + write (colour)")
        ph.wrap(np, "save", ".npy write (depth)")
        w = workers.Worker()
        walls = []
        try:
            for job in jobs:
                t0 = time.perf_counter()
                rec = w.run(job)
                walls.append(time.perf_counter() - t0)
                if rec["status"] != "ok":
                    raise SystemExit(f"dataset_job: {rec['error']}")
            ph.undo()
            t0 = time.perf_counter()  # the same views again as batch runs them: overlapped
            recs = w.run_many(jobs[1:])
            overlapped = (time.perf_counter() - t0) / len(recs)
        finally:
            w.release()
            ph.undo()
    finally:
        shutil.rmtree(out, ignore_errors=True)
    n = len(walls) - 1
    mean = sum(walls[1:]) / n
    print(f"{views} views of {mesh.name} at {size}x{size}, one at a time, mean ms per view")
    print("| phase | ms per view | share of the view |")
    print("| --- | ---: | ---: |")
    print(f"| first view, whole (load, prepare, compile) | {walls[0] * 1e3:.1f} | |")
    accounted = 0.0
    for phase, secs in ph.seconds.items():
        if "first" in phase:
            continue
        m = sum(secs[-n:]) / n
        accounted += m
        print(f"| {phase} | {m * 1e3:.2f} | {m / mean:.0%} |")
    rest = mean - accounted
    print(f"| the rest (records, Python) | {rest * 1e3:.2f} | {rest / mean:.0%} |")
    print(f"| a view after the first, whole | {mean * 1e3:.2f} | 100% |")
    print(
        f"| the same views as batch runs them (writes overlapped) | {overlapped * 1e3:.2f} | "
        f"{overlapped / mean:.0%} |"
    )


def floors(mesh: Path, views: int, size: int, peers_python: str, rounds: int) -> None:
    """How near the job can come to half of pyrender's time: per view, in-process, glshade's
    views as the batch runs them (also with every face drawn, and with colour only: no
    depth, so no single-sampled data pass), its raster floor (the same MSAA-4 geometry with
    colour writes off, no data pass) and fragment floor (a constant colour), against
    pyrender's own loop (the views after its first, timed inside its process)."""
    from glshade.tools.batch import workers

    out = Path(tempfile.mkdtemp(prefix="glshade-floor-"))
    env = user_env()
    try:
        runs = {}  # the batch's own culling (auto), every face drawn, and no data outputs
        colour_only = ", colour only (no depth: no data pass)"
        for label, extra in (
            ("", []),
            (", --cull none", ["--cull", "none"]),
            (colour_only, ["--outputs", "color"]),
        ):
            jobs = plan_jobs(batch_args(mesh, views, size, out / f"g{len(runs)}", extra))
            w = workers.Worker()
            w.run_many(jobs[:1])
            runs[label] = (w, jobs)
        got: dict[str, list[float]] = {}
        for _ in range(rounds):
            for label, (w, jobs) in runs.items():
                r, prepared = w.renderer, w._prepared[1]
                t0 = time.perf_counter()
                w.run_many(jobs[1:])
                got.setdefault(f"glshade batch, a view{label}", []).append(
                    (time.perf_counter() - t0) / (len(jobs) - 1)
                )
                for floor in ("raster", "fragment") if label != colour_only else ():
                    t0 = time.perf_counter()
                    for _ in jobs[1:]:
                        r.draw(prepared, floor=floor)
                    got.setdefault(f"glshade {floor} floor{label}", []).append(
                        (time.perf_counter() - t0) / (len(jobs) - 1)
                    )
            cmd = [peers_python, str(Path(__file__).resolve()), "--size", str(size)]
            cmd += ["--pyrender-job", str(mesh), str(views), str(out / "p")]
            done = subprocess.run(cmd, env=env, capture_output=True, text=True)
            line = [x for x in done.stderr.splitlines() if x.startswith("pyrender-view-seconds")]
            if done.returncode != 0 or not line:
                raise SystemExit(f"dataset_job: the pyrender job failed:\n{done.stderr[-2000:]}")
            got.setdefault("pyrender, a view", []).append(float(line[0].split()[1]))
        for w, _ in runs.values():
            w.release()
    finally:
        shutil.rmtree(out, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in got.items()}
    half = 0.5 * med["pyrender, a view"]
    print(f"{mesh.name}: {views} views at {size}x{size}, MSAA 4, ms per view after the first,")
    print(
        f"median (min-max) of {rounds} rounds; the target, half of pyrender's view: "
        f"{half * 1e3:.1f}"
    )
    print("| per view | ms | / pyrender's |")
    print("| --- | ---: | ---: |")
    for k, v in got.items():
        print(
            f"| {k} | {med[k] * 1e3:.1f} ({min(v) * 1e3:.1f}-{max(v) * 1e3:.1f}) | "
            f"{med[k] / med['pyrender, a view']:.2f} |"
        )


def plan_jobs(cli_args: list[str]) -> list:
    """The jobs ``glshade batch`` plans for its arguments ``cli_args`` (:func:`batch_args`):
    its views, size, samples, outputs, PNG level, controls and face culling."""
    from glshade.tools import batch
    from glshade.tools.cli import build_parser

    ns = build_parser().parse_args(cli_args)
    return batch.plan(
        batch.expand_inputs(ns.inputs),
        ns.out,
        views=ns.views,
        size=ns.size,
        samples=ns.samples,
        outputs=ns.outputs,
        compression=ns.png_compression,
        controls=ns.controls,
        cull=ns.cull,
    )


def batch_args(mesh: Path, views: int, size: int, out: Path, extra: list[str]) -> list[str]:
    """``glshade batch``'s arguments for the job (without the program name)."""
    return [
        "batch",
        str(mesh),
        "--views",
        str(views),
        "--size",
        f"{size}x{size}",
        "--samples",
        "4",
        "--outputs",
        "color,depth:npy",
        "-o",
        str(out),
        *extra,
    ]


def user_env() -> dict:
    """The environment the whole processes get: this one with ``PYOPENGL_PLATFORM=egl``,
    less ``PYTHONDONTWRITEBYTECODE``: a user's Python keeps the bytecode of what it imports
    (``__pycache__``), and a sandbox that forbids it makes every process compile every
    module of an editable checkout from source again (the peers' site-packages have theirs
    from the install). Each engine's warm-up run writes them."""
    env = dict(os.environ, PYOPENGL_PLATFORM="egl")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _workers(n: int | None) -> list[str]:
    """``--workers N``, or nothing: batch's own default."""
    return [] if n is None else ["--workers", str(n)]


def _timed(cmd: list[str], env: dict) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"dataset_job: {cmd[0]} failed:\n{done.stderr[-2000:]}")
    return wall


def _tail(folder: Path, ended: float) -> float:
    """Seconds from the last ``finished`` time in a batch's manifest (its last view's
    record) to ``ended``, the wall-clock time its process was seen to end: what the
    process spent after its last view (pool shutdown, poses file, exit)."""
    import datetime
    import json

    with open(folder / "manifest.jsonl", encoding="utf-8") as fh:
        last = max(datetime.datetime.fromisoformat(json.loads(x)["finished"]) for x in fh)
    return ended - last.timestamp()


def facing_ab(mesh: Path, views: int, size: int, rounds: int) -> None:
    """Per view, in this process: the batch's views with back faces left out on the host
    and with every face sent to the GL, in chunks of ``views`` alternating ``rounds``
    times; wall, process CPU and main-thread CPU ms."""
    from glshade.gpu import facing
    from glshade.tools.batch import workers

    out = Path(tempfile.mkdtemp(prefix="glshade-facing-"))
    got: dict[bool, list[tuple[float, float, float]]] = {True: [], False: []}
    least = facing.MIN_TRIANGLES
    facing.MIN_TRIANGLES = 0  # the test itself, on any mesh: the bunny too
    try:
        jobs = plan_jobs(batch_args(mesh, views + 1, size, out, []))
        w = workers.Worker()
        try:
            w.run(jobs[0])
            for _ in range(rounds):
                for on in (True, False):
                    facing.ENABLED = on
                    t0, c0, m0 = time.perf_counter(), time.process_time(), time.thread_time()
                    for job in jobs[1:]:
                        if w.run(job)["status"] != "ok":
                            raise SystemExit("dataset_job: a view failed")
                    n = len(jobs) - 1
                    got[on].append(
                        (
                            (time.perf_counter() - t0) / n,
                            (time.process_time() - c0) / n,
                            (time.thread_time() - m0) / n,
                        )
                    )
        finally:
            facing.ENABLED, facing.MIN_TRIANGLES = True, least
            w.release()
    finally:
        shutil.rmtree(out, ignore_errors=True)
    print(f"{mesh.name}: {views} views at {size}x{size}, MSAA 4, colour PNG + depth .npy,")
    print(f"ms per view, median (min-max) of {rounds} alternating chunks")
    print("| faces | wall | CPU, all threads | CPU, main thread |")
    print("| --- | ---: | ---: | ---: |")
    for on, label in ((True, "back faces left out on the host"), (False, "every face to the GL")):
        cells = []
        for k in range(3):
            v = [x[k] * 1e3 for x in got[on]]
            cells.append(f"{statistics.median(v):.1f} ({min(v):.1f}-{max(v):.1f})")
        print(f"| {label} | {' | '.join(cells)} |")
    for k, name in enumerate(("wall", "CPU")):
        a = statistics.median(x[k] for x in got[True])
        b = statistics.median(x[k] for x in got[False])
        print(f"{name}: {a / b:.3f} of every face's")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--views", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument(
        "--workers", type=int, help="glshade batch --workers (default: batch's own choice)"
    )
    ap.add_argument("--glshade", default=str(Path(sys.executable).parent / "glshade"))
    ap.add_argument("--peers-python", default=str(ROOT / ".venv-peers" / "bin" / "python"))
    ap.add_argument("--extra", default="", help="more glshade batch options, one string")
    ap.add_argument("--meshes", choices=("both", "small", "large"), default="both")
    ap.add_argument("--base", help="another glshade executable (a tree before a change)")
    ap.add_argument(
        "--also-workers",
        type=int,
        action="append",
        default=[],
        metavar="N",
        help="also time this glshade with --workers N (repeatable)",
    )
    ap.add_argument(
        "--also-extra",
        action="append",
        default=[],
        metavar="OPTIONS",
        help="also time this glshade with these batch options added, one string "
        "(repeatable; e.g. --also-extra='--cull none')",
    )
    ap.add_argument(
        "--split",
        action="store_true",
        help="in this process: split a view of the large mesh (--meshes small: the bunny) "
        "into its phases",
    )
    ap.add_argument(
        "--floor",
        action="store_true",
        help="in this process: glshade's view and draw floors against pyrender's own loop",
    )
    ap.add_argument(
        "--facing",
        action="store_true",
        help="in this process: the batch's views with back faces left out on the host "
        "against every face sent to the GL, alternating",
    )
    ap.add_argument(
        "--pyrender-job", nargs=3, metavar=("MESH", "VIEWS", "OUT"), help=argparse.SUPPRESS
    )
    args = ap.parse_args(argv)
    if args.pyrender_job:
        mesh, views, out = args.pyrender_job
        pyrender_job(mesh, int(views), out, args.size)
        return 0
    if args.facing:
        work = Path(tempfile.mkdtemp(prefix="glshade-dataset-job-"))
        try:
            mesh = BUNNY if args.meshes == "small" else large_mesh(work)
            facing_ab(mesh, args.views, args.size, args.rounds)
        finally:
            shutil.rmtree(work, ignore_errors=True)
        return 0
    if args.split:
        work = Path(tempfile.mkdtemp(prefix="glshade-dataset-job-"))
        try:
            mesh = BUNNY if args.meshes == "small" else large_mesh(work)
            split(mesh, args.views, args.size, args.extra.split())
        finally:
            shutil.rmtree(work, ignore_errors=True)
        return 0
    if not Path(args.peers_python).exists():
        ap.error(f"{args.peers_python} not found: run benchmarks/peers-setup.sh first")
    if args.floor:
        work = Path(tempfile.mkdtemp(prefix="glshade-dataset-job-"))
        try:
            if args.meshes in ("both", "small"):
                floors(BUNNY, args.views, args.size, args.peers_python, args.rounds)
            if args.meshes in ("both", "large"):
                floors(large_mesh(work), args.views, args.size, args.peers_python, args.rounds)
        finally:
            shutil.rmtree(work, ignore_errors=True)
        return 0
    env = user_env()
    work = Path(tempfile.mkdtemp(prefix="glshade-dataset-job-"))
    try:
        meshes = {}
        if args.meshes in ("both", "small"):
            meshes["bunny (3 674 triangles)"] = BUNNY
        if args.meshes in ("both", "large"):
            meshes["bunny x64 (235 136 triangles)"] = large_mesh(work)
        engines = {"glshade": (args.glshade, args.workers, "")}
        if args.base:
            engines["base glshade"] = (args.base, args.workers, "")
        for n in args.also_workers:
            engines[f"glshade --workers {n}"] = (args.glshade, n, "")
        for opts in args.also_extra:
            engines[f"glshade {opts}"] = (args.glshade, args.workers, opts)
        times: dict[tuple[str, str], list[float]] = {}
        tails: dict[tuple[str, str], list[float]] = {}
        for exe, workers, _ in engines.values():  # warm-up: bytecode, Mesa's cache
            cmd = [exe, *batch_args(BUNNY, 2, args.size, work / "warm", [])]
            _timed([*cmd, *_workers(workers), "-q", *args.extra.split()], env)
            shutil.rmtree(work / "warm")
        for r in range(args.rounds):
            for label, mesh in meshes.items():
                outs = {}
                order = []
                for k, (engine, (exe, workers, opts)) in enumerate(engines.items()):
                    outs[engine] = work / f"g{k}-{r}"
                    cmd = [exe, *batch_args(mesh, args.views, args.size, outs[engine], [])]
                    cmd += [*_workers(workers), "-q", *args.extra.split(), *opts.split()]
                    order.append((engine, cmd))
                outs["pyrender"] = work / f"p{r}"
                pyrender_cmd = [
                    args.peers_python,
                    str(Path(__file__).resolve()),
                    "--size",
                    str(args.size),
                    "--pyrender-job",
                    str(mesh),
                    str(args.views),
                    str(outs["pyrender"]),
                ]
                order.append(("pyrender", pyrender_cmd))
                for engine, cmd in order if r % 2 == 0 else order[::-1]:
                    wall = _timed(cmd, env)
                    times.setdefault((label, engine), []).append(wall)
                    if engine != "pyrender":
                        tail = _tail(outs[engine], time.time())
                        tails.setdefault((label, engine), []).append(tail)
                    print(f"  round {r + 1} {label} {engine}: {wall:.2f} s", file=sys.stderr)
                for engine, folder in outs.items():
                    pngs = len(list(folder.rglob("*.png")))
                    if pngs != args.views:
                        raise SystemExit(
                            f"dataset_job: {engine} wrote {pngs} PNGs, expected {args.views}"
                        )
                    shutil.rmtree(folder)
        print(
            f"{args.views} views at {args.size}x{args.size}, MSAA 4, colour PNG + depth .npy, "
            f"wall s per whole process, median (min-max) of {args.rounds} rounds"
        )
        names = [*engines, "pyrender"]
        print(
            "| mesh | "
            + " | ".join(names)
            + " | "
            + " | ".join(f"{e} / pyrender" for e in engines)
            + " |"
        )
        print("| --- |" + " ---: |" * (2 * len(names) - 1))
        for label in meshes:
            med = {e: statistics.median(times[(label, e)]) for e in names}
            cells = [
                f"{med[e]:.2f} ({min(times[(label, e)]):.2f}-{max(times[(label, e)]):.2f})"
                for e in names
            ]
            ratios = [f"{med[e] / med['pyrender']:.2f}" for e in engines]
            print(f"| {label} | " + " | ".join(cells + ratios) + " |")
        print("\nglshade after its last view: s from the manifest's last record to the end")
        print("of the process (pool shutdown, poses file, exit), median (min-max)")
        print("| mesh | " + " | ".join(engines) + " |")
        print("| --- |" + " ---: |" * len(engines))
        for label in meshes:
            cells = []
            for e in engines:
                v = tails[(label, e)]
                cells.append(f"{statistics.median(v):.3f} ({min(v):.3f}-{max(v):.3f})")
            print(f"| {label} | " + " | ".join(cells) + " |")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
