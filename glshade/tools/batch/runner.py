"""Batch runs: the jobs handed to an executor, the manifest written as records arrive.

The manifest (``manifest.jsonl`` in the output directory) gets one JSON line per job run;
a resumed run appends, and the last line for an output is its state.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from glshade.errors import BackendError, SceneError
from glshade.tools.batch.dataset import write_poses
from glshade.tools.batch.executors import START_METHODS, run_in_process, run_pool
from glshade.tools.batch.planning import MANIFEST, Job
from glshade.tools.batch.workers import now_utc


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
                    "finished": now_utc(),
                    "worker": None,
                }
            )
        if not todo:
            summary.seconds = time.perf_counter() - t0
            summary.poses = write_poses(jobs, mpath)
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
                from glshade.tools.batch.distributed import run_chunks

                summary.workers = run_chunks(
                    chunks, take, backend=backend, scheduler=scheduler, workers=workers
                )
            elif workers == 1:
                summary.workers = run_in_process(chunks, take, backend, renderer)
            else:
                summary.workers = run_pool(chunks, take, backend, workers, start_method)
    summary.seconds = time.perf_counter() - t0
    summary.poses = write_poses(jobs, mpath)
    return summary
