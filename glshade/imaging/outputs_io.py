"""Writing a render's outputs: one file per output (8/16-bit PNG or ``.npy``), or one
``.npz`` holding them all under their names.

Files of one render are named from its colour file: ``out.png`` (colour), ``out_depth.png``,
``out_distance.png``, ``out_normal.png``, ``out_id.png``, ``out_triangle.png``,
``out_mask.png``; ``out.npy`` gives
``.npy`` files the same way; ``out.npz`` one archive. A spec ``name:format`` picks an
output's format (``png8``, ``png16``, ``npy``). Encodings:

=========  ===============================  =============================================
output     PNG                              ``.npy`` / ``.npz``
=========  ===============================  =============================================
color      8-bit RGBA, sRGB (or linear)     (h, w, 4) float32 linear
depth      16-bit: round(depth x scale),    (h, w) float32 z-depth, inf background
           0 background (scale 1000 = mm)
distance   as depth                         (h, w) float32 ray length, inf background
normal     8-bit RGB: round(255 (n+1)/2),   (h, w, 3) float32, 0 background
           0 background
id         8/16-bit: id + 1, 0 background   (h, w) int32, -1 background
triangle   8/16-bit: index + 1, 0 bg        (h, w) int32, -1 background
mask       8-bit: 255 covered, 0 not        (h, w) bool
=========  ===============================  =============================================

A colour read back as 8 bits (``result.color8``, :mod:`glshade.gpu.readback`) is written as
it is when the PNG's encoding matches; :func:`color_read` says when a render should read it
so (the colour written only as ``png8``).

Everything is checked before the first byte is written: an output a format cannot hold
(depth in an 8-bit PNG, a depth or index past 16 bits, a 16-bit normal: glshade writes
normals as 8-bit RGB) is a :class:`~glshade.errors.SceneError` and no file of the render is
written.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial
from pathlib import Path
from typing import BinaryIO

import numpy as np

from glshade.errors import SceneError
from glshade.files import atomic_write
from glshade.imaging import png
from glshade.imaging.save import compress_level, save_image, save_png, save_png8
from glshade.imaging.srgb import check_encoding

FORMATS = ("png8", "png16", "npy")
#: The PNG format each output gets by default when the colour file is a PNG.
PNG_DEFAULT = {
    "color": "png8",
    "depth": "png16",
    "distance": "png16",
    "normal": "png8",
    "id": "png16",
    "triangle": "png16",
    "mask": "png8",
}
_ALLOWED = {
    "color": ("png8", "npy"),
    "depth": ("png16", "npy"),
    "distance": ("png16", "npy"),
    "normal": ("png8", "npy"),
    "id": ("png8", "png16", "npy"),
    "triangle": ("png8", "png16", "npy"),
    "mask": ("png8", "npy"),
}


def parse_specs(text: str | Sequence[str] | None) -> tuple[tuple[str, str | None], ...]:
    """``"color,depth:npy"`` -> ((name, format or None), ...) in the outputs' order.

    Raises
    ------
    SceneError
        An unknown output or format, or a format the output cannot be written in.
    """
    from glshade.gpu.outputs import OUTPUTS, parse_outputs

    items = text.split(",") if isinstance(text, str) else list(text or ["color"])
    specs: dict[str, str | None] = {}
    for item in (i.strip() for i in items):
        if not item:
            continue
        name, _, fmt = item.partition(":")
        if name not in OUTPUTS:
            raise SceneError(
                f"--outputs: {name!r} is not an output; use some of: {', '.join(OUTPUTS)}"
            )
        if fmt:
            check_format(name, fmt)
        specs[name] = fmt or None
    names = parse_outputs(list(specs))
    return tuple((n, specs[n]) for n in names)


def check_format(name: str, fmt: str) -> str:
    if fmt not in FORMATS:
        raise SceneError(f"--outputs {name}:{fmt}: use one of the formats {', '.join(FORMATS)}")
    if fmt not in _ALLOWED[name]:
        why = {
            "depth": "an 8-bit PNG cannot hold distances; use png16 (scaled) or npy",
            "distance": "an 8-bit PNG cannot hold distances; use png16 (scaled) or npy",
            "normal": "a normal PNG is 8-bit RGB (16-bit PNGs here are grey only); use png8 or npy",
            "color": "colour is 8-bit sRGB in a PNG; use png8, or npy for float",
            "mask": "a mask is one bit; use png8 or npy",
        }[name]
        raise SceneError(f"--outputs {name}:{fmt}: {why}")
    return fmt


def files(path: str | Path, specs) -> dict[str, tuple[Path, str]]:
    """Where each output of a render whose colour file is ``path`` goes, and in which
    format: {name: (path, "png8" | "png16" | "npy" | "npz")}."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return {name: (path, "npz") for name, _ in specs}
    if suffix not in (".png", ".npy"):
        raise SceneError(f"{path}: the output must end in .png, .npy or .npz")
    out = {}
    for name, fmt in specs:
        fmt = fmt or (PNG_DEFAULT[name] if suffix == ".png" else "npy")
        ext = ".npy" if fmt == "npy" else ".png"
        target = (
            path.with_suffix(ext) if name == "color" else path.with_name(f"{path.stem}_{name}{ext}")
        )
        out[name] = (target, fmt)
    return out


def color_read(path: str | Path, specs, encoding: str = "srgb") -> str:
    """How a render whose outputs ``specs`` go to ``path`` should read its colour back
    (:data:`glshade.gpu.readback.COLOR_READS`): ``"srgb8"`` (``"linear8"``) when the colour
    is written as an 8-bit PNG with that encoding and nothing else needs the float colour
    (no ``.npy``, no ``.npz``), else ``"float"``. Checks nothing: an unusable ``path`` or
    spec reads float, and the write then says what is wrong."""
    try:
        check_encoding(encoding)
        plan = files(path, specs)
    except SceneError:
        return "float"
    if plan.get("color", (None, None))[1] != "png8":
        return "float"
    return "srgb8" if encoding == "srgb" else "linear8"


def _png8_colour(result, encoding: str):
    """The 8-bit colour of a RenderResult if it was read back so, encoded as asked."""
    color8 = getattr(result, "color8", None)
    if color8 is not None and getattr(result, "color8_encoding", None) == encoding:
        return color8
    return None


def save_color(
    path: str | Path, result, encoding: str = "srgb", compression: int | None = None
) -> Path:
    """Write a RenderResult's colour by extension as :func:`~glshade.imaging.save.save_image`
    does, a PNG from its 8-bit read-back (``result.color8``) when it has one in
    ``encoding``."""
    check_encoding(encoding)
    u8 = _png8_colour(result, encoding)
    if u8 is not None and Path(path).suffix.lower() == ".png":
        return save_png8(path, u8, compression)
    return save_image(path, result.output("color"), encoding, compression)


def _write_bytes(data: bytes, f: BinaryIO) -> None:
    f.write(data)


def _png16(a: np.ndarray, level: int) -> bytes:
    return png.encode(a.astype(np.uint16), level)


def _png8_grey(a: np.ndarray, level: int) -> bytes:
    """An 8-bit grey (h, w) or RGB (h, w, 3) PNG."""
    return png.encode(a.astype(np.uint8), level)


def _encode(name: str, fmt: str, a: np.ndarray, depth_scale: float) -> np.ndarray:
    """The integer pixels of a non-colour PNG, or a SceneError when they do not fit."""
    if name in ("depth", "distance"):
        finite = np.isfinite(a)
        v = np.where(finite, np.rint(a.astype(np.float64) * depth_scale), 0.0)
        top = float(v.max()) if v.size else 0.0
        if top > 65535:
            raise SceneError(
                f"{name} up to {float(a[finite].max()):.6g} at --depth-scale {depth_scale:g} "
                f"is {top:.0f}, past a 16-bit PNG's 65535; use a smaller --depth-scale or npy"
            )
        return v.astype(np.uint16)
    if name == "normal":
        n = np.rint((np.clip(a, -1, 1) + 1.0) * 127.5)
        covered = np.any(a != 0, axis=-1, keepdims=True)
        return np.where(covered, n, 0).astype(np.uint8)
    if name == "mask":
        return np.where(a, 255, 0).astype(np.uint8)
    top = 255 if fmt == "png8" else 65535
    v = a.astype(np.int64) + 1
    if v.size and int(v.max()) > top:
        raise SceneError(
            f"{name} up to {int(v.max()) - 1} does not fit an {fmt[3:]}-bit PNG "
            f"(at most {top - 1}); use {'png16 or ' if fmt == 'png8' else ''}npy"
        )
    return v.astype(np.uint16 if fmt == "png16" else np.uint8)


def write_outputs(
    result,
    path: str | Path,
    specs,
    *,
    encoding: str = "srgb",
    compression: int | None = None,
    depth_scale: float = 1000.0,
) -> dict[str, Path]:
    """Write the outputs ``specs`` (from :func:`parse_specs`) of a RenderResult.

    Returns
    -------
    dict
        {output name: the file it went to}.

    Raises
    ------
    SceneError
        An output the format cannot hold; nothing is written then.
    """
    level = compress_level(compression)
    if not (isinstance(depth_scale, (int, float)) and depth_scale > 0):
        raise SceneError(f"--depth-scale {depth_scale!r} must be a positive number")
    plan = files(path, specs)
    color8 = _png8_colour(result, encoding) if plan.get("color", ("", ""))[1] == "png8" else None
    arrays = {
        name: color8 if name == "color" and color8 is not None else result.output(name)
        for name, _ in specs
    }
    if any(fmt == "npz" for _, fmt in plan.values()):
        target = next(iter(plan.values()))[0]
        clean = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
        atomic_write(target, lambda f: np.savez(f, allow_pickle=True, **clean))
        return {name: target for name in arrays}
    encoded: dict[str, bytes | None] = {}
    for name, (_, fmt) in plan.items():  # every check before the first write
        if name == "color" or fmt == "npy":
            encoded[name] = None
        else:
            v = _encode(name, fmt, arrays[name], depth_scale)
            encoded[name] = _png16(v, level) if v.dtype == np.uint16 else _png8_grey(v, level)
    written = {}
    # the colour file last: a batch that finds it takes the render as finished
    order = sorted(plan, key=lambda n: n == "color")
    for name in order:
        target, fmt = plan[name]
        a = arrays[name]
        if fmt == "npy":
            data = np.ascontiguousarray(a)
            atomic_write(target, partial(np.save, arr=data, allow_pickle=False))
        elif name == "color" and color8 is not None:
            save_png8(target, a, compression)
        elif name == "color":
            save_png(target, a, encoding, compression)
        else:
            data_bytes = encoded[name]
            assert data_bytes is not None  # encoded above: neither the colour nor .npy
            atomic_write(target, partial(_write_bytes, data_bytes))
        written[name] = target
    return written
