"""PNG encoders and levels on rendered images: time per image and file size.

    .venv/bin/python benchmarks/png_encode.py                 # 256² and 1024², 15 repeats
    .venv/bin/python benchmarks/png_encode.py --sizes 512 --repeats 31

The images are the batch's own: the bunny rendered by walia-singh with MSAA 4, its colour
read back as 8-bit sRGB RGBA (what ``glshade batch`` writes), at each size. Every encoder
writes the same pixels to memory (the file write is the same for all); the report is the
median time of ``--repeats`` encodes after a warm-up, the bytes, and the time relative to
pillow's default (zlib level 6). Encoders: pillow (the core dependency) at
``compress_level`` 0..9 and with zlib's RLE strategy (``compress_type=3``); imagecodecs'
``png_encode`` at several levels when it can be imported (``--path`` adds a folder to
``sys.path``, e.g. one ``pip install --target`` filled). Each result is decoded again by
pillow and compared with the pixels.
"""

from __future__ import annotations

import argparse
import io
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np


def render(size: int) -> np.ndarray:
    """(size, size, 4) uint8: the bunny as glshade batch writes it."""
    import glshade

    scene = glshade.from_mesh(glshade.load_mesh("examples/bunny.obj"), size=(size, size), samples=4)
    with glshade.Renderer() as r:
        return r.render(scene, color="srgb8").color8


def pillow(level: int, strategy: int | None = None) -> Callable[[np.ndarray], bytes]:
    from PIL import Image

    kw = {"compress_level": level}
    if strategy is not None:
        kw["compress_type"] = strategy

    def encode(a: np.ndarray) -> bytes:
        buf = io.BytesIO()
        Image.fromarray(a, mode="RGBA").save(buf, format="PNG", **kw)
        return buf.getvalue()

    return encode


def encoders() -> dict[str, Callable[[np.ndarray], bytes]]:
    out = {f"pillow level {k}": pillow(k) for k in (0, 1, 2, 3, 4, 5, 6, 9)}
    out["pillow level 1, RLE"] = pillow(1, 3)
    out["pillow level 6, RLE"] = pillow(6, 3)
    try:
        import imagecodecs
    except ImportError:
        print("(imagecodecs not importable: not measured)", file=sys.stderr)
        return out
    for level in (1, 3, 6):
        out[f"imagecodecs {imagecodecs.__version__} png level {level}"] = lambda a, level=level: (
            bytes(imagecodecs.png_encode(a, level=level))
        )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="256,1024")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--path", action="append", default=[], help="added to sys.path")
    args = ap.parse_args(argv)
    sys.path[:0] = args.path
    from PIL import Image

    encs = encoders()
    for size in (int(s) for s in args.sizes.split(",")):
        image = render(size)
        times: dict[str, list[float]] = {name: [] for name in encs}
        sizes: dict[str, int] = {}
        for name, enc in encs.items():  # warm-up, and the round trip checked
            data = enc(image)
            back = np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))
            if not np.array_equal(back, image):
                raise SystemExit(f"png_encode: {name} does not round-trip")
            sizes[name] = len(data)
        for _ in range(args.repeats):  # interleaved: the machine's load hits all alike
            for name, enc in encs.items():
                t0 = time.perf_counter()
                enc(image)
                times[name].append(time.perf_counter() - t0)
        base = statistics.median(times["pillow level 6"])
        print(f"\n{size}x{size} RGBA, median of {args.repeats}")
        print("| encoder | ms | bytes | time / pillow level 6 |")
        print("| --- | ---: | ---: | ---: |")
        for name in encs:
            m = statistics.median(times[name])
            print(f"| {name} | {m * 1e3:.2f} | {sizes[name]} | {m / base:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
