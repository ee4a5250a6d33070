"""Chunked, threaded numpy over triangles: the setup's way to use every core and the cache.

Numpy's ufuncs release the GIL, so a small thread pool running the same vectorized code on
disjoint blocks of triangles scales with the cores. Blocks are small enough (a few MB of
float64 temporaries) to stay in the CPU caches and to be recycled by the allocator, which
avoids the page faults of fresh 100 MB temporaries that dominated the unchunked setup.
Results are identical to one whole-array call: every operation is per triangle.

``GLSHADE_THREADS`` sets the number of threads (default: the CPUs this process may use,
at most 8; 1 runs everything in the calling thread); any other value than a whole number from 1
up is an :class:`~glshade.errors.EnvError` (:mod:`glshade.env`).
"""

from __future__ import annotations

import contextlib
import functools
import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import numpy as np

from glshade import env

#: Triangles per block. Measured on the 2-core bench machine: 32768 relit 1M triangles
#: fastest (48 ms; 16384: 60 ms, 4096: 98 ms: the GIL hand-offs between small numpy calls).
BLOCK = 32768
#: Below this many triangles the work runs in the calling thread, as one block.
SERIAL_BELOW = 2 * BLOCK

T = TypeVar("T")

_lock = threading.Lock()
_pool: ThreadPoolExecutor | None = None
_pool_key: tuple[int, int] | None = None  # (pid, workers) it was made for
_controller = None  # threadpoolctl's controller, False when it is not installed


def threads() -> int:
    """How many threads the setup uses (``GLSHADE_THREADS``, else the usable CPUs, <= 8)."""
    n = env.get("GLSHADE_THREADS")
    if n is not None:
        return n
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        n = os.cpu_count() or 1
    return max(1, min(8, n))


def _executor(n: int) -> ThreadPoolExecutor:
    global _pool, _pool_key
    key = (os.getpid(), n)
    with _lock:
        # a forked child inherits the object but not its threads: make a new one there
        if _pool is None or _pool_key != key:
            _pool = ThreadPoolExecutor(max_workers=n, thread_name_prefix="glshade-setup")
            _pool_key = key
        return _pool


def _blas_serial():
    """A context limiting BLAS to one thread (threadpoolctl), or nothing without it."""
    global _controller
    if _controller is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:  # optional: only the speed of the matrix products suffers
            _controller = False
        else:
            _controller = ThreadpoolController()
    if _controller is False:
        return contextlib.nullcontext()
    return _controller.limit(limits=1, user_api="blas")


def blocks(n: int, block: int | None = None) -> list[slice]:
    """Consecutive slices covering range(n), ``block`` long (the last may be shorter)."""
    block = block or BLOCK
    return [slice(s, min(s + block, n)) for s in range(0, n, block)]


def slices(n: int, block: int | None = None) -> list[slice]:
    """The slices :func:`for_blocks` hands out for range(n): one below
    :data:`SERIAL_BELOW`, else blocks of ``block`` (default :data:`BLOCK`)."""
    if n <= 0:
        return []
    if n < SERIAL_BELOW:
        return [slice(0, n)]
    return blocks(n, block)


def block_views(
    n: int, rows: tuple[int, ...], dtype=np.float64
) -> dict[tuple[int, int], np.ndarray]:
    """Per-block arrays for n items from one allocation: ``(start, stop)`` of every slice of
    :func:`slices` -> a C-contiguous ``rows + (stop - start,)`` view of one buffer.

    One big buffer rather than one array a block: the kernel backs it with huge pages
    (numpy asks for them above 4 MB), and first-touch page faults of many separate
    few-MB blocks cost the setup as much again on the 2-core bench VM.
    """
    per = int(np.prod(rows, dtype=np.int64))
    buf = np.empty(per * max(n, 0), dtype=dtype)
    return {
        (sl.start, sl.stop): buf[per * sl.start : per * sl.stop].reshape(*rows, sl.stop - sl.start)
        for sl in slices(n)
    }


class BlockRows:
    """Per-triangle vectors of m triangles component-major, block by block: ``blocks`` maps
    ``(start, stop)`` of every slice of :func:`slices` to a C-contiguous (3, p, k) float64
    array ``[component, point, triangle]`` (p points a triangle: 3 corners, 6 keypoints),
    the layout the setup's per-triangle steps read."""

    def __init__(self, blocks: dict[tuple[int, int], np.ndarray], count: int) -> None:
        self.blocks = blocks
        self.count = count

    @classmethod
    def empty(cls, count: int, points: int) -> BlockRows:
        """Uninitialized blocks, views of one allocation (:func:`block_views`)."""
        return cls(block_views(count, (3, points)), count)

    def block(self, sl: slice) -> np.ndarray:
        """(3, p, k) rows of the triangles ``sl``: the stored block when ``sl`` is one
        (always, for the slices :func:`for_blocks` hands out), else a copy assembled from
        the stored ones."""
        got = self.blocks.get((sl.start, sl.stop))
        if got is not None:
            return got
        start, stop, _ = sl.indices(self.count)
        out: np.ndarray | None = None
        for (a, b), rows in self.blocks.items():  # blocks, never triangles
            if out is None:
                out = np.empty(rows.shape[:2] + (max(0, stop - start),))
            lo, hi = max(a, start), min(b, stop)
            if lo < hi:
                out[:, :, lo - start : hi - start] = rows[:, :, lo - a : hi - a]
        assert out is not None, "rows of a mesh: it has faces (Mesh refuses none)"
        return out

    def stacked(self) -> np.ndarray:
        """(m, p, 3) float64, triangle-major (a new array)."""
        out: np.ndarray | None = None
        for (a, b), rows in self.blocks.items():
            if out is None:
                out = np.empty((self.count,) + rows.shape[1::-1])
            out[a:b] = rows.transpose(2, 1, 0)
        assert out is not None, "rows of a mesh: it has faces (Mesh refuses none)"
        return out


#: Values a tile of :func:`columns_into` carries (36 bytes of float32: a keypoint triple).
TILE = 9


def columns_into(out: np.ndarray, columns: list[np.ndarray], width: int = TILE) -> None:
    """``out[:, j] = columns[j]`` for every column, cast to ``out``'s dtype: the same values
    as one strided write a column, written faster.

    Parameters
    ----------
    out : (k, n) array
        A few columns of the upload records, for instance (float32). Rows whose values
        are contiguous (``out.strides[1] == out.itemsize``) take the tiles; others are
        written one column at a time.
    columns : n arrays of shape (k,)
        The values, float64 component-major rows as the setup keeps them.
    width : int
        Columns per tile.

    A record is longer than a cache line, so a write of one value a record touches a line a
    value; here ``width`` columns at a time are cast into a small C-contiguous (k, width)
    tile (dense writes) that goes into the records as one ``width``-value item a row
    (about 0.7 of the time, measured on the 2-core bench machine).
    """
    k, n = out.shape
    groups = n // width if out.strides[1] == out.itemsize else 0
    if groups:
        item = np.dtype((np.void, width * out.itemsize))
        tiles = out[:, : groups * width].view(item)  # (k, groups): a tile's values a row
        tile = np.empty((k, width), dtype=out.dtype)
        flat = tile.view(item)[:, 0]
        for g in range(groups):  # tiles and columns, never rows
            for i in range(width):
                tile[:, i] = columns[g * width + i]
            tiles[:, g] = flat
    for j in range(groups * width, n):
        out[:, j] = columns[j]


def start(fn: Callable[..., T], *args: object) -> Callable[[], T]:
    """``fn(*args)`` on the thread pool, beside what the caller does next (the calling
    thread would only wait in :func:`for_blocks`); returns the function that waits for the
    result (and re-raises what ``fn`` raised). With one thread, ``fn`` runs here and now."""
    if threads() == 1:
        value = fn(*args)
        return lambda: value
    return _executor(threads()).submit(fn, *args).result


def run_all(tasks: list[Callable[[], object]]) -> None:
    """Call every task, on the thread pool when there are several and several threads
    (for whole-array numpy calls that release the GIL, such as ``np.bincount``); each must
    write only its own outputs. The first exception is re-raised after all have finished."""
    workers = threads()
    if len(tasks) < 2 or workers == 1:
        for task in tasks:
            task()
        return
    with _blas_serial():
        futures = [_executor(workers).submit(task) for task in tasks]
        errors = [f.exception() for f in futures]
    for exc in errors:
        if exc is not None:
            raise exc


def for_blocks(
    n: int,
    fn: Callable[[slice], object],
    block: int | None = None,
    done: Callable[[slice], object] | None = None,
) -> None:
    """Call ``fn(slice)`` on every block of range(n), on the thread pool when it pays.

    ``fn`` must only write its own slice of shared outputs. ``done(slice)``, when given, is
    called in the calling thread as each block finishes, in block order, while the pool
    goes on with the later blocks (a relight uploads finished blocks that way). The first
    exception raised by any block (or by ``done``) is re-raised here after all blocks have
    finished; ``done`` is not called after one.
    """
    todo = slices(n, block)
    workers = threads()
    if len(todo) == 1 or workers == 1:
        # one thread here too: BLAS's own threads on the kernels' small products spin
        # beside the caller's numpy (about twice the CPU time of a 1M-triangle setup)
        with _blas_serial():
            for sl in todo:
                fn(sl)
                if done is not None:
                    done(sl)
        return
    error: BaseException | None = None
    with _blas_serial():  # the threads are the parallelism: BLAS threads would oversubscribe
        futures = [_executor(workers).submit(fn, sl) for sl in todo]
        for sl, f in zip(todo, futures, strict=True):
            exc = f.exception()
            if exc is not None and error is None:
                error = exc
            if done is not None and error is None:
                try:
                    done(sl)
                except BaseException as e:  # still wait for the blocks in flight
                    error = e
    if error is not None:
        raise error


def trim_heap() -> None:
    """Hand the memory the setup's freed temporaries left in the C heap back to the system
    (glibc's ``malloc_trim``; elsewhere nothing).

    glibc raises its mmap threshold to the size of each large block freed (up to 32 MB), so
    after one whole-mesh temporary of a large mesh is freed, the next ones of that size come
    from the heap and stay resident when freed: a 1.32M-triangle walia-singh render kept
    about 80 MB more at its peak than its live arrays needed. Trimming costs the next
    allocations their page faults again, so only a render that draws once asks for it.
    """
    libc = _libc()
    if libc is not None:
        libc.malloc_trim(0)


@functools.cache
def _libc():
    """The C library, where it is glibc (``malloc_trim``), else None."""
    import ctypes

    try:
        libc = ctypes.CDLL(None)  # the symbols this process has loaded, libc's among them
        return libc if hasattr(libc, "malloc_trim") else None
    except OSError:  # pragma: no cover - a platform without dlopen(NULL)
        return None
