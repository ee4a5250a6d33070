"""Batch runs: the jobs handed to an executor, the manifest written as records arrive.

The manifest (``manifest.jsonl`` in the output directory) gets one JSON line per job run;
a resumed run appends, and the last line for an output is its state.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

from glshade.errors import BackendError, GlshadeError, SceneError
from glshade.files import writable_folder
from glshade.tools.batch.dataset import Frames, write_poses
from glshade.tools.batch.depthrange import settle_depth_scale
from glshade.tools.batch.executors import START_METHODS, run_adaptive, run_in_process, run_pool
from glshade.tools.batch.manifest import Manifest, last_records
from glshade.tools.batch.planning import MANIFEST, Job
from glshade.tools.batch.workers import error_record, now_utc
from glshade.tools.console import say
from glshade.tools.stopping import uninterrupted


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
    poses: str | None = None  # the transforms.json written for a run with views

    @property
    def rendered_per_second(self) -> float:
        return self.ok / self.seconds if self.seconds > 0 else 0.0


def _chunks(jobs: Sequence[Job], size: int, workers: int = 0) -> list[list[Job]]:
    """``jobs`` in chunks of ``size``; with ``workers`` (the default chunking) the last ones
    shrink, none holding more than the jobs left over ``2 workers`` (guided
    self-scheduling), so that the workers run out of work together: with chunks of a
    fixed size, one process could be left rendering its own chunk and a queued one (up to
    32 views) while the others had finished."""
    out: list[list[Job]] = []
    i = 0
    while i < len(jobs):
        k = size if workers < 1 else max(1, min(size, math.ceil((len(jobs) - i) / (2 * workers))))
        out.append(list(jobs[i : i + k]))
        i += k
    return out


#: Jobs each worker of a local pool must have before a pool pays for its start: spawning a
#: process, importing glshade and making its GL context took about 16 s per pool on Mesa
#: llvmpipe (LLVM 15.0.6) with 2 busy cores, where one process renders 11-16 views/s of a
#: 128x128 sphere (benchmarks/batch_workers.py: 100 views 6.7 s in one process, 25.1 s on
#: 2 workers; 400 views 25.6 s against 35.4 s), so a worker must take on several
#: hundred views before it gives back its start.
JOBS_PER_WORKER = 500


def default_workers(jobs: int, cpus: int) -> int:
    """The worker processes a run of ``jobs`` gets by default: one (this process) unless
    every worker of a pool would have :data:`JOBS_PER_WORKER` jobs, at most ``cpus``."""
    return max(1, min(cpus, jobs // JOBS_PER_WORKER))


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
    devices: Sequence[int] | None = None,
) -> Summary:
    """Render jobs and write their manifest.

    Parameters
    ----------
    jobs : sequence of Job
        From :func:`plan`.
    workers : int, optional
        Processes; ``1`` renders in this process. Default: this process, with a pool of
        the usable CPUs less one beside it where the run is long enough to pay for its
        start (:data:`~glshade.tools.batch.executors.POOL_RULE`); with ``devices``, from the
        work left (:func:`default_workers`: one process unless each worker of a pool would
        have :data:`JOBS_PER_WORKER` jobs, at most the usable CPUs). With ``dask`` and no
        ``scheduler``: the number of ``LocalCluster`` workers (default the usable CPUs).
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
        Jobs per task, every task (default: enough for about 4 tasks per worker, at most
        16, the last ones shrinking so that the workers finish together: :func:`_chunks`).
    renderer : Renderer, optional
        With ``workers = 1``, or as this process's own share of a local pool: render with
        this one (not released) instead of a new one.
    on_record : callable, optional
        Called with every manifest record as it is written.
    devices : sequence of int, optional
        EGL devices to render on (``--device N``, ``--devices 0,1``): the pool's workers
        take them in turn, one process renders on the first. Checked before any work (an
        index that does not exist is one BackendError naming how many there are).

    Raises
    ------
    BackendError
        No worker could make a GL context (the run stops; the manifest has what finished).
    GlshadeError
        The manifest cannot be opened or written (a directory, a read-only folder, a full
        disk); the run stops.
    KeyboardInterrupt
        Ctrl-C, or SIGTERM where the CLI turned it into one: the workers are stopped
        first, and the manifest then gets a true last line for every job that was in
        progress (``ok`` for an output written before the stop).

    Notes
    -----
    The manifest's last line per output always agrees with the disk: an output is ``ok``
    there exactly when its file is complete. A job whose worker died (SIGKILL, out of
    memory) after writing its file is recorded ``ok``; on resume, an output found on disk
    whose last line is not ``ok`` (its record was lost when an earlier run was killed)
    gets an ``ok`` line saying so, and is not rendered again.
    """
    from glshade.tools.progress import Progress

    if start_method not in START_METHODS:
        raise SceneError(
            f"start method {start_method!r} is not allowed; use one of: {', '.join(START_METHODS)}"
            " (fork would copy a GL context into the child)"
        )
    chosen = workers is None  # from the job's size, once the work left is known
    workers = usable_cpus() if workers is None else int(workers)
    if workers < 1:
        raise SceneError(f"--workers {workers} must be >= 1")
    if chunk_size is not None and (
        isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1
    ):
        raise SceneError(f"--chunk-size {chunk_size!r} must be a whole number of jobs >= 1")
    summary = Summary(planned=len(jobs))
    devices = _check_devices(devices, backend, scheduler is not None or dask)
    if not jobs:
        return summary
    jobs = settle_depth_scale(jobs)  # a depth PNG that cannot hold the range: refused now
    mpath = Path(manifest) if manifest is not None else Path(jobs[0].output).parent / MANIFEST
    summary.manifest = str(mpath)
    _check_output_folder(Path(jobs[0].output).parent)
    records = last_records(mpath) if resume else {}
    before = {k: str(rec.get("status")) for k, rec in records.items()}
    if workers > usable_cpus() and scheduler is None:
        say(
            f"batch: --workers {workers} capped at {usable_cpus()}, the CPUs this process "
            "may use (each worker renders on the CPU with its own GL context; more "
            "processes than cores only take turns)"
        )
        workers = usable_cpus()
    invalid = [j for j in jobs if j.source.kind == "invalid"]
    found: dict[str, tuple[int, int]] = {}  # output -> (inode, mtime) before this run
    todo: list[Job] = []
    done_before: list[Job] = []
    done_file = {j.output: j.done_file for j in jobs if j.source.kind != "invalid"}
    for j in jobs:
        if j.source.kind == "invalid":
            continue
        st = _stat(done_file[j.output])
        if st is not None:
            found[j.output] = st
        (done_before if st is not None and resume else todo).append(j)
    _same_job(done_before, records, Path(jobs[0].output).parent)
    summary.skipped = len(jobs) - len(todo) - len(invalid)
    t0 = time.perf_counter()
    told: set = set()
    recorded: set[str] = set()
    frames = Frames()
    by_output = {j.output: j for j in jobs}

    def fresh(output: str) -> bool:
        """Whether the job of ``output`` was finished by this run (its last file is one
        this run wrote; atomic writes: then it is whole)."""
        st = _stat(done_file.get(output, output))
        return st is not None and st != found.get(output)

    with Manifest(mpath, append=resume) as mf:

        def record(rec: dict, count: bool = True) -> None:
            if rec["status"] == "error" and rec.get("output") and fresh(rec["output"]):
                rec = _written(rec, f"the output was written before this error: {rec['error']}")
            if rec.get("output") in by_output:  # every ok line of a view carries its frame
                rec = frames.add(rec, by_output[rec["output"]])
            mf.write(rec)
            if rec.get("output"):
                recorded.add(rec["output"])
            if not count:
                return
            if rec["status"] == "ok":
                summary.ok += 1
            else:
                summary.failed += 1
                summary.errors.append(rec)
                said = (rec["input"], rec["error"])
                if progress and said not in told:
                    told.add(said)
                    say(f"batch: error: {rec['error']}")
            if on_record is not None:
                on_record(rec)

        for j in done_before:  # resumed: outputs on disk whose last line is not ok
            if before.get(j.output) != "ok":
                note = "found on disk (finished by an earlier run whose record was lost)"
                record(_written(error_record(j), note), count=False)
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
                    "finished": now_utc(),
                    "worker": None,
                }
            )
        if not todo:
            summary.seconds = time.perf_counter() - t0
            summary.poses = write_poses(jobs, mpath, frames)
            return summary
        adaptive = chosen and scheduler is None and not dask and not devices
        if chosen and not adaptive:
            workers = default_workers(len(todo), workers)
        if chunk_size:
            chunks = _chunks(todo, chunk_size)
        else:
            chunks = _chunks(todo, _chunk_size(len(todo), workers), workers if workers > 1 else 0)
        with Progress(len(todo), "batch", enabled=progress) as bar:

            def take(records: list[dict]) -> None:
                for rec in records:
                    if "fatal" in rec:
                        raise BackendError(f"worker {rec['worker']}: {rec['fatal']}")
                    record(rec)
                if records:
                    bar.update(len(records), label=Path(records[-1]["output"]).name)

            try:
                if scheduler is not None or dask:
                    from glshade.tools.batch.distributed import run_chunks

                    summary.workers = run_chunks(
                        chunks, take, backend=backend, scheduler=scheduler, workers=workers
                    )
                elif adaptive:  # here, joined by a pool where the rest measures worth it
                    summary.workers = run_adaptive(
                        chunks, take, backend, workers, start_method, renderer
                    )
                elif workers == 1:
                    first = devices[0] if devices else None
                    summary.workers = run_in_process(chunks, take, backend, renderer, first)
                else:
                    summary.workers = run_pool(
                        chunks, take, backend, workers, start_method, devices, renderer
                    )
            except BaseException as exc:  # the workers are stopped: make the manifest true
                if not mf.failed:  # to its end even if another Ctrl-C lands in it
                    settle = partial(_settle, todo, recorded, before, fresh, record, exc)
                    uninterrupted(settle, reraise=False)
                raise
    summary.seconds = time.perf_counter() - t0
    summary.poses = write_poses(jobs, mpath, frames)
    return summary


def _settle(todo, recorded, before, fresh, record, exc: BaseException) -> None:
    """After a stop: an ``ok`` line for each unrecorded job whose output this run wrote,
    and an ``error`` line where the manifest's last word was ``ok`` but the file is gone;
    jobs that never started and have no line keep none. Safe to call again (an output
    already recorded is left alone)."""
    why = "interrupted" if isinstance(exc, KeyboardInterrupt) else f"stopped ({exc})"
    for j in todo:
        if j.output in recorded:
            continue
        if fresh(j.output):
            note = f"written; the run was {why} before its record"
            record(_written(error_record(j), note), count=False)
        elif before.get(j.output) == "ok":
            why_error = f"the run was {why} before this output was made"
            record(error_record(j, why_error), count=False)


def _check_devices(devices, backend: str, dask: bool) -> tuple[int, ...]:
    """The EGL devices of a run, each checked to exist (one context on the highest)."""
    if not devices:
        return ()
    from glshade.gpu.context import create_context, device_index

    indices = []
    for d in devices:
        n = device_index(d)
        assert n is not None, "device_index of a given device is its number"
        indices.append(n)
    out = tuple(indices)
    if dask:
        raise SceneError(
            "--devices applies to this machine's workers; on Dask give each worker its "
            "device with GLSHADE_EGL_DEVICE=N in its environment"
        )
    create_context("egl" if backend == "auto" else backend, max(out)).release()
    return out


def _same_job(done: Sequence[Job], records: dict, folder: Path) -> None:
    """Refuse to resume into outputs that another job made: an output on disk whose last
    ok record names a different job (another sweep, camera, size, outputs or method)."""
    differ = []
    for j in done:
        rec = records.get(j.output, {})
        old = rec.get("job") if rec.get("status") == "ok" else None
        if old is not None and old != j.fingerprint:
            differ.append((j, old))
    if not differ:
        return
    j, old = differ[0]
    new = j.fingerprint
    keys = sorted(set(old) | set(new), key=lambda k: (k != "params", k))
    key = next(k for k in keys if old.get(k) != new.get(k))
    a, b = old.get(key), new.get(key)
    if key == "params" and isinstance(a, dict) and isinstance(b, dict):
        sub = next(k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k))
        key, a, b = f"params.{sub}", a.get(sub), b.get(sub)
    raise GlshadeError(
        f"-o {folder}: {len(differ)} of the outputs there are from a different job "
        f"({Path(j.output).name}: {key} = {json.dumps(a)} there, {json.dumps(b)} in this run); "
        "--no-resume renders this job afresh with a new manifest, or write into another folder"
    )


def _written(rec: dict, note: str) -> dict:
    """``rec`` turned into the ``ok`` record of an output that is on disk, whole."""
    return {**rec, "status": "ok", "error": None, "note": note}


def _stat(path: str) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_ino, st.st_mtime_ns)


def _check_output_folder(folder: Path) -> None:
    """Refuse an output folder that is a file or cannot be written, before any work."""
    writable_folder(folder, "-o")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise GlshadeError(f"-o {folder}: cannot create the folder ({e.strerror or e})") from None


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1
