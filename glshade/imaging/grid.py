"""Labelled grids of images (the comparison sheets and galleries).

:func:`grid` draws its background and labels on an 8-bit sRGB layer with pillow (so text
antialiasing looks as it does everywhere else), converts that layer to linear with
:func:`~glshade.imaging.srgb.srgb_to_linear` and composites the tiles over it in linear
light. The result is linear like any other image, and encoding it reproduces the drawn
8-bit layer exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from glshade.errors import SceneError
from glshade.imaging.srgb import image_array, rgba, srgb_to_linear, to_uint8

__all__ = ["grid"]


def _load_font(size: int) -> Any:
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: the fixed bitmap font
        return ImageFont.load_default()


def _fit_text(draw: Any, text: str, font: Any, width: int) -> str:
    """``text``, shortened with an ellipsis until it is at most ``width`` pixels wide."""
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "…", font=font) > width:
        text = text[:-1]
    return text + "…" if text else ""


def grid(
    images: Sequence[np.ndarray],
    labels: Sequence[str] | None = None,
    ncols: int | None = None,
    padding: int = 4,
    label_height: int = 18,
    background: Sequence[float] = (0.12, 0.12, 0.12, 1.0),
    row_titles: Sequence[str] | None = None,
) -> np.ndarray:
    """Compose equally sized images into one labelled grid.

    Layout (all in pixels; ``lh = label_height`` if ``labels`` is given, else 0;
    ``tw`` = width of the row-title column, 0 without ``row_titles``)::

        W = tw + padding + ncols * (w + padding)
        H = padding + nrows * (lh + h + padding)

    Tile ``i`` goes to row ``i // ncols``, column ``i % ncols``; its label is drawn in
    white, centred in the ``lh`` band above it (shortened with "…" if wider than the tile).

    Parameters
    ----------
    images : sequence of (h, w, 4) float
        Linear RGBA tiles (or (h, w, 3), taken as opaque), all the same h and w. Tiles are
        composited over ``background`` with straight alpha.
    labels : sequence of str, optional
        One per image.
    ncols : int, optional
        Tiles per row; default all in one row.
    padding : int
        Gap around and between tiles.
    label_height : int
        Height of the label band above each tile.
    background : 3 or 4 floats
        Linear RGB[A] of the gaps and label bands.
    row_titles : sequence of str, optional
        One per row, drawn in a column to the left of the grid.

    Returns
    -------
    (H, W, 4) float32
        Linear RGBA (see the module notes on how labels are drawn).
    """
    from PIL import Image, ImageDraw

    if isinstance(images, np.ndarray) and images.ndim == 3:
        images = [images]
    tiles = [image_array(im) for im in images]
    if not tiles:
        raise SceneError("grid needs at least one image")
    h, w, _ = tiles[0].shape
    for i, t in enumerate(tiles):
        if t.shape[:2] != (h, w) or t.shape[2] not in (3, 4):
            raise SceneError(f"grid image {i} has shape {t.shape}; all must be ({h}, {w}, 4)")
    n = len(tiles)
    for name, value in (("padding", padding), ("label_height", label_height)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise SceneError(f"grid {name} = {value!r} must be a whole number >= 0")
    if ncols is None:
        ncols = n
    if isinstance(ncols, bool) or not isinstance(ncols, int) or ncols < 1:
        raise SceneError(f"grid ncols = {ncols!r} must be a whole number >= 1")
    ncols = min(ncols, n)
    nrows = -(-n // ncols)
    if labels is not None and len(labels) != n:
        raise SceneError(f"grid has {n} images but {len(labels)} labels")
    if row_titles is not None and len(row_titles) != nrows:
        raise SceneError(f"grid has {nrows} rows but {len(row_titles)} row titles")
    lh = label_height if labels is not None else 0
    bg = rgba(background, "grid background")

    font = _load_font(max(8, min(lh, h) - 6) if lh else max(8, min(18, h) - 6))
    measure = ImageDraw.Draw(Image.new("L", (1, 1)))
    tw = 0
    if row_titles is not None:
        tw = padding + max(
            int(math.ceil(measure.textlength(str(t), font=font))) for t in row_titles
        )
    width = tw + padding + ncols * (w + padding)
    height = padding + nrows * (lh + h + padding)

    # Background and text, in 8-bit sRGB.
    bg8 = to_uint8(bg[None, None, :])[0, 0]
    layer = Image.new("RGBA", (width, height), tuple(int(c) for c in bg8))
    draw = ImageDraw.Draw(layer)
    white = (255, 255, 255, 255)

    def origin(i: int) -> tuple[int, int]:
        r, c = divmod(i, ncols)
        return tw + padding + c * (w + padding), padding + r * (lh + h + padding)

    if labels is not None and lh:
        for i, label in enumerate(labels):
            x0, y0 = origin(i)
            text = _fit_text(draw, str(label), font, w)
            left, top, right, bottom = draw.textbbox((0, 0), text, font=font)
            xy = (x0 + (w - (right - left)) // 2 - left, y0 + (lh - (bottom - top)) // 2 - top)
            draw.text(xy, text, fill=white, font=font)
    if row_titles is not None:
        for r, title in enumerate(row_titles):
            left, top, right, bottom = draw.textbbox((0, 0), str(title), font=font)
            y = padding + r * (lh + h + padding) + lh + (h - (bottom - top)) // 2 - top
            draw.text((padding - left, y), str(title), fill=white, font=font)

    u8 = np.asarray(layer, dtype=np.float64) / 255.0
    out = u8.copy()
    out[..., :3] = srgb_to_linear(u8[..., :3])
    bg_lin = out[0, 0].copy()  # the background as quantized, so the gaps encode to bg8

    for i, tile in enumerate(tiles):
        x0, y0 = origin(i)
        y0 += lh
        t = np.clip(np.nan_to_num(tile, nan=0.0), 0.0, None)
        if t.shape[2] == 3:
            t = np.concatenate([t, np.ones((h, w, 1))], axis=2)
        a = np.clip(t[..., 3:4], 0.0, 1.0)
        out_a = a + bg_lin[3] * (1.0 - a)
        rgb = t[..., :3] * a + bg_lin[:3] * bg_lin[3] * (1.0 - a)
        rgb = np.divide(rgb, out_a, out=np.zeros_like(rgb), where=out_a > 0)
        out[y0 : y0 + h, x0 : x0 + w, :3] = rgb
        out[y0 : y0 + h, x0 : x0 + w, 3] = out_a[..., 0]
    return out.astype(np.float32)
