"""Shading error metrics of the bench, pure numpy: image against reference -> numbers.

The error at a pixel is the largest absolute difference over the R, G and B channels, in
linear intensity (so a constant offset of every channel by c gives an error of c). Metrics
are taken over the pixels both images cover (alpha > 0), the surface only.
"""

from __future__ import annotations

import numpy as np

#: One 8-bit step: the "visible" error threshold the bench counts pixels over.
STEP = 1.0 / 255.0


def covered(rgba: np.ndarray) -> np.ndarray:
    """(h, w) bool: pixels an RGBA image (h, w, 4) covers (alpha > 0)."""
    return np.asarray(rgba)[..., 3] > 0.0


def error_image(
    image: np.ndarray, reference: np.ndarray, mask: np.ndarray | None = None
) -> np.ndarray:
    """Per-pixel error: max over RGB of ``|image - reference|``.

    Parameters
    ----------
    image, reference : (h, w, 4) or (h, w, 3) float
        Linear colour; alpha (when present) is ignored here.
    mask : (h, w) bool, optional
        Pixels to keep; the others are NaN. Default: every pixel.

    Returns
    -------
    (h, w) float64
    """
    a = np.asarray(image, dtype=np.float64)
    b = np.asarray(reference, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 3 or a.shape[2] not in (3, 4):
        raise ValueError(f"images must both be (h, w, 3|4); got {a.shape} and {b.shape}")
    err = np.abs(a[..., :3] - b[..., :3]).max(axis=2)
    if mask is not None:
        m = np.asarray(mask, dtype=bool)
        if m.shape != err.shape:
            raise ValueError(f"mask has shape {m.shape}, images have {err.shape}")
        err = np.where(m, err, np.nan)
    return err


def summarize(errors: np.ndarray, threshold: float = STEP) -> dict[str, float]:
    """RMSE, max, 99th percentile and the share over ``threshold`` of per-pixel errors.

    Parameters
    ----------
    errors : (...) float
        Per-pixel errors; NaN entries (pixels off the surface) are left out.

    Returns
    -------
    dict
        ``pixels`` (count), ``rmse``, ``max``, ``p99`` (linear intensity) and
        ``over_step``: the share of pixels whose error exceeds ``threshold`` (1/255).
        With no pixel, the errors are NaN and ``pixels`` is 0.
    """
    e = np.asarray(errors, dtype=np.float64).ravel()
    e = e[np.isfinite(e)]
    if e.size == 0:
        nan = float("nan")
        return {"pixels": 0, "rmse": nan, "max": nan, "p99": nan, "over_step": nan}
    return {
        "pixels": int(e.size),
        "rmse": float(np.sqrt(np.mean(e * e))),
        "max": float(e.max()),
        "p99": float(np.percentile(e, 99)),
        "over_step": float(np.mean(e > threshold)),
    }


def compare(image: np.ndarray, reference: np.ndarray) -> tuple[dict[str, float], np.ndarray]:
    """Metrics of ``image`` against ``reference`` over the pixels both cover.

    Parameters
    ----------
    image, reference : (h, w, 4) float
        Linear RGBA renders of the same scene and triangles.

    Returns
    -------
    metrics : dict
        :func:`summarize` of the error image, plus ``coverage_mismatch``: pixels covered by
        one image and not the other (0 when the triangles are the same).
    errors : (h, w) float64
        :func:`error_image`, NaN off the common surface.
    """
    ca, cb = covered(image), covered(reference)
    err = error_image(image, reference, ca & cb)
    out = summarize(err)
    out["coverage_mismatch"] = int(np.count_nonzero(ca != cb))
    return out, err
