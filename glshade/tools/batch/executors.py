"""Batch executors on this machine: in this process, or a spawn/forkserver process pool.

Each takes the chunks of jobs and a ``take(records)`` callback that the parent uses to
write the manifest as chunks finish. Dask is in :mod:`glshade.tools.batch.distributed`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from glshade.tools.batch.planning import Job
from glshade.tools.batch.workers import Worker, died_record, render_chunk

START_METHODS = ("spawn", "forkserver")


def run_in_process(
    chunks: Sequence[list[Job]], take: Callable[[list[dict]], None], backend: str, renderer=None
) -> str:
    """Render every chunk here with one :class:`Worker` (released at the end unless it was
    given ``renderer``). Returns the summary's description of the executor."""
    w = Worker(backend, renderer)
    try:
        for chunk in chunks:
            take(w.run_many(chunk))
    finally:
        w.release()
    return "1 (in process)"


def run_pool(
    chunks: Sequence[list[Job]],
    take: Callable[[list[dict]], None],
    backend: str,
    workers: int,
    start_method: str,
) -> str:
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
                        records = [died_record(job, exc) for job in chunk]
                    take(records)
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)

    return f"{workers} processes ({start_method})"
