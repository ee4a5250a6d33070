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


#: How often (seconds) the submitting loop looks up from its futures at the scheduler.
POLL_SECONDS = 0.5
#: How long (seconds) the client may be without its scheduler before the run ends.
LOST_AFTER = 3.0


def _distributed_loggers() -> list[logging.Logger]:
    """The ``distributed`` logger and every one of its children made so far."""
    names = [n for n in logging.Logger.manager.loggerDict if n.startswith("distributed.")]
    return [logging.getLogger("distributed"), *map(logging.getLogger, sorted(names))]


class _Watch:
    """Whether the client still has its scheduler: the run ends (a GlshadeError naming the
    scheduler) once the connection has been down for :data:`LOST_AFTER` seconds, rather than
    submitting to a closed client forever."""

    def __init__(self, client, name: str) -> None:
        self.client, self.name = client, name
        self.since: float | None = None  # when the scheduler was first seen gone

    def check(self, exc: BaseException | None = None) -> None:
        import time

        if self.client.status == "running":
            self.since = None
            if exc is None or "Cancelled" not in type(exc).__name__:
                return
        now = time.monotonic()
        if self.since is None:
            self.since = now
        if exc is None and now - self.since < LOST_AFTER:
            return
        why = f": {type(exc).__name__}" if exc is not None else ""
        # closing a client without its scheduler logs tracebacks: the one line below says it
        logging.getLogger("distributed").setLevel(logging.CRITICAL + 1)
        raise GlshadeError(
            f"the Dask scheduler {self.name} was lost mid-job (client {self.client.status}"
            f"{why}); the manifest has what finished, and a rerun resumes from it"
        )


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
    # distributed logs a lost connection from several of its modules (the client's failed
    # reconnections, the batched comm closing, tracebacks from tornado), each with its own
    # level from dask's config: a lost scheduler is said in one line by _Watch, and a
    # worker's failure comes back with its chunk, so all of them are quiet while it runs
    quiet = _distributed_loggers()
    levels = [q.level for q in quiet]
    for q in quiet:
        q.setLevel(logging.CRITICAL)
    ended = False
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
        lost = _Watch(client, scheduler or "of the LocalCluster")

        def submit() -> None:
            while pending and len(inflight) < window:
                lost.check()
                chunk = pending.pop()
                fut = client.submit(render_chunk, chunk, backend, pure=False)
                inflight[fut] = chunk

        submit()
        while inflight:
            try:  # short waits: a scheduler that went away is noticed within seconds
                done, _ = distributed.wait(
                    list(inflight), timeout=POLL_SECONDS, return_when="FIRST_COMPLETED"
                )
            except (TimeoutError, OSError):
                done = set()
            except Exception as exc:  # FuturesCancelledError: the connection is gone
                lost.check(exc)
                raise
            if not done:
                lost.check()
                continue
            for fut in done:
                chunk = inflight.pop(fut)
                try:
                    records = fut.result()
                except (ImportError, AttributeError) as exc:
                    raise GlshadeError(
                        "the Dask workers cannot run glshade.tools.batch.workers.render_chunk "
                        f"({exc}); install the same glshade on every worker"
                    ) from None
                except Exception as exc:  # KilledWorker, CommClosedError, cancelled, ...
                    lost.check(exc)  # the scheduler gone: not a worker's fault
                    records = [died_record(job, exc) for job in chunk]
                take(records)
            submit()
        ended = True
        return where
    finally:
        try:
            client.close(timeout=5)
        except Exception:  # a client whose scheduler is gone may fail to close cleanly
            pass
        if ended:  # after an error the comm threads may still log on the way out: quiet
            for q, level in zip(quiet, levels, strict=True):
                q.setLevel(level)
        if cluster is not None:
            cluster.close()
