"""``glshade batch``: many renders — meshes, scenes, turntable views, method and light sweeps.

The work is a list of :class:`Job` (one output image each), planned in the parent process
from the inputs and the sweep options, and rendered by workers that each hold **one**
headless context for their whole life:

- ``workers = 1``: in this process (one Renderer, released at the end);
- local pool (default, ``workers = os.cpu_count()``): a :class:`ProcessPoolExecutor` whose
  processes start with ``spawn`` (or ``forkserver``) — never ``fork``, which would copy a
  GL context (or the driver's threads) into the child;
- Dask (``scheduler = "tcp://HOST:PORT"``, or an in-process ``LocalCluster`` of
  ``workers`` processes with ``--dask``): see :mod:`glshade.tools.distributed`.

Each worker keeps its Renderer in a module global (one per thread, since a GL context is
current on one thread) and the last few loaded inputs, so the views and methods of one mesh
load it once. Workers write the images themselves (atomically), so with a remote cluster
the output directory must be a path every worker sees; the parent writes the manifest.

Outputs are named ``<stem>[_<method>][_l<k>][_v<NNN>].<png|npy>``: the method part when
``--methods`` is given, ``_l<k>`` the index of the ``--lights`` set, ``_v<NNN>`` the
turntable view. A run is resumable: an output that exists is finished (writes are atomic)
and is skipped unless ``resume=False``. The manifest (``manifest.jsonl`` in the output
directory) gets one JSON line per job run: ``input``, ``params``, ``output``, ``status``
(``ok`` | ``error``), ``error``, ``seconds``, ``finished`` (UTC), ``worker``, ``render``
(the effective method, size, samples) and ``triangles``. A resumed run appends; the last
line for an output is its state. An input that cannot be rendered (missing file, broken
mesh, bad scene) gives an ``error`` line and the run goes on; the command then exits 1.

Turntable: ``N`` views of the scene's camera (the auto-framed one when the input has none)
orbiting its target about its up axis, view k at azimuth ``360 k / N`` degrees from the
camera's own position; ``elevation`` (degrees above the plane across the up axis) replaces
the camera's own elevation. With ``light_frame = "camera"`` (default) the lights orbit with
the camera — the object turns on a turntable under fixed studio lights; ``"world"`` keeps
them where they are.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import glob
import json
import math
import os
import socket
import sys
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from glshade.errors import BackendError, GlshadeError, SceneError

MESH_EXTENSIONS = ("obj", "ply", "stl", "off", "glb", "gltf")
SCENE_EXTENSIONS = ("toml",)
FORMATS = ("png", "npy")
START_METHODS = ("spawn", "forkserver")
LIGHT_FRAMES = ("camera", "world")
MANIFEST = "manifest.jsonl"
_GLOB_CHARS = set("*?[")


# --- what to render ----------------------------------------------------------------------


@dataclass(frozen=True)
class Source:
    """One input: a mesh file, a scene file, a builtin mesh, or an input that is bad.

    ``kind`` is ``"mesh"``, ``"scene"``, ``"builtin"`` or ``"invalid"`` (then ``error`` says
    why and nothing is rendered). ``spec`` is what the user wrote (or the file a directory
    or glob expanded to); ``path`` is absolute for files.
    """

    kind: str
    spec: str
    stem: str
    path: str | None = None
    builtin: str | None = None
    params: tuple[tuple[str, object], ...] = ()
    error: str | None = None


@dataclass(frozen=True)
class Job:
    """One output image: a source and the sweep point (method, light set, view)."""

    source: Source
    output: str
    method: str | None = None
    lights: tuple | None = None  # tuple[Light, ...] replacing the input's lights
    light_set: int | None = None
    light_spec: str | None = None
    view: int | None = None
    views: int | None = None
    elevation: float | None = None
    light_frame: str = "camera"
    size: tuple[int, int] | None = None
    samples: int | None = None
    encoding: str = "srgb"

    @property
    def params(self) -> dict:
        """The sweep point, as it goes into the manifest."""
        p: dict = {}
        if self.method is not None:
            p["method"] = self.method
        if self.light_set is not None:
            p["light_set"] = self.light_set
            p["lights"] = self.light_spec
        if self.view is not None:
            p["view"] = self.view
            p["views"] = self.views
            p["azimuth"] = 360.0 * self.view / self.views
            p["light_frame"] = self.light_frame
        if self.elevation is not None:
            p["elevation"] = self.elevation
        if self.size is not None:
            p["size"] = list(self.size)
        if self.samples is not None:
            p["samples"] = self.samples
        return p


def _is_glob(text: str) -> bool:
    return any(c in _GLOB_CHARS for c in text)


def _parse_builtin(spec: str) -> Source:
    """``builtin:NAME`` or ``builtin:NAME:key=value,key=value``."""
    from glshade.meshes.builtins import builtin_parameters

    body = spec[len("builtin:") :]
    name, _, rest = body.partition(":")
    params: list[tuple[str, object]] = []
    try:
        builtin_parameters(name)  # unknown name -> SceneError listing the builtins
        for item in filter(None, (s.strip() for s in rest.split(","))):
            key, sep, value = item.partition("=")
            if not sep or not key:
                raise SceneError(f"parameter {item!r} must be key=value, e.g. segments=17")
            params.append((key, _number_or_text(value)))
        stem = name + "".join(f"_{k}{v}" for k, v in params)
        return Source("builtin", spec, stem, builtin=name, params=tuple(params))
    except SceneError as exc:
        return Source("invalid", spec, _slug(body) or "builtin", error=str(exc))


def _number_or_text(value: str) -> object:
    for cast in (int, float):
        try:
            return cast(value)
        except ValueError:
            pass
    return value


def _slug(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "_" for c in text)
    return keep.strip("._") or "input"


def _file_source(path: Path, spec: str) -> Source:
    ext = path.suffix.lower().lstrip(".")
    kind = "scene" if ext in SCENE_EXTENSIONS else "mesh"
    return Source(kind, spec, _slug(path.stem), path=str(path.resolve()))


def _wanted(path: Path) -> bool:
    return path.is_file() and path.suffix.lower().lstrip(".") in (
        *MESH_EXTENSIONS,
        *SCENE_EXTENSIONS,
    )


def expand_inputs(specs: Iterable[str], recursive: bool = False) -> list[Source]:
    """Turn the command line's inputs into sources, in order.

    Parameters
    ----------
    specs : iterable of str
        Each a mesh file, a scene ``.toml``, a directory (its mesh and scene files, sorted;
        ``recursive`` descends), a glob (``"meshes/**/*.obj"``, sorted matches) or
        ``builtin:NAME[:key=value,...]``.
    recursive : bool
        Whether directories are searched below their top level.

    Returns
    -------
    list of Source
        An input that names nothing (a missing file, an empty directory, a glob without
        matches, an unknown builtin) becomes one ``"invalid"`` source carrying the reason,
        so it is reported in the manifest rather than stopping the run.
    """
    out: list[Source] = []
    for spec in specs:
        if spec.startswith("builtin:"):
            out.append(_parse_builtin(spec))
            continue
        path = Path(spec).expanduser()
        if path.is_dir():
            pattern = "**/*" if recursive else "*"
            files = sorted(p for p in path.glob(pattern) if _wanted(p))
            if not files:
                allowed = ", ".join("." + e for e in (*MESH_EXTENSIONS, *SCENE_EXTENSIONS))
                out.append(
                    Source(
                        "invalid",
                        spec,
                        _slug(path.name),
                        error=f"{spec}: no mesh or scene files ({allowed}) in this directory",
                    )
                )
            out.extend(_file_source(p, str(p)) for p in files)
        elif path.exists():
            out.append(_file_source(path, spec))
        elif _is_glob(spec):
            matches = sorted(Path(m) for m in glob.glob(os.path.expanduser(spec), recursive=True))
            files = [m for m in matches if m.is_file()]
            if not files:
                out.append(
                    Source("invalid", spec, "glob", error=f"{spec}: the pattern matches no files")
                )
            out.extend(_file_source(p, str(p)) for p in files)
        else:
            out.append(Source("invalid", spec, _slug(path.stem), error=f"{spec}: no such file"))
    return out


def parse_light_set(text: str) -> tuple:
    """``LIGHT[+LIGHT...]``, each ``directional:X,Y,Z[:I]`` or ``point:X,Y,Z[:I]`` (the
    syntax of ``glshade render --light``) -> tuple of Light."""
    from glshade.tools.cli import parse_light

    lights = []
    for part in text.split("+"):
        try:
            lights.append(parse_light(part.strip()))
        except argparse.ArgumentTypeError as exc:
            raise SceneError(f"--lights {text!r}: {exc}") from None
    return tuple(lights)


def plan(
    sources: Sequence[Source],
    out_dir: str | os.PathLike,
    *,
    methods: Sequence[str] | None = None,
    light_sets: Sequence[str] | None = None,
    turntable: int | None = None,
    elevation: float | None = None,
    light_frame: str = "camera",
    size: tuple[int, int] | None = None,
    samples: int | None = None,
    fmt: str = "png",
    encoding: str = "srgb",
) -> list[Job]:
    """Every (source, method, light set, view) combination as a :class:`Job`.

    ``None`` options keep what the input has (a scene file's method, lights, size,
    samples; for meshes the :class:`~glshade.scene.model.RenderSettings` defaults and the
    default light). Jobs of one source are adjacent (a worker loads it once).

    Raises
    ------
    SceneError
        An unknown method, format or light frame, a bad light set, ``turntable < 1``.
    """
    from glshade.scene.model import ALL_METHODS, RenderSettings

    for m in methods or ():
        if m not in ALL_METHODS:
            raise SceneError(
                f"--methods: {m!r} is not a method; use some of: {', '.join(ALL_METHODS)}"
            )
    if fmt not in FORMATS:
        raise SceneError(f"--format {fmt!r} is not allowed; use one of: {', '.join(FORMATS)}")
    if light_frame not in LIGHT_FRAMES:
        raise SceneError(
            f"--light-frame {light_frame!r} is not allowed; use one of: {', '.join(LIGHT_FRAMES)}"
        )
    if turntable is not None and (isinstance(turntable, bool) or int(turntable) < 1):
        raise SceneError(f"--turntable {turntable!r} must be a whole number of views >= 1")
    if elevation is not None and not -90.0 < float(elevation) < 90.0:
        raise SceneError(f"--elevation {elevation!r} must be between -90 and 90 degrees")
    if size is not None or samples is not None:  # validate once, here
        RenderSettings(size=size or (1, 1), samples=samples if samples is not None else 0)
    parsed = [parse_light_set(s) for s in light_sets] if light_sets else None
    out = Path(out_dir).resolve()
    seen: dict[str, int] = {}
    jobs: list[Job] = []
    for src in sources:
        n = seen.get(src.stem, 0) + 1
        seen[src.stem] = n
        stem = src.stem if n == 1 else f"{src.stem}-{n}"
        for method in methods or (None,):
            for k, lights in enumerate(parsed) if parsed else ((None, None),):
                for view in range(turntable) if turntable else (None,):
                    name = stem
                    if method is not None:
                        name += f"_{method}"
                    if k is not None:
                        name += f"_l{k}"
                    if view is not None:
                        name += f"_v{view:03d}"
                    jobs.append(
                        Job(
                            src,
                            str(out / f"{name}.{fmt}"),
                            method=method,
                            lights=lights,
                            light_set=k,
                            light_spec=light_sets[k] if k is not None else None,
                            view=view,
                            views=turntable if view is not None else None,
                            elevation=float(elevation) if elevation is not None else None,
                            light_frame=light_frame,
                            size=tuple(size) if size is not None else None,
                            samples=samples,
                            encoding=encoding,
                        )
                    )
    return jobs


# --- building a job's scene (in the worker) ----------------------------------------------


def _rotation(axis, angle: float):
    """(3, 3) rotation by ``angle`` radians about the unit ``axis`` (Rodrigues)."""
    import numpy as np

    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def orbit(camera, azimuth_deg: float, elevation_deg: float | None = None):
    """The camera moved on the sphere around its target, and the rotation applied.

    The eye turns by ``azimuth_deg`` about the camera's up axis (through the target),
    keeping its distance; with ``elevation_deg`` the eye's angle above the plane across
    the up axis is set to it first. Returns ``(camera, R)`` with ``R`` (3, 3) the azimuth
    rotation, which the lights follow when they orbit with the camera.
    """
    import numpy as np

    target = np.asarray(camera.target, dtype=np.float64)
    up = np.asarray(camera.up, dtype=np.float64)
    up = up / np.linalg.norm(up)
    v = np.asarray(camera.eye, dtype=np.float64) - target
    dist = float(np.linalg.norm(v))
    if elevation_deg is not None:
        horiz = v - np.dot(v, up) * up
        if np.linalg.norm(horiz) < 1e-12 * dist:  # looking straight along up
            horiz = np.cross(up, [1.0, 0.0, 0.0])
            if np.linalg.norm(horiz) < 1e-6:
                horiz = np.cross(up, [0.0, 0.0, 1.0])
        horiz = horiz / np.linalg.norm(horiz)
        e = math.radians(elevation_deg)
        v = dist * (math.cos(e) * horiz + math.sin(e) * up)
    rot = _rotation(up, math.radians(azimuth_deg))
    eye = target + rot @ v
    return replace(camera, eye=tuple(float(x) for x in eye)), rot


def _orbit_lights(lights, rot, target):
    import numpy as np

    out = []
    for li in lights:
        if li.type == "directional":
            d = rot @ np.asarray(li.direction, dtype=np.float64)
            out.append(replace(li, direction=tuple(float(x) for x in d)))
        else:
            p = target + rot @ (np.asarray(li.position, dtype=np.float64) - target)
            out.append(replace(li, position=tuple(float(x) for x in p)))
    return tuple(out)


def _load_source(src: Source):
    """The Scene an input describes, before the job's overrides."""
    from glshade.meshes import builtin, load_mesh
    from glshade.scene.loader import load_scene
    from glshade.scene.model import Scene, SceneMesh

    if src.kind == "invalid":
        raise SceneError(src.error)
    if src.kind == "scene":
        return load_scene(src.path)
    mesh = (
        builtin(src.builtin, **dict(src.params)) if src.kind == "builtin" else load_mesh(src.path)
    )
    return Scene(meshes=(SceneMesh(mesh),))


def build_scene(job: Job, base=None):
    """The Scene of one job: its source with the sweep point applied.

    ``base`` is the source's Scene when already loaded (the worker caches them).
    """
    from glshade.scene import camera as camera_mod

    scene = base if base is not None else _load_source(job.source)
    changes = {}
    if job.method is not None:
        changes["method"] = job.method
    if job.size is not None:
        changes["size"] = tuple(job.size)
    if job.samples is not None:
        changes["samples"] = job.samples
    if changes:
        scene = scene.with_render(**changes)
    if job.lights is not None:
        scene = replace(scene, lights=tuple(job.lights))
    if job.view is not None or job.elevation is not None:
        cam = scene.camera
        if cam is None:
            w, h = scene.render.size
            cam = camera_mod.auto_camera(scene.bounds, w / h, points=scene.points)
        azimuth = 360.0 * job.view / job.views if job.view is not None else 0.0
        cam, rot = orbit(cam, azimuth, job.elevation)
        lights = scene.lights
        if job.light_frame == "camera":
            import numpy as np

            lights = _orbit_lights(lights, rot, np.asarray(cam.target, dtype=np.float64))
        scene = replace(scene, camera=cam, lights=lights)
    return scene


# --- the worker side ---------------------------------------------------------------------


class Worker:
    """One worker's state: its Renderer (made on first use) and recently loaded inputs."""

    CACHE = 4

    def __init__(self, backend: str = "auto", renderer=None) -> None:
        self.backend = backend
        self.renderer = renderer
        self._owns = renderer is None
        self._sources: OrderedDict = OrderedDict()
        self.name = f"{socket.gethostname()}:{os.getpid()}"

    def _renderer(self):
        if self.renderer is None:
            from glshade.gpu.renderer import Renderer

            self.renderer = Renderer(self.backend)
        return self.renderer

    def _base(self, src: Source):
        key = (src.kind, src.path, src.builtin, src.params)
        mtime = os.stat(src.path).st_mtime_ns if src.path and os.path.exists(src.path) else None
        hit = self._sources.get(key)
        if hit is None or hit[0] != mtime:
            try:
                hit = (mtime, _load_source(src), None)
            except GlshadeError as exc:  # a bad input fails once per worker, not per view
                hit = (mtime, None, exc)
            self._sources[key] = hit
            while len(self._sources) > self.CACHE:
                self._sources.popitem(last=False)
        self._sources.move_to_end(key)
        if hit[2] is not None:
            raise hit[2]
        return hit[1]

    def run(self, job: Job) -> dict:
        """Render one job and write its output; a record for the manifest, never raises
        for a bad input (a missing GL raises BackendError: no job could succeed)."""
        t0 = time.perf_counter()
        rec = {
            "input": job.source.spec,
            "kind": job.source.kind,
            "params": job.params,
            "output": job.output,
            "status": "ok",
            "error": None,
        }
        try:
            scene = build_scene(job, self._base(job.source))
            result = self._renderer().render(scene)
            _save(job, result)
            s = scene.render
            rec["render"] = {"method": s.method, "size": list(s.size), "samples": s.samples}
            rec["triangles"] = sum(d["triangles"] for d in result.info["draws"])
        except BackendError:
            raise
        except GlshadeError as exc:
            rec.update(status="error", error=str(exc))
        except Exception as exc:  # a bug or a library's bare error: report it, go on
            rec.update(status="error", error=f"{type(exc).__name__}: {exc}")
        rec["seconds"] = round(time.perf_counter() - t0, 6)
        rec["finished"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")
        rec["worker"] = self.name
        return rec

    def run_many(self, jobs: Sequence[Job]) -> list[dict]:
        return [self.run(job) for job in jobs]

    def release(self) -> None:
        if self.renderer is not None and self._owns:
            self.renderer.release()
        self.renderer = None
        self._sources.clear()


def _save(job: Job, result) -> None:
    from glshade.imaging.image import save_image

    save_image(job.output, result.color, encoding=job.encoding)


_LOCAL = threading.local()


def worker_state(backend: str = "auto") -> Worker:
    """This thread's :class:`Worker` (and so its one GL context), made on first use.

    Pool processes and Dask workers call it for every chunk: the context lives as long as
    the process (or the thread: a GL context is current on one thread).
    """
    w = getattr(_LOCAL, "worker", None)
    if w is None or w.backend != backend:
        if w is not None:
            w.release()
        w = Worker(backend)
        _LOCAL.worker = w
    return w


def render_chunk(jobs: Sequence[Job], backend: str = "auto") -> list[dict]:
    """Render a chunk of jobs with this process's (thread's) worker: the function the
    local pool and Dask run. A missing GL comes back as one ``fatal`` record."""
    try:
        return worker_state(backend).run_many(jobs)
    except BackendError as exc:
        return [{"fatal": str(exc), "worker": f"{socket.gethostname()}:{os.getpid()}"}]


# --- the parent side ---------------------------------------------------------------------


@dataclass
class Summary:
    """What a batch run did."""

    planned: int = 0
    skipped: int = 0
    ok: int = 0
    failed: int = 0
    seconds: float = 0.0
    manifest: str = ""
    workers: str = ""
    errors: list = field(default_factory=list)

    @property
    def rendered_per_second(self) -> float:
        return self.ok / self.seconds if self.seconds > 0 else 0.0


def _chunks(jobs: Sequence[Job], size: int) -> list[list[Job]]:
    return [list(jobs[i : i + size]) for i in range(0, len(jobs), size)]


def _chunk_size(n: int, workers: int) -> int:
    return max(1, min(16, math.ceil(n / max(1, 4 * workers))))


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    dask: bool = False,
    backend: str = "auto",
    resume: bool = True,
    manifest: str | os.PathLike | None = None,
    progress: bool = True,
    start_method: str = "spawn",
    chunk_size: int | None = None,
    renderer=None,
    on_record: Callable[[dict], None] | None = None,
) -> Summary:
    """Render jobs and write their manifest.

    Parameters
    ----------
    jobs : sequence of Job
        From :func:`plan`.
    workers : int, optional
        Processes (default ``os.cpu_count()``); ``1`` renders in this process. With
        ``dask`` and no ``scheduler``: the number of ``LocalCluster`` workers.
    scheduler : str, optional
        A Dask scheduler address (``tcp://HOST:PORT``): render on that cluster.
    dask : bool
        Use Dask even without ``scheduler`` (an in-process ``LocalCluster``).
    backend : {"auto", "egl", "osmesa"}
    resume : bool
        Skip jobs whose output exists (default). ``False`` renders everything again and
        starts a fresh manifest.
    manifest : path, optional
        Default: ``manifest.jsonl`` in the first job's output directory.
    progress : bool
        Draw :class:`glshade.tools.progress.Progress` on stderr.
    start_method : {"spawn", "forkserver"}
        How the local pool starts processes (never ``fork``).
    chunk_size : int, optional
        Jobs per task (default: enough for about 4 tasks per worker, at most 16).
    renderer : Renderer, optional
        With ``workers = 1``: render with this one (not released) instead of a new one.
    on_record : callable, optional
        Called with every manifest record as it is written.

    Raises
    ------
    BackendError
        No worker could make a GL context (the run stops; the manifest has what finished).
    """
    from glshade.tools.progress import Progress

    if start_method not in START_METHODS:
        raise SceneError(
            f"start method {start_method!r} is not allowed; use one of: {', '.join(START_METHODS)}"
            " (fork would copy a GL context into the child)"
        )
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise SceneError(f"--workers {workers} must be >= 1")
    summary = Summary(planned=len(jobs))
    if not jobs:
        return summary
    mpath = Path(manifest) if manifest is not None else Path(jobs[0].output).parent / MANIFEST
    summary.manifest = str(mpath)
    mpath.parent.mkdir(parents=True, exist_ok=True)
    invalid = [j for j in jobs if j.source.kind == "invalid"]
    todo = [
        j for j in jobs if j.source.kind != "invalid" and not (resume and os.path.exists(j.output))
    ]
    summary.skipped = len(jobs) - len(todo) - len(invalid)
    t0 = time.perf_counter()
    told: set = set()
    with open(mpath, "a" if resume else "w", encoding="utf-8") as mf:

        def record(rec: dict) -> None:
            mf.write(json.dumps(rec, default=str) + "\n")
            mf.flush()
            if rec["status"] == "ok":
                summary.ok += 1
            else:
                summary.failed += 1
                summary.errors.append(rec)
                said = (rec["input"], rec["error"])
                if progress and said not in told:
                    told.add(said)
                    print(f"batch: error: {rec['error']}", file=sys.stderr)
            if on_record is not None:
                on_record(rec)

        seen_invalid = set()
        for j in invalid:  # one line per bad input, not per sweep point
            if j.source.spec in seen_invalid:
                continue
            seen_invalid.add(j.source.spec)
            record(
                {
                    "input": j.source.spec,
                    "kind": "invalid",
                    "params": {},
                    "output": None,
                    "status": "error",
                    "error": j.source.error,
                    "seconds": 0.0,
                    "finished": _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds"),
                    "worker": None,
                }
            )
        if not todo:
            summary.seconds = time.perf_counter() - t0
            return summary
        size = chunk_size or _chunk_size(len(todo), workers)
        chunks = _chunks(todo, size)
        with Progress(len(todo), "batch", enabled=progress) as bar:

            def take(records: list[dict]) -> None:
                for rec in records:
                    if "fatal" in rec:
                        raise BackendError(f"worker {rec['worker']}: {rec['fatal']}")
                    record(rec)
                if records:
                    bar.update(len(records), label=Path(records[-1]["output"]).name)

            if scheduler is not None or dask:
                from glshade.tools.distributed import run_chunks

                summary.workers = run_chunks(
                    chunks, take, backend=backend, scheduler=scheduler, workers=workers
                )
            elif workers == 1:
                summary.workers = "1 (in process)"
                w = Worker(backend, renderer)
                try:
                    for chunk in chunks:
                        take(w.run_many(chunk))
                finally:
                    w.release()
            else:
                summary.workers = f"{workers} processes ({start_method})"
                _run_pool(chunks, take, backend, workers, start_method)
    summary.seconds = time.perf_counter() - t0
    return summary


def _run_pool(chunks, take, backend: str, workers: int, start_method: str) -> None:
    """Chunks over a spawn/forkserver process pool, at most 2 per worker in flight. A
    worker that dies breaks the pool: the chunks in flight are reported as failed and a
    new pool takes the rest."""
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = mp.get_context(start_method)
    pending = list(reversed(chunks))
    while pending:
        pool = ProcessPoolExecutor(max_workers=min(workers, len(pending)), mp_context=ctx)
        inflight: dict = {}
        broken = False
        try:
            while pending or inflight:
                while pending and len(inflight) < 2 * workers and not broken:
                    chunk = pending.pop()
                    inflight[pool.submit(render_chunk, chunk, backend)] = chunk
                if not inflight:
                    break
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for fut in done:
                    chunk = inflight.pop(fut)
                    try:
                        records = fut.result()
                    except BrokenProcessPool as exc:
                        broken = True
                        records = [_died(job, exc) for job in chunk]
                    take(records)
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)


def _died(job: Job, exc: BaseException) -> dict:
    return {
        "input": job.source.spec,
        "kind": job.source.kind,
        "params": job.params,
        "output": job.output,
        "status": "error",
        "error": f"the worker process died while rendering this chunk ({exc})",
        "seconds": 0.0,
        "finished": _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds"),
        "worker": None,
    }


# --- the command line --------------------------------------------------------------------


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """The ``glshade batch`` options."""
    from glshade.tools.cli import parse_size

    parser.add_argument(
        "inputs",
        nargs="+",
        metavar="INPUT",
        help="mesh files, scene .toml files, directories, globs ('meshes/*.obj', quoted) "
        "or builtin:NAME[:key=value,...] (e.g. builtin:sphere:segments=17,rings=5)",
    )
    parser.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory")
    sweep = parser.add_argument_group("sweep (every combination is one output)")
    sweep.add_argument(
        "--methods",
        metavar="A,B",
        help="comma-separated shading methods, or 'all' (default: the input's own)",
    )
    sweep.add_argument(
        "--lights",
        nargs="+",
        metavar="SET",
        help="light sets, each LIGHT[+LIGHT...] with LIGHT = directional:X,Y,Z[:I] or "
        "point:X,Y,Z[:I]; give them after the inputs (default: the input's lights)",
    )
    sweep.add_argument("--turntable", type=int, metavar="N", help="N views orbiting the target")
    sweep.add_argument(
        "--elevation", type=float, metavar="DEG", help="camera elevation for the views (degrees)"
    )
    sweep.add_argument(
        "--light-frame",
        choices=LIGHT_FRAMES,
        default="camera",
        help="turntable lights orbit with the camera (default) or stay in the world",
    )
    render = parser.add_argument_group("render settings (default: the input's own)")
    render.add_argument("--size", type=parse_size, metavar="WxH")
    render.add_argument("--samples", type=int, metavar="N", help="MSAA samples, 0 = off")
    render.add_argument("--format", choices=FORMATS, default="png", help="png (8-bit) or npy")
    render.add_argument("--encoding", choices=("srgb", "linear"), default="srgb")
    run = parser.add_argument_group("execution")
    run.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes (default: all cores; 1 = this process); with --dask the "
        "LocalCluster size",
    )
    run.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler, e.g. tcp://10.0.0.5:8786")
    run.add_argument(
        "--dask", action="store_true", help="use an in-process Dask LocalCluster of --workers"
    )
    run.add_argument("--backend", choices=("auto", "egl", "osmesa"), default="auto")
    run.add_argument(
        "--resume",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="skip outputs that exist (default); --no-resume renders all, fresh manifest",
    )
    run.add_argument("--manifest", metavar="PATH", help="default: DIR/manifest.jsonl")
    run.add_argument("--recursive", action="store_true", help="search directories recursively")
    run.add_argument("--start-method", choices=START_METHODS, default="spawn")
    run.add_argument("--chunk-size", type=int, metavar="N", help="jobs per task")
    run.add_argument("--dry-run", action="store_true", help="list the outputs, render nothing")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def _methods(text: str | None) -> list[str] | None:
    from glshade.scene.model import METHODS

    if text is None:
        return None
    if text.strip() == "all":
        return list(METHODS)
    return [m.strip() for m in text.split(",") if m.strip()]


def run(args: argparse.Namespace) -> int:
    """``glshade batch``: 0 when every job rendered, 1 when some failed (see the manifest)."""
    jobs = plan(
        expand_inputs(args.inputs, recursive=args.recursive),
        args.out,
        methods=_methods(args.methods),
        light_sets=args.lights,
        turntable=args.turntable,
        elevation=args.elevation,
        light_frame=args.light_frame,
        size=args.size,
        samples=args.samples,
        fmt=args.format,
        encoding=args.encoding,
    )
    if args.dry_run:
        for j in jobs:  # one line per job: state, input, output (or why it is invalid)
            if j.source.kind == "invalid":
                print(f"invalid\t{j.source.spec}\t{j.source.error}")
            else:
                state = "exists" if os.path.exists(j.output) else "todo"
                print(f"{state}\t{j.source.spec}\t{j.output}")
        return 0
    s = run_jobs(
        jobs,
        workers=args.workers,
        scheduler=args.scheduler,
        dask=args.dask,
        backend=args.backend,
        resume=args.resume,
        manifest=args.manifest,
        progress=not args.quiet,
        start_method=args.start_method,
        chunk_size=args.chunk_size,
    )
    print(
        f"batch: {s.ok} rendered, {s.skipped} skipped (done before), {s.failed} failed "
        f"in {s.seconds:.1f} s ({s.rendered_per_second:.1f} frames/s; {s.workers or '-'}); "
        f"manifest {s.manifest}",
        file=sys.stderr,
    )
    return 1 if s.failed else 0
