"""Numpy setup throughput: ``Renderer.prepare``'s numpy part, and walia-singh's camera move.

    python benchmarks/setup_speed.py                       # this tree
    python benchmarks/setup_speed.py --tree /work/main --tree .   # trees interleaved
    python benchmarks/setup_speed.py --rounds 3 --repeats 5 --sizes 100k,1M

For each mesh size (spheres of about 100k and 1M triangles) and case (phong; walia-singh
with numpy control values and with the GPU's, ``render.controls = "gpu"``, what mesh files
and batch get from 50k triangles on; a perspective eye and one directional light, the
bench's key light), it times :func:`glshade.geometry.setup.setup_draw` — everything
``Renderer.prepare`` does before its GL calls, less the planning: normals, keypoints,
per-triangle data written into the float32 upload arrays and the per-corner records — and,
for walia-singh with numpy control values, the numpy camera move (``eye_only`` relight
after an orbit step). It prints M triangles/s of the median of ``--repeats`` runs (wall
clock) and the median CPU seconds of the process (``time.process_time``: both cores), per
tree. ``--prepare`` times the whole ``Renderer.prepare`` instead (planning, numpy setup and
GL upload, each shown apart) on a renderer that has compiled the programs already, and the
first prepare, which compiles them, apart.

With several ``--tree``, every round runs one subprocess per tree in turn (each with
that tree's ``.venv/bin/python``), so the load of a shared machine falls on all of them
alike: compare the trees' figures as ratios within one run.

``--memory`` prints the peak RSS of one 1024² MSAA-4 render of a 1.32M-triangle sphere
(and pyrender's with ``--peers-python``); ``--phases`` prints, for the same render in this
tree, the RSS and its high-water mark (``VmRSS``, ``VmHWM`` of ``/proc/self/status``) at
each step's start and end: where the peak is reached. ``--calls`` times the draw of a
prepared 1.32M-triangle sphere in one call and in the software rasterizer's calls of
:data:`glshade.gpu.upload.SOFTWARE_CALL_TRIANGLES`, interleaved. ``--breakdown`` runs the
1M-triangle setups on one thread (``GLSHADE_THREADS=1``, ``OPENBLAS_NUM_THREADS=1``) and
prints the CPU seconds of each step, summed over its calls (medians of ``--repeats``; with
several ``--tree``, the trees interleaved for ``--rounds`` and the medians of those).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

SIZES = {"100k": 316, "1M": 1000}  # sphere(s, s // 2 + 1): 2 s (s // 2) triangles
METHODS = ("phong", "walia-singh")
#: (method, render.controls) of the setup rows: walia-singh with numpy control values and
#: with the GPU's (mesh files and batch pick "gpu" from 50k triangles on: "auto")
CASES = (("phong", None), ("walia-singh", "cpu"), ("walia-singh", "gpu"))


def _label(method: str, controls: str | None) -> str:
    return method if controls is None else f"{method} ({controls} controls)"


def _case_scene(mesh, method: str, controls: str | None):
    """The bench's scene of ``mesh`` for one of :data:`CASES` (perspective eye, one
    directional light)."""
    from glshade.scene.model import Camera
    from glshade.tools.bench.config import _lights, scene_for

    scene = scene_for(mesh, method, 64, Camera(eye=(0.0, 0.3, 3.2)), _lights(1))
    return scene if controls is None else scene.with_render(controls=controls)


def measure(sizes: list[str], repeats: int) -> list[dict]:
    """The figures of this process's glshade (one dict a size and method)."""
    import numpy as np

    from glshade.geometry import setup
    from glshade.meshes import builtin
    from glshade.scene.camera import resolve
    from glshade.scene.model import Camera

    rows = []
    for size in sizes:
        s = SIZES[size]
        mesh = builtin("sphere", segments=s, rings=s // 2 + 1)
        m = len(mesh.faces)
        for method, controls in CASES:
            scene = _case_scene(mesh, method, controls)
            plan = setup.plan_scene(scene)
            draw = plan.draws[0]
            setup.setup_draw(plan, draw)  # warm-up
            wall, cpu, faults = [], [], []
            for _ in range(repeats):
                f = _faults()
                t, c = time.perf_counter(), time.process_time()
                arrays = setup.setup_draw(plan, draw)
                wall.append(time.perf_counter() - t)
                cpu.append(time.process_time() - c)
                faults.append(_faults() - f)
                del arrays  # freeing is not part of the setup
            row = {
                "size": size,
                "triangles": m,
                "method": _label(method, controls),
                "setup_mtri_s": m / statistics.median(wall) / 1e6,
                "setup_cpu_s": statistics.median(cpu),
                "setup_faults": statistics.median(faults),
            }
            if controls == "cpu":  # with GPU control values a camera move is uniforms only
                arrays = setup.setup_draw(plan, draw)
                move = []
                for k in range(repeats + 1):
                    a = 0.2 * (k + 1)  # an orbit step about the y axis
                    eye = (3.2 * np.sin(a), 0.3, 3.2 * np.cos(a))
                    frame = resolve(Camera(eye=eye), scene.bounds, (64, 64), scene.points)
                    t = time.perf_counter()
                    setup.shading(
                        draw.variant,
                        arrays.geom,
                        plan.lights,
                        draw.item.material,
                        frame,
                        plan.offset,
                        out=arrays.staging.views,
                        cache=arrays.cache,
                        scale=plan.scale,
                        eye_only=True,
                    )
                    if k:  # the first fills the cache's diffuse counts
                        move.append(time.perf_counter() - t)
                row["move_ms"] = 1e3 * statistics.median(move)
                del arrays
            rows.append(row)
    return rows


def _faults() -> int:
    """Minor page faults of this process so far (first touches of fresh memory)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def peak_rss(method: str, segments: int = 1150) -> dict:
    """Peak RSS of one 1024² MSAA-4 render of sphere(segments, segments // 2 + 1) (1150:
    1.32M triangles) in this process, and the RSS once the mesh is built (MiB)."""
    import resource

    import glshade
    from glshade.meshes import builtin

    mesh = builtin("sphere", segments=segments, rings=segments // 2 + 1)
    scene = glshade.from_mesh(mesh, size=(1024, 1024), samples=4, method=method)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    glshade.Renderer().render(scene)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"method": method, "triangles": len(mesh.faces), "mesh_mib": before, "peak_mib": peak}


def _status() -> tuple[int, int]:
    """(VmRSS, VmHWM) of this process in MiB."""
    got = {}
    with open("/proc/self/status") as f:
        for line in f:
            key, _, value = line.partition(":")
            if key in ("VmRSS", "VmHWM"):
                got[key] = int(value.split()[0]) // 1024
    return got["VmRSS"], got["VmHWM"]


def peak_phases(method: str, segments: int = 1150) -> list:
    """:func:`peak_rss`'s render with (step, RSS MiB, high-water MiB) at the start and end
    of every step: the numpy geometry, the shading, the corner records, the release of the
    float64 arrays, the upload, the draw (to ``glFinish``) and the read."""
    import functools

    import glshade
    from glshade.geometry import setup
    from glshade.gpu import renderer, upload
    from glshade.meshes import builtin

    marks = [("start", *_status())]

    def timed(owner, name: str, finish: bool = False) -> None:
        real = getattr(owner, name)

        @functools.wraps(real)
        def step(*a, **k):
            marks.append((f"> {name}", *_status()))
            out = real(*a, **k)
            if finish:
                a[0].ctx.finish()
            marks.append((f"< {name}", *_status()))
            return out

        setattr(owner, name, step)

    for name in ("geometry", "shading", "corner_records", "forget_reuse"):
        timed(setup, name)
    timed(upload, "upload_draw")
    timed(renderer.Renderer, "draw", finish=True)
    timed(renderer.Renderer, "read")
    mesh = builtin("sphere", segments=segments, rings=segments // 2 + 1)
    scene = glshade.from_mesh(mesh, size=(1024, 1024), samples=4, method=method)
    marks.append(("mesh built", *_status()))
    glshade.Renderer().render(scene)
    marks.append(("end", *_status()))
    return marks


#: (module[:class], function) of the setup's steps that --breakdown times (a step missing
#: from a tree is left out of its figures)
STEPS = (
    ("glshade.geometry.setup", "geometry"),
    ("glshade.geometry.normals:CornerRows", "gather"),
    ("glshade.geometry.normals", "vertex_normals"),
    ("glshade.geometry.normals", "face_normals"),
    ("glshade.geometry.normals", "weld_faces"),
    ("glshade.geometry.keypoints", "midpoint_rows"),
    ("glshade.geometry.setup", "shading"),
    ("glshade.geometry.controls", "eye_terms"),
    ("glshade.geometry.controls", "directional_controls"),
    ("glshade.geometry.controls", "light_cull_bits"),
    ("glshade.methods.walia_singh:WaliaSingh", "_gpu_source"),
    ("glshade.methods.walia_singh:WaliaSingh", "source_block"),
    ("glshade.gpu.layout:Staging", "of"),
    ("glshade.geometry.setup", "corner_records"),
    ("glshade.geometry.setup", "setup_draw"),
)


def breakdown(repeats: int) -> list[dict]:
    """CPU seconds of each of :data:`STEPS` in one setup of the 1M-triangle sphere (this
    process; the caller sets one thread), per method, medians of ``repeats``."""
    import functools
    import importlib
    import inspect

    from glshade.geometry import setup
    from glshade.meshes import builtin

    spent: dict[str, float] = {}
    for where, name in STEPS:
        module, _, cls = where.partition(":")
        owner = importlib.import_module(module)
        if cls:
            owner = getattr(owner, cls)
        real = getattr(owner, name, None)
        if real is None:  # a step another tree does not have
            continue

        def step(*a, _real=real, _name=name, **k):
            c = time.process_time()
            try:
                return _real(*a, **k)
            finally:
                spent[_name] = spent.get(_name, 0.0) + time.process_time() - c

        wrapped = functools.wraps(real)(step)
        if isinstance(inspect.getattr_static(owner, name), staticmethod):
            wrapped = staticmethod(wrapped)
        setattr(owner, name, wrapped)
    mesh = builtin("sphere", segments=SIZES["1M"], rings=SIZES["1M"] // 2 + 1)
    rows = []
    for method, controls in CASES:
        plan = setup.plan_scene(_case_scene(mesh, method, controls))
        setup.setup_draw(plan, plan.draws[0])  # warm-up
        runs = []
        for _ in range(repeats):
            spent.clear()
            arrays = setup.setup_draw(plan, plan.draws[0])
            runs.append(dict(spent))
            del arrays
        steps = {n: statistics.median(r.get(n, 0.0) for r in runs) for _, n in STEPS}
        rows.append(
            {"method": _label(method, controls), "triangles": len(mesh.faces), "steps": steps}
        )
    return rows


def prepare_speed(sizes: list[str], repeats: int) -> list[dict]:
    """The whole :meth:`glshade.Renderer.prepare` of each of :data:`CASES` (numpy setup and
    GL upload) on one renderer: the first prepare (it compiles the programs) and the median
    of ``repeats`` more (programs cached), with the numpy part (``setup_draw``) of those
    timed apart; the prepared scene's release is not timed."""
    import glshade
    from glshade.geometry import setup
    from glshade.meshes import builtin

    spent: dict[str, float] = {}

    def timed(name: str):
        real = getattr(setup, name)

        def step(*a, **k):
            t = time.perf_counter()
            try:
                return real(*a, **k)
            finally:
                spent[name] = spent.get(name, 0.0) + time.perf_counter() - t

        setattr(setup, name, step)

    timed("plan_scene")
    timed("setup_draw")
    r = glshade.Renderer()
    rows = []
    for size in sizes:
        s = SIZES[size]
        mesh = builtin("sphere", segments=s, rings=s // 2 + 1)
        m = len(mesh.faces)
        for method, controls in CASES:
            scene = _case_scene(mesh, method, controls)
            t = time.perf_counter()
            r.prepare(scene).release()
            first = time.perf_counter() - t
            wall, plan_part, numpy_part = [], [], []
            for _ in range(repeats):
                spent.clear()
                t = time.perf_counter()
                p = r.prepare(scene)
                wall.append(time.perf_counter() - t)
                plan_part.append(spent["plan_scene"])
                numpy_part.append(spent["setup_draw"])
                p.release()
            w = statistics.median(wall)
            rows.append(
                {
                    "size": size,
                    "triangles": m,
                    "method": _label(method, controls),
                    "first_s": first,
                    "prepare_mtri_s": m / w / 1e6,
                    "prepare_ms": 1e3 * w,
                    "plan_ms": 1e3 * statistics.median(plan_part),
                    "numpy_ms": 1e3 * statistics.median(numpy_part),
                }
            )
    return rows


def draw_calls(segments: int, rounds: int) -> list[dict]:
    """Draw time (to ``glFinish``) of a prepared sphere at 1024², MSAA 4, in one call and in
    calls of :data:`~glshade.gpu.upload.SOFTWARE_CALL_TRIANGLES`, interleaved; medians of
    ``rounds`` (ms), and whether the two images are the same bytes."""
    import glshade
    from glshade.gpu import upload
    from glshade.meshes import builtin

    mesh = builtin("sphere", segments=segments, rings=segments // 2 + 1)
    r = glshade.Renderer()
    rows = []
    for method in METHODS:
        scene = glshade.from_mesh(mesh, size=(1024, 1024), samples=4, method=method)
        with r.prepare(scene) as p:
            (d,) = p.draws
            got: dict[int, list[float]] = {0: [], upload.SOFTWARE_CALL_TRIANGLES: []}
            images = {}
            for k in range(rounds + 1):
                for n, times in got.items():
                    d.buffers.call_triangles = n
                    t = time.perf_counter()
                    r.draw(p)
                    r.ctx.finish()
                    if k:  # the first round compiles
                        times.append(time.perf_counter() - t)
                    else:
                        images[n] = r.read(p).color.tobytes()
            one, calls = (statistics.median(v) for v in got.values())
            rows.append(
                {
                    "method": method,
                    "triangles": len(mesh.faces),
                    "one_ms": 1e3 * one,
                    "calls_ms": 1e3 * calls,
                    "same": len(set(images.values())) == 1,
                }
            )
    return rows


def write_sphere(path: str, segments: int = 1150) -> int:
    """The :func:`peak_rss` sphere's vertices and faces as ``.npz`` (for pyrender's run)."""
    import numpy as np

    from glshade.meshes import builtin

    mesh = builtin("sphere", segments=segments, rings=segments // 2 + 1)
    np.savez(path, vertices=mesh.vertices, faces=mesh.faces)
    return len(mesh.faces)


PYRENDER_PEAK = """
import json, math, resource, sys
import numpy as np, pyrender, trimesh
data = np.load(sys.argv[1])
tm = trimesh.Trimesh(data["vertices"], data["faces"], process=False)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
scene = pyrender.Scene(ambient_light=np.full(3, 0.1))
scene.add(pyrender.Mesh.from_trimesh(tm, smooth=True))
scene.add(pyrender.DirectionalLight(color=np.ones(3), intensity=3.0), pose=np.eye(4))
cam = np.eye(4)
cam[2, 3] = 3.0
scene.add(pyrender.PerspectiveCamera(yfov=math.radians(40.0)), pose=cam)
r = pyrender.OffscreenRenderer(1024, 1024)  # MSAA 4, pyrender's default
color, depth = r.render(scene)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"method": "pyrender", "triangles": len(data["faces"]), "mesh_mib": before,
                  "peak_mib": peak}))
"""


def pyrender_peak(peers_python: str, npz: str) -> dict:
    """:data:`PYRENDER_PEAK` in the peers' interpreter (``benchmarks/peers-setup.sh``)."""
    import os

    env = {**os.environ, "PYOPENGL_PLATFORM": "egl"}
    out = subprocess.run(
        [peers_python, "-c", PYRENDER_PEAK, npz], check=True, capture_output=True, text=True,
        env=env,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def controls_case(segments: int, n_lights: int, size: int, rounds: int) -> list[dict]:
    """walia-singh with ``controls`` "cpu" and "gpu", interleaved: the first image (prepare
    and one draw, MSAA 4, at ``size``²) and a camera move with its draw, medians of
    ``rounds`` (seconds)."""
    import numpy as np

    import glshade
    from glshade.meshes import builtin
    from glshade.scene.model import Camera
    from glshade.tools.bench.config import _lights, scene_for

    mesh = builtin("sphere", segments=segments, rings=segments // 2 + 1)
    r = glshade.Renderer()
    got: dict = {"cpu": ([], []), "gpu": ([], [])}
    for k in range(rounds + 1):
        for controls in ("cpu", "gpu"):
            scene = scene_for(
                mesh, "walia-singh", size, Camera(eye=(0.0, 0.3, 3.2)), _lights(n_lights)
            )
            scene = scene.with_render(samples=4, controls=controls)
            t = time.perf_counter()
            with r.prepare(scene) as p:
                r.draw(p)
                first = time.perf_counter() - t
                a = 0.3 * (k + 1)
                t = time.perf_counter()
                r.set_camera(p, Camera(eye=(3.2 * np.sin(a), 0.3, 3.2 * np.cos(a))))
                r.draw(p)
                move = time.perf_counter() - t
            if k:  # the first round compiles the programs
                got[controls][0].append(first)
                got[controls][1].append(move)
    return [
        {
            "controls": c,
            "triangles": len(mesh.faces),
            "lights": n_lights,
            "size": size,
            "first_s": statistics.median(v[0]),
            "move_s": statistics.median(v[1]),
        }
        for c, v in got.items()
    ]


def _child(tree: str, call: str, *args: str):
    """``call`` of this module run by ``tree``'s python in a fresh process: its JSON."""
    python = Path(tree) / ".venv" / "bin" / "python"
    code = (
        "import json, sys; sys.path.insert(0, sys.argv[1]);"
        "import setup_speed as s;"
        f"print(json.dumps(s.{call}))"
    )
    here = str(Path(__file__).resolve().parent)
    out = subprocess.run(
        [str(python), "-c", code, here, *args],
        cwd=tree,
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", action="append", help="a glshade checkout with a .venv (repeat)")
    ap.add_argument("--rounds", type=int, default=1, help="interleaved rounds (with --tree)")
    ap.add_argument("--repeats", type=int, default=5, help="runs a median is taken of")
    ap.add_argument("--sizes", default="100k,1M", help="comma-separated: 100k, 1M")
    ap.add_argument(
        "--memory",
        action="store_true",
        help="instead: peak RSS of one 1024² MSAA-4 render of a 1.32M-triangle sphere, "
        "a fresh process per tree and method (and pyrender's, with --peers-python)",
    )
    ap.add_argument(
        "--peers-python",
        help="with --memory: the peers' interpreter (benchmarks/peers-setup.sh makes "
        ".venv-peers), to render the same sphere with pyrender in the same rounds",
    )
    ap.add_argument(
        "--phases",
        action="store_true",
        help="instead: RSS and its high-water mark at each step of --memory's render "
        "(this tree, a fresh process per method)",
    )
    ap.add_argument(
        "--breakdown",
        action="store_true",
        help="instead: CPU seconds of each setup step at 1M triangles on one thread",
    )
    ap.add_argument(
        "--prepare",
        action="store_true",
        help="instead: the whole Renderer.prepare (numpy setup and GL upload) on a warm "
        "renderer, with the numpy part and the first prepare (program compile) shown apart",
    )
    ap.add_argument(
        "--calls",
        action="store_true",
        help="instead: the draw of a 1.32M-triangle sphere in one call and in the software "
        "rasterizer's calls, interleaved (medians of --rounds)",
    )
    ap.add_argument(
        "--controls",
        action="store_true",
        help="instead: walia-singh's first image and camera move with numpy and GPU control "
        "values, interleaved in one process per case",
    )
    args = ap.parse_args(argv)
    sizes = args.sizes.split(",")
    tree0 = (args.tree or [str(Path(__file__).resolve().parent.parent)])[0]
    if args.phases:
        for method in METHODS:
            print(f"{method}: step, RSS MiB, high-water MiB")
            for step, rss, hwm in _child(tree0, "peak_phases(sys.argv[2])", method):
                print(f"  {step:18s} {rss:6d} {hwm:6d}")
        return 0
    if args.breakdown:
        import os

        os.environ.update(GLSHADE_THREADS="1", OPENBLAS_NUM_THREADS="1")  # for the child
        trees = args.tree or [tree0]
        runs: dict[str, list] = {t: [] for t in trees}
        for _ in range(args.rounds):  # with several trees, interleaved
            for t in trees:
                runs[t].append(_child(t, "breakdown(int(sys.argv[2]))", str(args.repeats)))
        heads, cols = [], []
        for t, got in runs.items():
            for i, row in enumerate(got[0]):
                name = row["method"] if len(trees) == 1 else f"{Path(t).name}: {row['method']}"
                heads.append(f"{name} CPU ms")
                cols.append({n: statistics.median(r[i]["steps"][n] for r in got) for _, n in STEPS})
        print("| step | " + " | ".join(heads) + " |")
        print("| --- |" + " ---: |" * len(heads))
        for _, name in STEPS:
            print(f"| {name} | " + " | ".join(f"{1e3 * c[name]:.0f}" for c in cols) + " |")
        return 0
    if args.calls:
        print("| method | triangles | one call ms | calls ms | same image |")
        print("| --- | ---: | ---: | ---: | --- |")
        for row in _child(tree0, "draw_calls(1150, int(sys.argv[2]))", str(args.rounds)):
            print(
                f"| {row['method']} | {row['triangles']} | {row['one_ms']:.0f} "
                f"| {row['calls_ms']:.0f} | {row['same']} |"
            )
        return 0
    if args.controls:
        tree = (args.tree or [str(Path(__file__).resolve().parent.parent)])[0]
        print("| triangles | lights | size | controls | first image s | camera move + draw s |")
        print("| ---: | ---: | ---: | --- | ---: | ---: |")
        for segments, size in ((64, 256), (64, 1024), (250, 1024), (1000, 1024)):
            for n in (1, 4):
                call = "controls_case(*map(int, sys.argv[2:]))"
                rows = _child(tree, call, str(segments), str(n), str(size), str(args.rounds))
                for row in rows:
                    print(
                        f"| {row['triangles']} | {n} | {size}² | {row['controls']} "
                        f"| {row['first_s']:.3f} | {row['move_s']:.3f} |"
                    )
        return 0
    if args.memory:
        trees = args.tree or [str(Path(__file__).resolve().parent.parent)]
        print("| tree | method | triangles | RSS with the mesh MiB | peak RSS MiB |")
        print("| --- | --- | ---: | ---: | ---: |")
        got: dict = {}
        npz = None
        if args.peers_python:
            import tempfile

            npz = str(Path(tempfile.mkdtemp()) / "sphere.npz")
            _child(trees[0], "write_sphere(sys.argv[2])", npz)
        for _ in range(args.rounds):
            for method in METHODS:
                for t in trees:
                    got.setdefault((t, method), []).append(
                        _child(t, "peak_rss(sys.argv[2])", method)
                    )
            if npz is not None:
                got.setdefault(("pyrender 0.1.45", "pyrender"), []).append(
                    pyrender_peak(args.peers_python, npz)
                )
        for (t, method), runs in got.items():
            base = statistics.median(r["mesh_mib"] for r in runs)
            peak = statistics.median(r["peak_mib"] for r in runs)
            print(f"| {t} | {method} | {runs[0]['triangles']} | {base:.0f} | {peak:.0f} |")
        return 0
    if args.prepare:
        trees = args.tree or [str(Path(__file__).resolve().parent.parent)]
        got = {t: [] for t in trees}
        for _ in range(args.rounds):
            for t in trees:
                call = "prepare_speed(sys.argv[2].split(','), int(sys.argv[3]))"
                got[t].append(_child(t, call, args.sizes, str(args.repeats)))
        print(
            "| tree | triangles | method | prepare M tri/s | prepare ms | plan ms "
            "| numpy setup ms | upload and the rest ms | first prepare s (compiles) |"
        )
        print("| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
        for t, runs in got.items():
            for i, row in enumerate(runs[0]):

                def med(key: str, i: int = i, runs: list = runs) -> float:
                    return statistics.median(r[i][key] for r in runs)

                total, plan, part = med("prepare_ms"), med("plan_ms"), med("numpy_ms")
                print(
                    f"| {t} | {row['triangles']} | {row['method']} | {med('prepare_mtri_s'):.2f} "
                    f"| {total:.0f} | {plan:.0f} | {part:.0f} | {total - plan - part:.0f} "
                    f"| {med('first_s'):.2f} |"
                )
        return 0
    if not args.tree:
        results = {"this tree": [measure(sizes, args.repeats)]}
    else:
        results = {t: [] for t in args.tree}
        for _ in range(args.rounds):
            for t in args.tree:
                results[t].append(
                    _child(
                        t,
                        "measure(sys.argv[2].split(','), int(sys.argv[3]))",
                        args.sizes,
                        str(args.repeats),
                    )
                )
    print(
        "| tree | triangles | method | setup M tri/s | setup CPU s | page faults | camera move ms |"
    )
    print("| --- | ---: | --- | ---: | ---: | ---: | ---: |")
    for tree, runs in results.items():
        for i, row in enumerate(runs[0]):
            rate = statistics.median(r[i]["setup_mtri_s"] for r in runs)
            cpu = statistics.median(r[i]["setup_cpu_s"] for r in runs)
            faults = statistics.median(r[i]["setup_faults"] for r in runs)
            move = row.get("move_ms")
            mv = f"{statistics.median(r[i]['move_ms'] for r in runs):.1f}" if move else ""
            print(
                f"| {tree} | {row['triangles']} | {row['method']} | {rate:.2f} | {cpu:.3f} "
                f"| {faults:.0f} | {mv} |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
