"""Batch executors on this machine: in this process, or a spawn/forkserver process pool.

Each takes the chunks of jobs and a ``take(records)`` callback that the parent uses to
write the manifest as chunks finish. Dask is in :mod:`glshade.tools.batch.distributed`.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from functools import partial

from glshade.files import remove_temporaries
from glshade.tools.batch.planning import Job
from glshade.tools.batch.workers import Worker, died_record, render_chunk
from glshade.tools.console import flush_streams
from glshade.tools.stopping import uninterrupted

START_METHODS = ("spawn", "forkserver")


def run_in_process(
    chunks: Sequence[list[Job]],
    take: Callable[[list[dict]], None],
    backend: str,
    renderer=None,
    device: int | None = None,
) -> str:
    """Render every chunk here with one :class:`Worker` (released at the end unless it was
    given ``renderer``), on EGL ``device`` when given. Returns the summary's description of
    the executor."""
    w = Worker(backend, renderer, device=device)
    try:
        for chunk in chunks:
            take(w.run_many(chunk))
    finally:
        w.release()
    return "1 (in process)"


def _init_worker(parent: int, devices: Sequence[int] = (), started=None) -> None:
    """Pool-process initializer: die with the parent, leave Ctrl-C to the parent, and on
    SIGTERM remove the temporary file of a write in progress before exiting; at its end,
    once the pool's loop has returned, skip the interpreter's teardown (:func:`_end_now`).
    With ``devices``, the k-th process started (``started``, a shared counter) renders on
    EGL device ``devices[k % len(devices)]``."""
    import atexit
    import signal

    if devices and started is not None:
        from glshade.gpu.context import DEVICE_ENV

        with started.get_lock():
            k = started.value
            started.value += 1
        os.environ[DEVICE_ENV] = str(devices[k % len(devices)])

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the pool on Ctrl-C
    signal.signal(signal.SIGTERM, _terminated)
    atexit.register(_end_now)
    _die_with_parent()
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)


def _end_now() -> None:
    """A pool process's last exit handler (registered last, so run first): end with
    ``os._exit(0)``. It runs after the pool's loop returned (the parent asked it to stop),
    every result sent and multiprocessing's own finalizers run (``Process._bootstrap``
    calls them before the interpreter's exit); what it skips is tearing the interpreter
    and the GL context down, which the parent waits for in ``shutdown``: about 50 ms at the
    end of a ``glshade batch`` on Mesa llvmpipe, 2 cores (``benchmarks/dataset_job.py``
    reports a batch's time after its last view). A process stopped early
    ends by :func:`_terminated`, a crash by the signal."""
    flush_streams()
    os._exit(0)


def _terminated(signum: int, frame: object) -> None:
    from glshade.files import discard_pending_writes

    discard_pending_writes()
    os._exit(128 + signum)


def _die_with_parent() -> None:
    """Ask Linux to send this process SIGTERM when its parent dies (``PR_SET_PDEATHSIG``),
    so no pool worker outlives a parent killed with SIGKILL. Elsewhere a no-op: the pool's
    own pipes then end the workers when they next look for work."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - no prctl in this libc
        pass


def _stop(pool, timeout: float = 5.0) -> None:
    """End a pool now: SIGTERM to its processes (they remove their temporary files), then
    SIGKILL to any left after ``timeout`` seconds, then the executor's shutdown.

    ``ProcessPoolExecutor`` has no public way to stop running work before Python 3.14
    (``terminate_workers``); its ``_processes`` map is the documented-in-source way in."""
    procs = list(getattr(pool, "_processes", {}).values())
    for p in procs:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + timeout
    for p in procs:
        p.join(max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            p.kill()
            p.join(1.0)
    pool.shutdown(wait=False, cancel_futures=True)


def _submit(pool, fn, *args):
    """``pool.submit`` with SIGINT ignored while it may start a process, so that a new
    worker inherits "ignore Ctrl-C" from its first instruction on (the terminal sends
    SIGINT to the whole process group; the parent alone decides how the run stops)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return pool.submit(fn, *args)
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return pool.submit(fn, *args)
    finally:
        signal.signal(signal.SIGINT, old)


#: The default run (no ``--workers``): ``(jobs, seconds, triangles)``. A pool of the usable
#: CPUs less one starts beside this process at once for at least ``jobs`` jobs; for fewer,
#: after this process has rendered the first two, where the rest would take at least
#: ``seconds`` at the second's pace (a pool process takes about half a second to start, a
#: second on a large mesh); and never for a first input of more than ``triangles``
#: triangles (each process holds its own copy). Even a 235k-triangle mesh, whose views
#: keep llvmpipe's own rasterizer threads busy, renders faster with a second process on 2
#: cores: ``python benchmarks/dataset_job.py --also-extra='--workers 1' --also-extra=
#: '--workers 2'`` on Mesa llvmpipe (LLVM 15.0.6), see docs/performance.md.
POOL_RULE = (200, 2.0, 2_000_000)

#: Jobs this process renders before it decides, below ``POOL_RULE[0]`` jobs (the first
#: pays the setup; the second gives the pace).
PROBE_JOBS = 2


def run_adaptive(
    chunks: Sequence[list[Job]],
    take: Callable[[list[dict]], None],
    backend: str,
    cpus: int,
    start_method: str,
    renderer=None,
) -> str:
    """The default executor: this process alone, or with a pool of ``cpus - 1`` processes
    beside it, as :data:`POOL_RULE` says."""
    many, seconds, most = POOL_RULE
    here = Worker(backend, renderer)
    try:
        rest = [list(c) for c in chunks if c]
        pool = bool(rest) and cpus > 1 and 0 < here.source_triangles(rest[0][0]) <= most
        if pool and sum(map(len, rest)) < many:  # a probe here: the setup, then the pace
            probe, rest[0] = rest[0][:PROBE_JOBS], rest[0][PROBE_JOBS:]
            records = here.run_many(probe)
            take(records)
            rest = [c for c in rest if c]
            pace = float(records[-1].get("seconds", 0.0)) if len(records) > 1 else 0.0
            pool = pace * sum(map(len, rest)) >= seconds
        if pool and rest:
            return run_pool(rest, take, backend, cpus, start_method, here=here)
        for chunk in rest:
            take(here.run_many(chunk))
        return "1 (in process)"
    finally:
        here.release()


def run_pool(
    chunks: Sequence[list[Job]],
    take: Callable[[list[dict]], None],
    backend: str,
    workers: int,
    start_method: str,
    devices: Sequence[int] = (),
    renderer=None,
    here: Worker | None = None,
) -> str:
    """Chunks over a spawn/forkserver process pool, at most 2 per worker in flight.

    Without ``devices`` this process is one of the ``workers``: the pool has one process
    fewer, and whenever its processes have their chunks in flight this one renders the
    next chunk itself (with the worker ``here`` when given, which its caller releases; else
    one of its own, on ``renderer`` when given), so no core waits for a process to start
    and one process start, import and GL context is saved. With ``devices`` every worker
    is a pool process, each on its device.

    A worker that dies breaks the pool: its other workers are stopped and waited for, the
    chunks in flight are reported as failed (the runner turns a job whose file is on disk
    into ``ok``), and a new pool takes the rest. Any exception here (Ctrl-C, SIGTERM turned into
    :class:`KeyboardInterrupt` by the CLI, a manifest that cannot be written) stops every
    worker — SIGTERM, then SIGKILL after 5 s — before it propagates, and the workers die
    with this process even when it is killed with SIGKILL (Linux).
    """
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = mp.get_context(start_method)
    started = ctx.Value("i", 0) if devices else None  # which device the next process takes
    pending = list(reversed(chunks))
    own = here is None and not devices  # this process renders too, with a worker of its own
    if own:
        here = Worker(backend, renderer)
    procs = workers if devices else workers - 1
    while pending:
        pool = ProcessPoolExecutor(
            max_workers=min(procs, len(pending)),
            mp_context=ctx,
            initializer=_init_worker,
            initargs=(os.getpid(), tuple(devices), started),
        )
        inflight: dict = {}
        broken = False
        fed = here is None  # with this process rendering too: one chunk a pool process
        try:  # until the first comes back, so that one starting slowly holds back little
            while pending or inflight:
                while pending and len(inflight) < (2 if fed else 1) * procs and not broken:
                    chunk = pending.pop()
                    inflight[_submit(pool, render_chunk, chunk, backend)] = chunk
                if here is not None and pending and not broken:
                    take(here.run_many(pending.pop()))  # the pool is fed: one chunk here
                    done = {f for f in inflight if f.done()}
                elif not inflight:
                    break
                else:
                    done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                fed = fed or bool(done)
                for fut in done:
                    chunk = inflight.pop(fut)
                    try:
                        records = fut.result()
                    except BrokenProcessPool as exc:
                        if not broken:  # no process may still write when the disk is read
                            _stop(pool)
                            lost = [chunk, *inflight.values()]
                            remove_temporaries(job.output for c in lost for job in c)
                        broken = True
                        records = [died_record(job, exc) for job in chunk]
                    take(records)
        except BaseException:  # every worker gone before the caller settles the manifest
            uninterrupted(partial(_stop, pool), reraise=False)
            if own and here is not None:
                here.release()
            raise
        pool.shutdown(wait=True)
    if here is not None:
        if own:
            here.release()
        return f"{workers} processes (this one and {procs} {start_method})"
    return f"{workers} processes ({start_method}, EGL devices {','.join(map(str, devices))})"
