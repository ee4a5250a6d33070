"""8-bit encoding by table: the same bytes as floor(255 * f(clip(x)) + 0.5) for every
float, checked where it is hardest (on and beside each of the 255 thresholds)."""

from __future__ import annotations

import numpy as np
import pytest

from glshade.imaging.encode import BINS, quantize, tables
from glshade.imaging.image import linear_to_srgb, to_uint8


def formula(x: np.ndarray, srgb: bool) -> np.ndarray:
    a = np.clip(np.nan_to_num(np.asarray(x, dtype=np.float64), nan=0.0), 0.0, 1.0)
    if srgb:
        a = np.where(a <= 0.0031308, 12.92 * a, 1.055 * np.power(a, 1 / 2.4) - 0.055)
    return np.floor(a * 255.0 + 0.5).astype(np.uint8)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("srgb", [True, False])
def test_table_equals_the_formula_at_and_beside_every_threshold(dtype, srgb):
    thr, _ = tables(linear_to_srgb if srgb else None, np.dtype(dtype))
    t = thr[:-1]
    below = np.nextafter(t, dtype(0))
    x = np.concatenate([t, below, np.nextafter(t, dtype(2))])
    np.testing.assert_array_equal(quantize(x, linear_to_srgb if srgb else None), formula(x, srgb))
    # the thresholds are the steps: value k + 1 starts exactly at t[k]
    np.testing.assert_array_equal(formula(t, srgb), np.arange(1, 256))
    np.testing.assert_array_equal(formula(below, srgb), np.arange(0, 255))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_table_equals_the_formula_on_random_and_special_values(dtype):
    rng = np.random.default_rng(7)
    x = np.concatenate(
        [
            rng.uniform(-0.2, 1.2, 300_000),
            rng.uniform(0, 0.004, 100_000),  # the linear toe, where steps are densest
            [np.nan, np.inf, -np.inf, 0.0, 1.0, -0.0, 1e-40, 0.0031308],
        ]
    ).astype(dtype)
    for srgb in (True, False):
        curve = linear_to_srgb if srgb else None
        np.testing.assert_array_equal(quantize(x, curve), formula(x, srgb))


def test_no_bin_holds_two_steps():
    """The one-comparison lookup needs at most one threshold per bin."""
    for curve in (linear_to_srgb, None):
        thr, _ = tables(curve, np.dtype(np.float64))
        bins = np.floor(thr[:-1] * BINS).astype(int)
        assert np.all(np.diff(bins) >= 1)


@pytest.mark.parametrize("shape", [(5, 7), (5, 7, 1), (5, 7, 2), (5, 7, 3), (5, 7, 4)])
@pytest.mark.parametrize("encoding", ["srgb", "linear"])
def test_to_uint8_encodes_colour_and_keeps_alpha_linear(shape, encoding):
    rng = np.random.default_rng(3)
    img = rng.uniform(-0.1, 1.1, shape).astype(np.float32)
    got = to_uint8(img, encoding)
    a = img if img.ndim == 3 else img[:, :, None]
    c = 3 if a.shape[2] >= 3 else 1
    expect = formula(a, False)
    expect[:, :, :c] = formula(a[:, :, :c], encoding == "srgb")
    np.testing.assert_array_equal(got, expect)
    # and the curve is the library's own
    np.testing.assert_allclose(linear_to_srgb(np.float64(0.5)), 0.7353569830524495)
