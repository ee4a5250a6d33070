"""Batch rendering on Dask: a scheduler elsewhere, or an in-process ``LocalCluster``.

Imported only when ``glshade batch --scheduler ADDR`` or ``--dask`` asks for it; it needs
the optional extra ``pip install 'glshade[distributed]'``.

Each Dask worker renders chunks with :func:`glshade.tools.batch.workers.render_chunk`, which
keeps one Renderer — one headless GL context — per worker thread in a module global, made on the
first chunk and kept for the worker's life (a GL context is current on one thread, so a
worker started with ``--nthreads 4`` holds four). A ``LocalCluster`` is started with one
thread per worker process (its processes are spawned by Dask's nanny, not forked).

The workers must import the same glshade and see the input files and the output directory
at the same paths as the submitting process (a shared file system); the images are written
by the workers, the manifest by the submitting process.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

from glshade.errors import GlshadeError

INSTALL_HINT = "install the extra: pip install 'glshade[distributed]'"


def _import():
    try:
        import distributed
    except ImportError as exc:
        raise GlshadeError(f"Dask distributed is not installed ({exc}); {INSTALL_HINT}") from None
    return distributed


SCHEMES = ("tcp", "tls", "ucx", "ws", "wss", "inproc")


def check_address(address: str) -> str:
    """``address`` if it is a Dask scheduler address with a port (``tcp://HOST:PORT``;
    ``HOST:PORT`` means tcp), else a GlshadeError saying what to give."""
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in SCHEMES:
        raise GlshadeError(
            f"--scheduler {address}: unknown protocol {scheme!r}; use one of: "
            + ", ".join(f"{s}://" for s in SCHEMES)
        )
    if scheme == "inproc":
        return address
    host, colon, port = rest.rpartition(":")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise GlshadeError(
            f"--scheduler {address}: give the scheduler's HOST:PORT, e.g. tcp://10.0.0.5:8786 "
            "(`dask scheduler` prints it)"
        )
    return address


def client_for(scheduler: str | None = None, workers: int = 2):
    """A ``(client, cluster)`` pair: connected to ``scheduler``, or to a new LocalCluster of
    ``workers`` single-threaded processes (``cluster`` is None when connecting)."""
    distributed = _import()
    if scheduler is not None:
        try:
            return distributed.Client(scheduler, timeout=10), None
        except OSError as exc:
            raise GlshadeError(
                f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc}); start "
                "one with `dask scheduler` and workers with `dask worker ADDR --nthreads 1`"
            ) from None
    cluster = distributed.LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # any free port (None still binds the HTTP server)
        silence_logs=logging.ERROR,
    )
    return distributed.Client(cluster), cluster


def run_chunks(
    chunks: Sequence[list],
    take: Callable[[list[dict]], None],
    *,
    backend: str = "auto",
    scheduler: str | None = None,
    workers: int = 2,
) -> str:
    """Render job chunks on Dask, handing each chunk's records to ``take`` as they finish.

    At most two chunks per worker are in flight, so a million jobs do not become a million
    futures at once. A chunk whose worker died is reported as errors for its jobs; a chunk
    that cannot even start (glshade missing on the workers) stops the run.

    Returns
    -------
    str
        Which cluster ran it, for the summary line.
    """
    from glshade.tools.batch.workers import died_record, render_chunk

    distributed = _import()
    client, cluster = client_for(scheduler, workers)
    try:
        nworkers = max(1, len(client.scheduler_info().get("workers", {})) or workers)
        where = (
            f"dask {scheduler} ({nworkers} workers)"
            if scheduler
            else f"dask LocalCluster ({nworkers} workers)"
        )
        pending = list(reversed(chunks))
        window = 2 * nworkers
        inflight: dict = {}
        queue = distributed.as_completed()

        def submit() -> None:
            while pending and len(inflight) < window:
                chunk = pending.pop()
                fut = client.submit(render_chunk, chunk, backend, pure=False)
                inflight[fut.key] = chunk
                queue.add(fut)

        submit()
        for fut in queue:
            chunk = inflight.pop(fut.key)
            try:
                records = fut.result()
            except (ImportError, AttributeError) as exc:
                raise GlshadeError(
                    "the Dask workers cannot run glshade.tools.batch.workers.render_chunk "
                    f"({exc}); install the same glshade on every worker"
                ) from None
            except Exception as exc:  # KilledWorker, CommClosedError, ...
                records = [died_record(job, exc) for job in chunk]
            take(records)
            submit()
        return where
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
