"""glshade beside pyrender and PyVista on the jobs a dataset generator runs.

    benchmarks/peers-setup.sh                 # once: pyrender + PyVista in .venv-peers
    .venv/bin/python benchmarks/peers.py      # full: 200 views, 5 rounds
    .venv/bin/python benchmarks/peers.py --quick

Jobs (the same mesh, camera path and light for every engine):

- ``views``: 200 views of examples/bunny.obj at 256x256 orbiting it, each read back to
  numpy as colour + depth (+ the id image for glshade); frames/s. glshade renders without
  MSAA; pyrender with its default (4x MSAA, its offscreen renderer has no switch);
  PyVista without (its default).
- ``camera``: a camera move on the 1M-triangle UV sphere (segments 1000, rings 501) at
  1024x1024, MSAA 4: new camera, draw, colour read back; ms per move.
- ``frame``: one 1024x1024 bunny frame with colour read back to numpy, no MSAA (pyrender:
  its forced MSAA); ms.

Each engine runs in its own long-lived subprocess — glshade in this interpreter's
environment, the peers in ``.venv-peers`` (``--peers-python``) — that loads the mesh and
builds its renderer once per job, renders one warm-up, and then answers timing requests.
With ``--base DIR`` (a checkout of an earlier commit) the glshade engines also run with
that checkout's glshade (``base:walia-singh``, ``base:phong``), in the same rounds: the
side-by-side with the previous commit. The parent interleaves the engines (round r asks
every engine for job j before round r + 1) and reports medians over the rounds, and each
engine's time relative to glshade walia-singh. An engine that is not installed gets "not
installed" in its column.
Timings are wall-clock ``time.perf_counter`` around the work, inside the worker.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUNNY = ROOT / "examples" / "bunny.obj"
FOV = 40.0
SPHERE = {"segments": 1000, "rings": 501}
ENGINES = (
    "glshade:walia-singh",
    "glshade:walia-singh:gpu",
    "glshade:phong",
    "pyrender",
    "pyvista",
)


# --- the camera path (plain numpy, shared by every engine) -------------------------------


def look_at_c2w(eye, target, up):
    """(4, 4) camera-to-world, OpenGL axes (x right, y up, looking down -z)."""
    import numpy as np

    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, np.cross(back, right), back, eye
    return m


def orbit(vertices, n: int):
    """``n`` eyes on a turntable (about +y, 20 degrees up) framing the vertices."""
    import numpy as np

    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = float(np.linalg.norm(vertices - centre, axis=1).max())
    dist = radius / math.sin(math.radians(FOV) / 2) / 0.9
    el = math.radians(20.0)
    az = 2 * math.pi * np.arange(n) / n
    eyes = centre + dist * np.stack(
        [math.cos(el) * np.sin(az), np.full(n, math.sin(el)), math.cos(el) * np.cos(az)], axis=1
    )
    return [e.tolist() for e in eyes], centre.tolist(), radius


# --- the engines (inside the worker subprocess) ------------------------------------------


def _mesh(job: dict):
    import numpy as np

    if job["mesh"] == "bunny":
        import trimesh

        m = trimesh.load(str(BUNNY), force="mesh", process=False)
        return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)
    data = np.load(job["mesh"])
    return data["vertices"], data["faces"]


class GlshadeEngine:
    def __init__(self, method: str, controls: str = "cpu") -> None:
        from glshade.gpu.renderer import Renderer

        self.method = method
        self.controls = controls
        self.renderer = Renderer()
        self.prepared = None
        self.outputs = None

    def setup(self, job: dict, verts, faces) -> None:
        from glshade.meshes.mesh import Mesh
        from glshade.scene.model import Camera, Light, RenderSettings, Scene, SceneMesh

        if self.prepared is not None:
            self.prepared.release()
        mesh = Mesh(verts, faces, name=job["mesh"])
        self.cameras = [
            Camera(eye=tuple(e), target=tuple(job["target"]), up=(0.0, 1.0, 0.0), fov=FOV)
            for e in job["eyes"]
        ]
        extra = {"controls": self.controls} if self.controls != "cpu" else {}
        settings = RenderSettings(
            method=self.method, size=tuple(job["size"]), samples=job["samples"], **extra
        )
        self.scene = Scene(
            meshes=(SceneMesh(mesh),),
            lights=(Light(direction=(-1.0, -1.0, -1.0)),),
            camera=self.cameras[0],
            render=settings,
        )
        self.outputs = ("color", "depth", "id") if job["depth"] else ("color",)
        self.prepared = self._prepare(self.scene)
        self.fast = hasattr(self.renderer, "set_camera")
        self.k = 0

    def _prepare(self, scene):
        import inspect

        if "outputs" in inspect.signature(self.renderer.prepare).parameters:
            return self.renderer.prepare(scene, outputs=self.outputs)
        return self.renderer.prepare(scene)  # a glshade that always reads colour + depth

    def frame(self, move: bool):
        from dataclasses import replace

        r = self.renderer
        if move:
            self.k = (self.k + 1) % len(self.cameras)
            cam = self.cameras[self.k]
            if self.fast:
                r.set_camera(self.prepared, cam)
            else:  # a glshade whose prepared scene is bound to its camera: set up again
                self.prepared.release()
                self.prepared = self._prepare(replace(self.scene, camera=cam))
        r.draw(self.prepared)
        res = r.read(self.prepared)
        return res.color, res.depth


class PyrenderEngine:
    def setup(self, job: dict, verts, faces) -> None:
        import numpy as np
        import pyrender
        import trimesh

        if getattr(self, "renderer", None) is not None:
            self.renderer.delete()
        tm = trimesh.Trimesh(verts, faces, process=False)
        self.scene = pyrender.Scene(ambient_light=np.full(3, 0.1))
        self.scene.add(pyrender.Mesh.from_trimesh(tm, smooth=True))
        cam = pyrender.PerspectiveCamera(yfov=math.radians(FOV))
        self.poses = [look_at_c2w(e, job["target"], (0, 1, 0)) for e in job["eyes"]]
        self.cam = self.scene.add(cam, pose=self.poses[0])
        # pyrender reads colours as floats in [0, 1] (integers would be 0-255)
        light = pyrender.DirectionalLight(color=np.ones(3, dtype=np.float64), intensity=3.0)
        self.scene.add(light, pose=look_at_c2w((1, 1, 1), (0, 0, 0), (0, 1, 0)))
        w, h = job["size"]
        self.renderer = pyrender.OffscreenRenderer(w, h)
        self.k = 0

    def frame(self, move: bool):
        if move:
            self.k = (self.k + 1) % len(self.poses)
            self.scene.set_pose(self.cam, self.poses[self.k])
        return self.renderer.render(self.scene)  # always reads colour and depth


class PyvistaEngine:
    def setup(self, job: dict, verts, faces) -> None:
        import numpy as np
        import pyvista as pv

        if getattr(self, "plotter", None) is not None:
            self.plotter.close()
        cells = np.hstack([np.full((len(faces), 1), 3), faces]).ravel()
        mesh = pv.PolyData(np.asarray(verts, dtype=np.float64), cells)
        w, h = job["size"]
        self.plotter = pv.Plotter(off_screen=True, window_size=(w, h))
        self.plotter.add_mesh(mesh, smooth_shading=True, color=(0.8, 0.8, 0.8))
        if job["samples"]:
            self.plotter.enable_anti_aliasing("msaa", multi_samples=job["samples"])
        self.plotter.camera.view_angle = FOV
        self.eyes, self.target = job["eyes"], job["target"]
        self.plotter.camera_position = [self.eyes[0], self.target, (0, 1, 0)]
        self.depth = job["depth"]
        self.k = 0

    def frame(self, move: bool):
        p = self.plotter
        if move:
            self.k = (self.k + 1) % len(self.eyes)
            p.camera_position = [self.eyes[self.k], self.target, (0, 1, 0)]
        p.render()  # screenshot() alone may return the previous frame
        color = p.screenshot(return_img=True)
        depth = p.get_image_depth() if self.depth else None
        return color, depth


def make_engine(name: str):
    if name.startswith("glshade:"):  # glshade:METHOD[:CONTROLS]
        return GlshadeEngine(*name.split(":")[1:3])
    if name == "pyrender":
        return PyrenderEngine()
    if name == "pyvista":
        return PyvistaEngine()
    raise SystemExit(f"unknown engine {name}")


def worker(name: str) -> int:
    """Answer one JSON request per stdin line with one JSON line on stdout."""
    out = sys.stdout
    sys.stdout = sys.stderr  # libraries' chatter must not corrupt the protocol
    engine = make_engine(name)
    current = None
    for line in sys.stdin:
        job = json.loads(line)
        if job.get("key") != current:
            verts, faces = _mesh(job)
            engine.setup(job, verts, faces)
            engine.frame(False)  # warm-up: programs, buffers, first draw
            current = job["key"]
        t0 = time.perf_counter()
        if job["kind"] == "views":
            for _ in range(len(job["eyes"])):
                engine.frame(True)
        else:
            for _ in range(job["repeat"]):
                engine.frame(job["kind"] == "camera")
        seconds = time.perf_counter() - t0
        out.write(json.dumps({"seconds": seconds}) + "\n")
        out.flush()
    return 0


# --- the parent ---------------------------------------------------------------------------


def _peers_python(arg: str | None) -> str | None:
    path = Path(arg) if arg else ROOT / ".venv-peers" / "bin" / "python"
    return str(path) if path.exists() else None


def _installed(python: str, module: str) -> bool:
    code = f"import importlib.util, sys; sys.exit(importlib.util.find_spec({module!r}) is None)"
    return subprocess.run([python, "-c", code], capture_output=True).returncode == 0


def base_tree(path: str) -> Path:
    """A checkout of an earlier commit for ``--base``, made importable on its own: where
    its shaders are the package ``glshade.glsl`` only through the installed mapping
    (``shaders/`` beside ``glshade/``), ``glshade/glsl`` is linked to them, so that its
    Python does not run this tree's shaders."""
    root = Path(path).resolve()
    if not (root / "glshade" / "__init__.py").is_file():
        raise SystemExit(f"--base {path}: not a glshade checkout (no glshade/__init__.py)")
    link = root / "glshade" / "glsl"
    if (root / "shaders" / "__init__.py").is_file() and not link.exists():
        link.symlink_to(Path("..") / "shaders")
    return root


class Client:
    def __init__(self, name: str, python: str, base: Path | None = None) -> None:
        env = dict(os.environ)
        if name == "pyrender":
            env["PYOPENGL_PLATFORM"] = "egl"
        worker_name = name
        if name.startswith("base:"):  # glshade of the --base checkout, before this one
            worker_name = "glshade:" + name.split(":", 1)[1]
            env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(base), env.get("PYTHONPATH")]))
        self.name = name
        self.proc = subprocess.Popen(
            [python, str(Path(__file__).resolve()), "--worker", worker_name],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )

    def ask(self, job: dict) -> float:
        self.proc.stdin.write(json.dumps(job) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"{self.name} worker stopped (see its stderr above)")
        return json.loads(line)["seconds"]

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=60)


def _jobs(args, tmp: Path) -> list[dict]:
    import numpy as np

    from glshade.meshes import builtin, load_mesh

    bunny = load_mesh(BUNNY)
    views = 50 if args.quick else args.views
    eyes, target, _ = orbit(bunny.vertices, views)
    sphere = builtin("sphere", **SPHERE)
    sphere_file = tmp / "sphere-1m.npz"
    np.savez(sphere_file, vertices=sphere.vertices, faces=sphere.faces)
    s_eyes, s_target, _ = orbit(sphere.vertices, 8)
    big = 512 if args.quick else 1024
    return [
        {
            "key": "views",
            "kind": "views",
            "mesh": "bunny",
            "size": [256, 256],
            "samples": 0,
            "depth": True,
            "eyes": eyes,
            "target": target,
            "label": f"{views} views + depth (+ id for glshade), bunny 256², Python loop, frames/s",
            "unit": "fps",
        },
        {
            "key": "camera",
            "kind": "camera",
            "mesh": str(sphere_file),
            "size": [big, big],
            "samples": 4,
            "depth": False,
            "repeat": 2 if args.quick else 4,
            "eyes": s_eyes,
            "target": s_target,
            "label": f"camera move, 1M-triangle sphere {big}², MSAA 4, ms",
            "unit": "ms",
        },
        {
            "key": "frame",
            "kind": "frame",
            "mesh": "bunny",
            "size": [big, big],
            "samples": 0,
            "depth": False,
            "repeat": 5 if args.quick else 10,
            "eyes": eyes[:1],
            "target": target,
            "label": f"frame + read-back, bunny {big}², no MSAA, ms",
            "unit": "ms",
        },
    ]


def _value(job: dict, seconds: float) -> float:
    if job["unit"] == "fps":
        return len(job["eyes"]) / seconds
    return 1000.0 * seconds / job["repeat"]


def run(args) -> dict:
    import tempfile

    peers = _peers_python(args.peers_python)
    base = base_tree(args.base) if args.base else None
    names = list(args.engines)
    if base is not None:  # the earlier commit's glshade beside each numpy-controls engine
        names += [
            "base:" + n.split(":", 1)[1]
            for n in args.engines
            if n.count(":") == 1 and "glshade" in n
        ]
    engines = {}
    for name in names:
        if name.startswith(("glshade:", "base:")):
            engines[name] = sys.executable
        elif peers is not None and _installed(peers, name):
            engines[name] = peers
        else:
            engines[name] = None
    with tempfile.TemporaryDirectory(prefix="glshade-peers-") as tmp:
        jobs = [j for j in _jobs(args, Path(tmp)) if j["key"] in args.jobs]
        clients = {n: Client(n, py, base) for n, py in engines.items() if py is not None}
        samples: dict = {(j["key"], n): [] for j in jobs for n in clients}
        try:
            for _ in range(2 if args.quick else args.rounds):
                for job in jobs:
                    for name, client in clients.items():
                        samples[(job["key"], name)].append(_value(job, client.ask(job)))
        finally:
            for c in clients.values():
                c.close()
    result = {"engines": list(engines), "jobs": []}
    for job in jobs:
        row = {"job": job["key"], "label": job["label"], "unit": job["unit"], "cells": {}}
        for name, py in engines.items():
            if py is None:
                row["cells"][name] = None
            else:
                vals = samples[(job["key"], name)]
                row["cells"][name] = {"median": statistics.median(vals), "runs": vals}
        result["jobs"].append(row)
    return result


def table(result: dict, base: str = "glshade:walia-singh") -> str:
    names = result["engines"]
    head = "| job | " + " | ".join(names) + " |"
    lines = [head, "| --- |" + " ---: |" * len(names)]
    for row in result["jobs"]:
        ref = row["cells"].get(base)
        cells = []
        for name in names:
            c = row["cells"][name]
            if c is None:
                cells.append("not installed")
                continue
            text = f"{c['median']:.1f}"
            if ref is not None and name != base:
                # ratio = how many times glshade walia-singh's speed this engine has
                r = c["median"] / ref["median"]
                r = r if row["unit"] == "fps" else 1.0 / r
                text += f" ({r:.2f}×)"
            cells.append(text)
        lines.append(f"| {row['label']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--quick", action="store_true", help="50 views, 512² big jobs, 2 rounds")
    ap.add_argument("--views", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--engines", nargs="+", default=list(ENGINES), choices=ENGINES)
    ap.add_argument("--jobs", nargs="+", default=["views", "camera", "frame"])
    ap.add_argument("--peers-python", help="default: .venv-peers/bin/python")
    ap.add_argument(
        "--base",
        metavar="DIR",
        help="also time the glshade of this checkout of an earlier commit (engines base:…), "
        "interleaved with this tree's, e.g. a `git worktree add --detach DIR REV`",
    )
    ap.add_argument("--json", metavar="FILE", help="also write the medians and runs as JSON")
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args.worker)
    t0 = time.perf_counter()
    result = run(args)
    from glshade.gpu.renderer import Renderer

    with Renderer() as r:
        result["machine"] = f"{r.limits.renderer}, {os.cpu_count()} cores"
    result["command"] = "benchmarks/peers.py " + " ".join(argv or sys.argv[1:])
    print(f"{result['machine']}; {result['command']}; {time.perf_counter() - t0:.0f} s")
    print("ratios: the engine's speed relative to glshade walia-singh (>1 = faster)\n")
    print(table(result))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
