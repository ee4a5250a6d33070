"""How a batch's wall time depends on its worker processes: one process against a pool,
for jobs of a few sizes (medians of several runs). What glshade.tools.batch.runner's
default worker count is chosen from.

    python benchmarks/batch_workers.py [--repeats 3] [--views 25,100] [--size 128]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

from glshade.tools import batch


def run(views: int, size: int, workers: int) -> float:
    with tempfile.TemporaryDirectory() as out:
        jobs = batch.plan(
            batch.expand_inputs(["builtin:sphere:segments=48,rings=24"]),
            out,
            views=views,
            size=(size, size),
        )
        t0 = time.perf_counter()
        s = batch.run_jobs(jobs, workers=workers, progress=False)
        took = time.perf_counter() - t0
        assert s.ok == views, s.errors[:1]
        return took


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--views", default="25,100")
    ap.add_argument("--size", type=int, default=128)
    args = ap.parse_args()
    cpus = len(os.sched_getaffinity(0))
    print(f"{cpus} usable CPUs; sphere 48x24, {args.size}x{args.size}, MSAA 4, PNG colour")
    for views in (int(v) for v in args.views.split(",")):
        for workers in sorted({1, cpus}):
            times = [run(views, args.size, workers) for _ in range(args.repeats)]
            med = statistics.median(times)
            print(
                f"views {views:4d}  workers {workers}:  median {med:6.2f} s  "
                f"({views / med:6.1f} views/s; runs {', '.join(f'{t:.2f}' for t in times)})"
            )


if __name__ == "__main__":
    main()
