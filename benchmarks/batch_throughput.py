"""Frames per second of ``glshade batch`` on a turntable, 1 worker against N.

    python benchmarks/batch_throughput.py                         # bunny, 120 views, 512x512
    python benchmarks/batch_throughput.py --views 240 --size 256 --workers 1 2 4
    python benchmarks/batch_throughput.py --input builtin:sphere:segments=17,rings=5

Each configuration runs exactly what ``glshade batch INPUT --turntable VIEWS --size SxS
--samples 4 --workers W --no-resume -q -o TMP`` runs (through :func:`glshade.tools.batch.run`)
and reports two rates:

- **wall**: frames / wall-clock seconds of the whole command: planning, starting the worker
  processes (spawn), each worker's GL context, program compiles and mesh load, rendering and
  PNG writes;
- **steady**: frames between the first and the last finished frame of the manifest, over
  that time — the rate once the workers are up.

``--workers 1`` renders in the calling process (no pool).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from glshade.tools import batch

ROOT = Path(__file__).resolve().parent.parent


def steady_rate(manifest: Path) -> float:
    times = []
    for line in manifest.read_text().splitlines():
        rec = json.loads(line)
        if rec["status"] == "ok":
            times.append(dt.datetime.fromisoformat(rec["finished"]).timestamp())
    times.sort()
    if len(times) < 3:
        return float("nan")
    return (len(times) - 1) / (times[-1] - times[0])


def one(inp: str, views: int, size: int, samples: int, method: str, workers: int) -> dict:
    out = Path(tempfile.mkdtemp(prefix="glshade-batch-"))
    try:
        parser = argparse.ArgumentParser()
        batch.configure_parser(parser)
        argv = [
            inp,
            "-o",
            str(out),
            "--turntable",
            str(views),
            "--size",
            f"{size}x{size}",
            "--samples",
            str(samples),
            "--methods",
            method,
            "--workers",
            str(workers),
            "--no-resume",
            "-q",
        ]
        t0 = time.perf_counter()
        rc = batch.run(parser.parse_args(argv))
        wall = time.perf_counter() - t0
        if rc != 0:
            raise SystemExit(f"batch failed (rc {rc}); see {out / 'manifest.jsonl'}")
        frames = len(list(out.glob("*.png")))
        return {
            "workers": workers,
            "frames": frames,
            "wall_seconds": round(wall, 2),
            "wall_fps": round(frames / wall, 1),
            "steady_fps": round(steady_rate(out / "manifest.jsonl"), 1),
            "command": "glshade batch " + " ".join(a if a != str(out) else "OUT" for a in argv),
        }
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--input", default=str(ROOT / "examples" / "bunny.obj"))
    ap.add_argument("--views", type=int, default=120)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--method", default="walia-singh")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    from glshade.gpu.renderer import Renderer

    with Renderer() as r:
        gl = r.limits.renderer
    rows = [
        one(args.input, args.views, args.size, args.samples, args.method, w) for w in args.workers
    ]
    if args.json:
        print(json.dumps({"renderer": gl, "cores": os.cpu_count(), "runs": rows}))
        return 0
    name = Path(args.input).name if not args.input.startswith("builtin:") else args.input
    print(
        f"{gl}, {os.cpu_count()} cores: {name}, {args.views} views, "
        f"{args.size}x{args.size}, samples {args.samples}, {args.method}"
    )
    print(f"{'workers':>7} {'frames':>6} {'wall s':>7} {'wall fps':>8} {'steady fps':>10}")
    for r in rows:
        print(
            f"{r['workers']:>7} {r['frames']:>6} {r['wall_seconds']:>7} {r['wall_fps']:>8} "
            f"{r['steady_fps']:>10}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
