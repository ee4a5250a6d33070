"""Colour read-back: float RGBA + numpy sRGB table against the GPU's 8-bit read.

    python benchmarks/readback.py      # reads at 256², 1024²; batch: 200 views 256², 40 at 1024²
    python benchmarks/readback.py --sizes 512 --repeats 9 --batch-sizes 256 --views 50

Rows (medians of ``--repeats`` runs, milliseconds, after one warm-up; the draw is done
once before and not timed):

- **float + numpy sRGB**: ``Renderer.read(p)`` (float colour and depth) then
  ``to_uint8(result.color)``: what an 8-bit PNG cost before;
- **8-bit read**: ``Renderer.read(p, color="srgb8")`` (the GPU pass, the RGBA8 read and
  the depth read), the same bytes;
- **depth read alone**: the part of both that is not colour.

Then ``glshade batch`` itself (``--workers 1``: this process, the view loop with
``set_camera`` and its background PNG writes, zlib 6) with the colour read as batch picks it
(8 bits) against the float read forced: median wall and CPU seconds of ``--batch-repeats``
runs after a warm-up. On Mesa llvmpipe the "GPU" pass runs on the CPU's cores too, so the
CPU seconds are the honest cost there.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import glshade
from glshade.imaging.image import to_uint8

SPHERE = "builtin:sphere:segments=48,rings=24"


def _median_ms(fn, repeats: int) -> float:
    fn()  # warm-up: programs, tables and targets made
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def _scene(size: int, samples: int):
    mesh = glshade.builtin("sphere", segments=48, rings=24)  # SPHERE
    return glshade.from_mesh(mesh, size=(size, size), samples=samples, method="phong")


def reads(r, size: int, samples: int, repeats: int) -> dict:
    with r.prepare(_scene(size, samples)) as p:
        r.draw(p)
        w, h = size, size

        def depth_only():
            d = np.empty((h, w), dtype=np.float32)
            r._targets.get((w, h), samples)[1].read_into(d, components=1, attachment=-1, dtype="f4")

        out = {
            "float + numpy sRGB": _median_ms(lambda: to_uint8(r.read(p).color), repeats),
            "8-bit read": _median_ms(lambda: r.read(p, color="srgb8").color8, repeats),
            "depth read alone": _median_ms(depth_only, repeats),
        }
        assert np.array_equal(r.read(p, color="srgb8").color8, to_uint8(r.read(p).color))
    return out


def batch_run(size: int, samples: int, views: int, repeats: int, color: str) -> dict:
    """``glshade batch builtin:sphere --views N`` in this process (``--workers 1``: the
    view loop with ``set_camera`` and background PNG writes), the colour read as batch
    picks it (``srgb8``) or forced to ``float`` (the path before): medians of wall and CPU
    seconds (CPU: every thread of the process, llvmpipe's and the writer's)."""
    from unittest import mock

    from glshade.imaging import outputs_io
    from glshade.tools import batch

    walls, cpus = [], []
    for k in range(repeats + 1):  # the first is a warm-up
        with tempfile.TemporaryDirectory(prefix="glshade-readback-") as tmp:
            parser = argparse.ArgumentParser()
            batch.configure_parser(parser)
            argv = [SPHERE, "-o", tmp, "--views", str(views), "--size", f"{size}x{size}"]
            argv += ["--samples", str(samples), "--workers", "1", "--no-resume", "-q"]
            args = parser.parse_args(argv)
            force = mock.patch.object(outputs_io, "color_read", lambda *a, **kw: "float")
            quiet = contextlib.redirect_stderr(io.StringIO())  # batch's summary line
            with quiet, force if color == "float" else contextlib.nullcontext():
                t, c = time.perf_counter(), time.process_time()
                if batch.run(args) != 0:
                    raise SystemExit("batch failed")
                wall, cpu = time.perf_counter() - t, time.process_time() - c
            if len(list(Path(tmp).glob("*.png"))) != views:
                raise SystemExit("batch wrote the wrong number of PNGs")
        if k:
            walls.append(wall)
            cpus.append(cpu)
    return {"wall": statistics.median(walls), "cpu": statistics.median(cpus)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[256, 1024])
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--batch-sizes", type=int, nargs="*", default=[256, 1024])
    ap.add_argument("--views", type=int, nargs="*", default=[200, 40], help="per batch size")
    ap.add_argument("--batch-repeats", type=int, default=3)
    args = ap.parse_args(argv)
    with glshade.Renderer() as r:
        print(f"# {r.limits.renderer}, samples {args.samples}, medians of {args.repeats}")
        print(f"{'size':>6} {'float + numpy sRGB':>20} {'8-bit read':>12} {'depth alone':>12}")
        for s in args.sizes:
            row = reads(r, s, args.samples, args.repeats)
            print(
                f"{s:>5}² {row['float + numpy sRGB']:>17.2f} ms {row['8-bit read']:>9.2f} ms"
                f" {row['depth read alone']:>9.2f} ms"
            )
    for size, views in zip(args.batch_sizes, args.views, strict=False):
        print(f"batch {SPHERE} --views {views} --size {size}x{size} --workers 1, ", end="")
        print(f"median of {args.batch_repeats}:")
        for color in ("float", "srgb8"):
            t = batch_run(size, args.samples, views, args.batch_repeats, color)
            print(
                f"  {color:>6}: wall {t['wall']:.2f} s ({1e3 * t['wall'] / views:.1f} ms/view),"
                f" CPU {t['cpu']:.2f} s ({1e3 * t['cpu'] / views:.1f} ms/view)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
