"""Batch workers: render a job's scene (:mod:`glshade.tools.batch.scenes`) with this
process's one GL context, write the image, and return the manifest record.

The local pool and Dask both run :func:`render_chunk`; each worker keeps its Renderer in a
module global (one per thread, since a GL context is current on one thread) and the last
few loaded inputs, so the views and methods of one mesh load it once.
"""

from __future__ import annotations

import datetime as _dt
import os
import socket
import threading
import time
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import replace

from glshade.errors import BackendError, GlshadeError, SceneError
from glshade.tools.batch.dataset import pose_record
from glshade.tools.batch.planning import Job, Source
from glshade.tools.batch.scenes import build_scene, load_source
from glshade.tools.stopping import uninterrupted


def now_utc() -> str:
    """The current UTC time as the manifest writes it (ISO 8601, milliseconds)."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")


# --- the worker side ---------------------------------------------------------------------


class Worker:
    """One worker's state: its Renderer (made on first use) and recently loaded inputs."""

    CACHE = 4

    def __init__(self, backend: str = "auto", renderer=None, device: int | None = None) -> None:
        self.backend = backend
        self.device = device  # the EGL device (None: $GLSHADE_EGL_DEVICE, else the first)
        self.renderer = renderer
        self._owns = renderer is None
        self._sources: OrderedDict = OrderedDict()
        self._prepared = None  # (key, Prepared) of the last render, for its next view
        self.name = f"{socket.gethostname()}:{os.getpid()}"

    def source_triangles(self, job: Job) -> int:
        """Triangles of the input of ``job`` (loaded and kept, as its render would; 0 where
        it does not load: its render then records the error)."""
        try:
            scene = self._base(job.source)
        except GlshadeError:
            return 0
        return sum(len(m.mesh.faces) for m in scene.meshes)

    def _renderer(self):
        if self.renderer is None:
            from glshade.gpu.renderer import Renderer

            self.renderer = Renderer(self.backend, device=self.device)
        return self.renderer

    def _base(self, src: Source):
        key = (src.kind, src.path, src.builtin, src.params)
        mtime = os.stat(src.path).st_mtime_ns if src.path and os.path.exists(src.path) else None
        hit = self._sources.get(key)
        if hit is None or hit[0] != mtime:
            try:
                hit = (mtime, load_source(src), None)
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
        rec, write, t0 = self._start(job)
        return self._finish(rec, t0, write)

    def run_many(self, jobs: Sequence[Job]) -> list[dict]:
        """Render jobs in order, each one's file written on a background thread while the
        next renders (at most :attr:`WRITES_IN_FLIGHT` writes pending), so the GL does not
        wait for zlib. A record is complete — ``ok`` only once its file is in place — when
        it is returned.

        However it leaves (Ctrl-C included, wherever it lands: in a render, in starting the
        writer thread, in waiting for a write), no write is running or can still start
        once it has left: the caller may read the disk and settle the manifest."""
        from concurrent.futures import ThreadPoolExecutor

        out: list[dict] = []
        pending: list = []
        writes = _Writes()
        pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="glshade-write")
        stopping = True
        try:
            for job in jobs:
                rec, write, t0 = self._start(job)
                fut = pool.submit(writes.wrap(write)) if write is not None else None
                pending.append((rec, t0, fut.result if fut is not None else None))
                while len(pending) > self.WRITES_IN_FLIGHT:
                    out.append(self._finish(*pending.pop(0)))
            while pending:
                out.append(self._finish(*pending.pop(0)))
            stopping = False
        finally:

            def stop() -> None:
                writes.stop()  # the one guarantee: no write runs or starts after this
                pool.shutdown(wait=not stopping, cancel_futures=True)

            uninterrupted(stop, reraise=not stopping)
        return out

    WRITES_IN_FLIGHT = 2

    def _start(self, job: Job):
        """Render a job: ``(record, write, t0)`` with ``write`` the callable that writes
        its files (None when the render failed; the record then says why)."""
        t0 = time.perf_counter()
        rec: dict[str, object] = {
            "input": job.source.spec,
            "kind": job.source.kind,
            "params": job.params,
            "output": job.output,
            "status": "ok",
            "error": None,
            "job": job.fingerprint,
        }
        write = None
        try:
            base = self._base(job.source)
            scene = build_scene(job, base)
            result = self._render(scene, base, job)
            s = scene.render
            rec["render"] = {"method": s.method, "size": list(s.size), "samples": s.samples}
            rec["triangles"] = sum(d["triangles"] for d in result.info["draws"])
            if job.view is not None:
                rec["frame"] = pose_record(job, replace(scene, camera=result.frame.camera))

            def write() -> None:
                _save(job, result)

        except BackendError:
            raise
        except Exception as exc:
            _failed(rec, exc)
        return rec, write, t0

    def _finish(self, rec: dict, t0: float, write) -> dict:
        """Run ``write`` (the write itself, or waiting for it) and complete the record."""
        try:
            if write is not None:
                write()
        except Exception as exc:
            _failed(rec, exc)
        rec["seconds"] = round(time.perf_counter() - t0, 6)
        rec["finished"] = now_utc()
        rec["worker"] = self.name
        return rec

    def _render(self, scene, base, job):
        """Render a job's scene. Views of one input (the same loaded scene and render
        settings, lights of the same types, the same projection) reuse the last prepared
        scene: :meth:`~glshade.gpu.renderer.Renderer.set_camera` with the view's camera and
        lights instead of a new setup — the same image, bit for bit."""
        from glshade.imaging.outputs_io import color_read

        r = self._renderer()
        cam = scene.camera
        names = tuple(name for name, _ in job.outputs)
        key = (
            base,
            names,
            job.normal_space,
            scene.render,
            tuple(li.type for li in scene.lights),
            None if cam is None else cam.orthographic,
        )
        last = self._prepared
        if last is not None and last[0] == key and cam is not None:
            prepared = last[1]
            same_lights = prepared.scene.lights == scene.lights
            r.set_camera(prepared, cam, None if same_lights else scene.lights)
        else:
            self._release_prepared()
            prepared = r.prepare(scene, outputs=names, normal_space=job.normal_space)
            self._prepared = (key, prepared)
        # an 8-bit PNG colour alone is encoded on the GPU and read as 8 bits (4 B/px); the
        # draw may then leave the MSAA resolve to that pass (Renderer.draw)
        color = color_read(job.output, job.outputs, job.encoding)
        r.draw(prepared, resolve=color == "float")
        return r.read(prepared, color=color)

    def _release_prepared(self) -> None:
        if self._prepared is not None:
            self._prepared[1].release()
        self._prepared = None

    def release(self) -> None:
        self._release_prepared()
        if self.renderer is not None and self._owns:
            self.renderer.release()
        self.renderer = None
        self._sources.clear()


class _Writes:
    """The background writes of one :meth:`Worker.run_many`, counted here rather than
    through the executor's threads: a Ctrl-C that lands in ``Thread.start`` leaves a
    running writer thread that the executor's ``shutdown(wait=True)`` does not know of."""

    def __init__(self) -> None:
        self._lock = threading.Condition(threading.Lock())
        self._running = 0
        self._stopped = False

    def wrap(self, write):
        """``write`` as the writer thread runs it: skipped once :meth:`stop` was called."""

        def run() -> None:
            with self._lock:
                if self._stopped:
                    raise _Cancelled("the batch stopped before this write began")
                self._running += 1
            try:
                write()
            finally:
                with self._lock:
                    self._running -= 1
                    self._lock.notify_all()

        return run

    def stop(self) -> None:
        """Let no write begin from now on, and return once the running ones are done
        (safe to call again, e.g. after an interrupt inside it)."""
        with self._lock:
            self._stopped = True
            while self._running:
                self._lock.wait()


class _Cancelled(Exception):
    """A write skipped because its batch stopped (nobody waits for its result)."""


def _failed(rec: dict, exc: Exception) -> None:
    rec.pop("frame", None)
    if isinstance(exc, GlshadeError):
        rec.update(status="error", error=str(exc))
    else:  # a bug or a library's bare error: report it, go on
        rec.update(status="error", error=f"{type(exc).__name__}: {exc}")


def _save(job: Job, result) -> None:
    from glshade.imaging.outputs_io import save_color, write_outputs

    if job.outputs == (("color", None),) and not job.output.endswith(".npz"):
        save_color(job.output, result, encoding=job.encoding, compression=job.compression)
        return
    depth_scale = job.depth_scale  # "auto" is settled by the runner before jobs render
    if isinstance(depth_scale, str):
        raise SceneError(f"--depth-scale {depth_scale!r} must be a positive number")
    write_outputs(
        result,
        job.output,
        job.outputs,
        encoding=job.encoding,
        compression=job.compression,
        depth_scale=depth_scale,
    )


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


def error_record(job: Job, error: str | None = None) -> dict:
    """The manifest record of ``job`` with status ``error`` (``error`` the reason), no
    output written and no worker named: the base that the runner fills in or turns into an
    ``ok`` record."""
    return {
        "input": job.source.spec,
        "kind": job.source.kind,
        "params": job.params,
        "output": job.output,
        "status": "error",
        "error": error,
        "job": job.fingerprint,
        "seconds": 0.0,
        "finished": now_utc(),
        "worker": None,
    }


def died_record(job: Job, exc: BaseException) -> dict:
    """The manifest record of a job whose worker process died (or was lost)."""
    return error_record(job, f"the worker process died while rendering this chunk ({exc})")
