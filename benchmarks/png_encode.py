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
pillow and compared with the pixels. glshade's own writer (:func:`glshade.imaging.png.encode`:
every row filtered "Up", zlib) runs at the same levels, and beside it the other four PNG
filters applied the same way (numpy, one filter on every row), the evidence for "Up".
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


def one_filter(kind: str, level: int) -> Callable[[np.ndarray], bytes]:
    """A PNG of RGBA bytes with one filter on every row (numpy), deflated by zlib at
    ``level``: the choice :mod:`glshade.imaging.png` made ("up"), against the other four."""
    import struct
    import zlib

    from glshade.imaging import png

    code = {"none": 0, "sub": 1, "up": 2, "average": 3, "paeth": 4}[kind]

    def filt(a: np.ndarray) -> np.ndarray:
        raw = a.reshape(a.shape[0], -1)
        left = np.zeros(raw.shape, np.int16)  # the byte one pixel (4 bytes) to the left
        left[:, 4:] = raw[:, :-4]
        up = np.zeros(raw.shape, np.int16)
        up[1:] = raw[:-1]
        if kind == "none":
            pred = np.zeros_like(left)
        elif kind == "sub":
            pred = left
        elif kind == "up":
            pred = up
        elif kind == "average":
            pred = (left + up) >> 1
        else:
            corner = np.zeros(raw.shape, np.int16)
            corner[1:, 4:] = raw[:-1, :-4]
            p = left + up - corner
            pa, pb, pc = np.abs(p - left), np.abs(p - up), np.abs(p - corner)
            pred = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, up, corner))
        rows = np.empty((raw.shape[0], raw.shape[1] + 1), np.uint8)
        rows[:, 0] = code
        rows[:, 1:] = (raw - pred).astype(np.uint8)  # modulo 256
        return rows

    def encode(a: np.ndarray) -> bytes:
        head = struct.pack(">IIBBBBB", a.shape[1], a.shape[0], 8, 6, 0, 0, 0)
        idat = zlib.compress(filt(a).tobytes(), level)
        return (
            png.SIGNATURE
            + png.chunk(b"IHDR", head)
            + png.chunk(b"IDAT", idat)
            + png.chunk(b"IEND", b"")
        )

    return encode


def encoders() -> dict[str, Callable[[np.ndarray], bytes]]:
    from glshade.imaging import png

    out = {f"pillow level {k}": pillow(k) for k in (0, 1, 2, 3, 4, 5, 6, 9)}
    for k in (0, 1, 3, 6, 9):
        out[f"glshade (png.encode) level {k}"] = lambda a, k=k: png.encode(a, k)
    for level in (1, 6):
        for kind in ("none", "sub", "up", "average", "paeth"):
            out[f"numpy {kind} filter, zlib level {level}"] = one_filter(kind, level)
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
