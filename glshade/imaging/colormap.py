"""Colour maps: per-pixel values shown as a heatmap, and its colour bar.

The tables are matplotlib's perceptual colormaps, 16 of their sRGB colours evenly spaced
(entries 0, 17, ..., 255 of its 256-entry lists; ``tests/test_image.py`` checks them
against matplotlib where it is installed), interpolated in sRGB and converted to linear,
so a heatmap saved with the default sRGB encoding shows the colormap's real colours.
matplotlib itself is not used: it is an optional dependency (the ``bench`` extra), and
sampling its 256-entry tables instead of interpolating these keys would change every
heatmap's bytes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from glshade.errors import SceneError
from glshade.imaging.srgb import float_array, rgba, srgb_to_linear

__all__ = ["COLORMAPS", "colorbar", "heatmap"]

#: sRGB key colours, evenly spaced from 0 to 1, of matplotlib's perceptual colormaps.
COLORMAPS: dict[str, np.ndarray] = {
    "inferno": np.array(
        [
            (0.001462, 0.000466, 0.013866),
            (0.046915, 0.030324, 0.150164),
            (0.142378, 0.046242, 0.308553),
            (0.258234, 0.038571, 0.406485),
            (0.366529, 0.071579, 0.431994),
            (0.472328, 0.110547, 0.428334),
            (0.578304, 0.148039, 0.404411),
            (0.682656, 0.189501, 0.360757),
            (0.780517, 0.243327, 0.299523),
            (0.865006, 0.316822, 0.226055),
            (0.929644, 0.411479, 0.145367),
            (0.970919, 0.522853, 0.058367),
            (0.987622, 0.645320, 0.039886),
            (0.978806, 0.774545, 0.176037),
            (0.950018, 0.903409, 0.380271),
            (0.988362, 0.998364, 0.644924),
        ]
    ),
    "magma": np.array(
        [
            (0.001462, 0.000466, 0.013866),
            (0.043830, 0.033830, 0.141886),
            (0.123833, 0.067295, 0.295879),
            (0.232077, 0.059889, 0.437695),
            (0.341482, 0.080564, 0.492631),
            (0.445163, 0.122724, 0.506901),
            (0.550287, 0.161158, 0.505719),
            (0.658483, 0.196027, 0.490253),
            (0.767398, 0.233705, 0.457755),
            (0.868793, 0.287728, 0.409303),
            (0.944006, 0.377643, 0.365136),
            (0.981000, 0.498428, 0.369734),
            (0.994738, 0.624350, 0.427397),
            (0.997228, 0.747981, 0.516859),
            (0.993170, 0.870024, 0.626189),
            (0.987053, 0.991438, 0.749504),
        ]
    ),
}


def _colormap(name: str) -> np.ndarray:
    if name not in COLORMAPS:
        raise SceneError(f"cmap = {name!r} is not allowed; use one of: {', '.join(COLORMAPS)}")
    return COLORMAPS[name]


def _apply_colormap(t: np.ndarray, cmap: str) -> np.ndarray:
    """(...) t in [0, 1] -> (..., 3) float64 linear RGB."""
    keys = _colormap(cmap)
    x = np.linspace(0.0, 1.0, len(keys))
    srgb = np.stack([np.interp(t, x, keys[:, i]) for i in range(3)], axis=-1)
    return srgb_to_linear(srgb)


def heatmap(
    values: np.ndarray,
    vmax: float | None = None,
    cmap: str = "inferno",
    mask: np.ndarray | None = None,
    background: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
) -> np.ndarray:
    """Map ``|values|`` through a colormap, e.g. for per-pixel error images.

    Parameters
    ----------
    values : (h, w) float
        Any real values; the absolute value is shown. A ``numpy.ma`` masked array's mask
        is honoured.
    vmax : float, optional
        The value shown as the colormap's last colour (larger values clip to it). Default:
        the largest finite ``|value|`` on the valid pixels (1 if there is none or it is 0).
    cmap : {"inferno", "magma"}
    mask : (h, w) bool, optional
        True where ``values`` is valid (the surface, e.g. ``alpha > 0``). Pixels where it is
        False, and NaN / Inf pixels, get ``background``.
    background : 4 floats
        Linear RGBA for invalid pixels; transparent by default.

    Returns
    -------
    (h, w, 4) float32
        Linear RGBA, alpha 1 on valid pixels.
    """
    if np.ma.isMaskedArray(values):
        masked = np.ma.getmaskarray(values)
        values = np.ma.getdata(values)
    else:
        masked = None
    v = np.abs(float_array(values))
    if v.ndim != 2:
        raise SceneError(f"heatmap values must have shape (h, w), got {v.shape}")
    valid = np.isfinite(v)
    if masked is not None:
        valid &= ~masked
    if mask is not None:
        m = np.asarray(mask)
        if m.shape != v.shape:
            raise SceneError(f"heatmap mask has shape {m.shape}, values have {v.shape}")
        valid &= m.astype(bool)
    if vmax is None:
        vmax = float(v[valid].max()) if valid.any() else 0.0
        if not vmax > 0.0:
            vmax = 1.0
    elif (
        isinstance(vmax, bool)
        or not isinstance(vmax, (int, float, np.number))
        or not (math.isfinite(float(vmax)) and float(vmax) > 0.0)
    ):
        raise SceneError(f"heatmap vmax = {vmax!r} must be a finite number > 0")
    t = np.clip(np.where(valid, v, 0.0) / float(vmax), 0.0, 1.0)
    out = np.empty((*v.shape, 4), dtype=np.float64)
    out[..., :3] = _apply_colormap(t, cmap)
    out[..., 3] = 1.0
    out[~valid] = rgba(background, "background")
    return out.astype(np.float32)


def colorbar(height: int, width: int = 16, cmap: str = "inferno") -> np.ndarray:
    """A vertical colour ramp for a :func:`heatmap`: top row = ``vmax``, bottom row = 0.

    Returns
    -------
    (height, width, 4) float32
        Linear RGBA, opaque.
    """
    if (
        isinstance(height, bool)
        or isinstance(width, bool)
        or not isinstance(height, int)
        or not isinstance(width, int)
        or height < 1
        or width < 1
    ):
        raise SceneError(f"colorbar size {height!r} x {width!r} must be whole numbers >= 1")
    t = np.linspace(1.0, 0.0, height) if height > 1 else np.ones(1)
    rgb = _apply_colormap(t, cmap)
    out = np.ones((height, width, 4), dtype=np.float64)
    out[..., :3] = rgb[:, None, :]
    return out.astype(np.float32)
