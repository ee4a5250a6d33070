"""The batch's views with the GL waits GIL-free (``glshade.gpu.nogil``) against moderngl's
own ``finish`` (the GIL held), and with the 8-bit pass resolving the MSAA samples against
the resolve blit, in one process, interleaved.

    .venv/bin/python benchmarks/gil_wait.py                       # the bunny, 20 views x 8
    .venv/bin/python benchmarks/gil_wait.py --large --chunk 4 --rounds 10

Four batch workers render the views of the dataset job (256x256, MSAA 4, colour PNG and
depth ``.npy``, ``Worker.run_many``: each view's files written on the writer thread while
the next view draws): as the batch does; with every draw resolved by the blit
(``Renderer.draw(resolve=True)``); waiting for the GL through moderngl's
``Context.finish``, which holds the GIL, so that the writer thread cannot run Python
meanwhile; and both. Chunks of views go to each in turn (the order flips every round);
the report gives the median ms per view and the range. ``--large`` takes the bunny
subdivided three times (235 136 triangles).
"""

from __future__ import annotations

import argparse
import functools
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import dataset_job  # noqa: E402  (the job's arguments and meshes)


def _resolved(draw, prepared, *args, **kwargs):
    """``Renderer.draw`` resolving by the blit whatever the caller asks."""
    return draw(prepared, *args, **{**kwargs, "resolve": True})


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--large", action="store_true", help="the 235k-triangle mesh")
    ap.add_argument("--chunk", type=int, default=20, help="views per timed chunk")
    ap.add_argument("--rounds", type=int, default=8)
    args = ap.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="glshade-gil-"))
    try:
        return _run(args, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _run(args, work: Path) -> int:
    from glshade.tools.batch import workers

    mesh = dataset_job.large_mesh(work) if args.large else dataset_job.BUNNY
    views = args.chunk * args.rounds + 2
    runs = []
    names = (
        "as the batch draws",
        "resolve blit",
        "moderngl's finish (GIL held)",
        "resolve blit, GIL held",
    )
    for name in names:
        cli = dataset_job.batch_args(mesh, views, 256, work / str(len(runs)), [])
        jobs = dataset_job.plan_jobs(cli)
        w = workers.Worker()
        w.run_many(jobs[:2])  # warm: the prepared scene, programs, targets
        r = w.renderer
        if "blit" in name:
            r.draw = functools.partial(_resolved, r.draw)  # type: ignore[method-assign]
        if "GIL" in name:
            r.gl._finish = None  # GLContext.finish: moderngl's alone
        runs.append((name, w, jobs[2:], []))
    for k in range(args.rounds):
        for name, w, jobs, seconds in runs if k % 2 == 0 else runs[::-1]:
            chunk = jobs[k * args.chunk : (k + 1) * args.chunk]
            t0 = time.perf_counter()
            recs = w.run_many(chunk)
            seconds.append((time.perf_counter() - t0) / len(chunk))
            if any(rec["status"] != "ok" for rec in recs):
                raise SystemExit(f"gil_wait: {name}: {recs[0]['error']}")
    for _, w, _, _ in runs:
        w.release()
    print(
        f"{mesh.name}, 256x256 MSAA 4, colour PNG + depth .npy; ms per view, median (min-max) "
        f"of {args.rounds} chunks of {args.chunk} views"
    )
    print("| draw and wait | ms per view |")
    print("| --- | ---: |")
    for name, _, _, seconds in runs:
        ms = [s * 1e3 for s in seconds]
        print(f"| {name} | {statistics.median(ms):.2f} ({min(ms):.2f}-{max(ms):.2f}) |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
