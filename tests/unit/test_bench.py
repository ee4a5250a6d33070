"""The bench: its metrics on cases with a known answer, the reference method against the
numpy oracle, and a ``--quick`` run whose outputs hold every method and sweep. No test
asserts a timing."""

import argparse

import numpy as np
import pytest

from glshade import builtin, cpu
from glshade.errors import GlshadeError
from glshade.imaging import metrics
from glshade.tools import bench

# -- metrics -----------------------------------------------------------------------------


def _image(h=8, w=10, seed=0, covered=None):
    rng = np.random.default_rng(seed)
    img = np.zeros((h, w, 4))
    img[..., :3] = rng.uniform(0.0, 1.0, (h, w, 3))
    img[..., 3] = 1.0 if covered is None else covered
    return img


def test_an_image_against_itself_has_zero_error():
    img = _image()
    m, err = metrics.compare(img, img)
    assert m["pixels"] == 80
    assert m["rmse"] == 0.0 and m["max"] == 0.0 and m["p99"] == 0.0 and m["over_step"] == 0.0
    assert m["coverage_mismatch"] == 0
    assert np.all(err == 0.0)


def test_a_constant_offset_gives_that_offset():
    img = _image()
    off = img.copy()
    off[..., :3] += 0.0123
    m, _ = metrics.compare(off, img)
    assert m["rmse"] == pytest.approx(0.0123, abs=1e-12)
    assert m["max"] == pytest.approx(0.0123, abs=1e-12)
    assert m["p99"] == pytest.approx(0.0123, abs=1e-12)
    assert m["over_step"] == 1.0  # 0.0123 > 1/255 = 0.00392


def test_the_error_is_the_largest_channel_difference():
    a = _image(2, 2)
    b = a.copy()
    b[0, 0, 1] += 0.5
    b[0, 0, 2] -= 0.25
    e = metrics.error_image(a, b)
    assert e[0, 0] == pytest.approx(0.5)
    assert np.all(e.ravel()[1:] == 0.0)


def test_a_known_fraction_of_pixels_over_one_step():
    img = _image(10, 10)
    off = img.copy()
    # 37 pixels 2/255 off, the others 0.5/255 off
    flat = off.reshape(-1, 4)
    flat[:37, :3] += 2.0 / 255.0
    flat[37:, :3] += 0.5 / 255.0
    m, _ = metrics.compare(off, img)
    assert m["over_step"] == pytest.approx(0.37)
    assert m["max"] == pytest.approx(2.0 / 255.0)
    rms = np.sqrt((37 * (2.0 / 255) ** 2 + 63 * (0.5 / 255) ** 2) / 100)
    assert m["rmse"] == pytest.approx(rms)


def test_the_99th_percentile_of_a_ramp():
    errors = np.arange(101, dtype=np.float64)  # 0..100: p99 is 99 (linear interpolation)
    assert metrics.summarize(errors)["p99"] == pytest.approx(99.0)
    assert metrics.summarize(errors)["max"] == 100.0


def test_only_pixels_both_images_cover_count():
    cov = np.ones((4, 4))
    cov[0] = 0.0  # top row background in one image
    a = _image(4, 4, covered=cov)
    b = _image(4, 4, seed=1)
    b[..., :3] = a[..., :3] + 0.1
    b[0, :, :3] += 5.0  # a huge error where a is background: ignored
    m, err = metrics.compare(a, b)
    assert m["pixels"] == 12
    assert m["coverage_mismatch"] == 4
    assert m["max"] == pytest.approx(0.1)
    assert np.isnan(err[0]).all()


def test_no_covered_pixel_gives_nan_not_an_error():
    m = metrics.summarize(np.full((3, 3), np.nan))
    assert m["pixels"] == 0 and np.isnan(m["rmse"])


def test_headline_picks_the_fewest_triangles_reaching_the_target():
    rows = [
        {
            "surface": "s",
            "method": "phong",
            "triangles": t,
            "err_rmse": e,
            "frame_ms": f,
            "setup_s": 0,
        }
        for t, e, f in ((100, 0.02, 1.0), (400, 3.0 / 255, 2.0), (1600, 0.5 / 255, 3.0))
    ]
    got = {(h["target_steps"], h["method"]): h for h in bench.headline(rows)}
    assert got[(4, "phong")]["triangles"] == 400 and got[(4, "phong")]["frame_ms"] == 2.0
    assert got[(1, "phong")]["triangles"] == 1600
    assert got[(1, "walia-singh")]["triangles"] is None


def test_exact_normal_of_the_sphere_is_radial():
    p = np.array([[0.0, 0.0, 2.0], [3.0, 4.0, 0.0], [1.0, 2.0, 2.0]])
    n = cpu.exact_normal({"kind": "sphere", "center": (0.0, 0.0, 0.0)}, p)
    assert np.allclose(n, [[0, 0, 1], [0.6, 0.8, 0], [1 / 3, 2 / 3, 2 / 3]])  # |(1, 2, 2)| = 3
    moved = cpu.exact_normal({"kind": "sphere", "center": (1.0, -1.0, 0.0)}, p)
    assert np.allclose(moved[0], np.array([-1.0, 1.0, 2.0]) / np.sqrt(6))


def test_exact_normal_of_the_torus_points_away_from_its_core_circle():
    """Ring of radius 1 around y: the normal is the unit vector from the nearest point of
    the core circle, on the surface (tube radius 0.35) or off it."""
    torus = builtin("torus").analytic
    p = np.array(
        [
            [1.35, 0.0, 0.0],  # outer equator
            [-0.65, 0.0, 0.0],  # inner equator: towards the axis
            [0.0, 0.35, 1.0],  # top of the tube
            [0.0, -0.3, -1.4],  # below and outside the tube on -z: (0, -0.3, -0.4) / 0.5
        ]
    )
    n = cpu.exact_normal(torus, p)
    assert np.allclose(n, [[1, 0, 0], [1, 0, 0], [0, 1, 0], [0, -0.6, -0.8]])


def test_exact_normal_of_the_wave_is_minus_its_gradient_and_one():
    """z = a sin(kx) sin(ky), a = 0.25, k = 3: at kx = pi/2, ky = pi/4 the slope is all
    in y, dz/dy = a k cos(pi/4) = 0.75/sqrt2; at kx = pi/4, ky = pi/2 all in x."""
    wave = builtin("wave", amplitude=0.25, frequency=3.0).analytic
    p = np.array([[np.pi / 6, np.pi / 12, 0.0], [np.pi / 12, np.pi / 6, 0.0]])
    n = cpu.exact_normal(wave, p)
    g = 0.75 / np.sqrt(2)
    assert np.allclose(n, np.array([[0, -g, 1], [-g, 0, 1]]) / np.sqrt(1 + g * g))


# -- the quick bench ---------------------------------------------------------------------


def _args(*argv):
    p = argparse.ArgumentParser()
    bench.configure_parser(p)
    return p.parse_args(list(argv))


def test_parser_defaults_and_only():
    a = _args()
    assert a.output == "bench-out" and not a.quick and a.backend == "auto"
    assert bench.parse_sweeps("lights,setup") == ("lights", "setup")
    with pytest.raises(GlshadeError, match="unknown sweep"):
        bench.parse_sweeps("lights,nope")


def test_bench_refuses_what_it_cannot_measure():
    with pytest.raises(GlshadeError, match="--methods = 'hybird' is not allowed"):
        bench.run(_args("--quick", "--methods", "hybird"))
    with pytest.raises(GlshadeError, match="--against applies to --mesh FILE"):
        bench.run(_args("--quick", "--against", "phong"))
    with pytest.raises(GlshadeError, match="need --mesh FILE"):
        bench.parse_sweeps("mesh")


def _results():
    return {"meta": {"methods": ["phong"], "machine": "m", "platform": "p", "numpy": "1",
                     "config": {"size": 8, "rounds": 1, "frames": 1}}}  # fmt: skip


@pytest.mark.parametrize("failure", [OSError("disk full"), KeyboardInterrupt()])
def test_an_interrupted_write_leaves_the_previous_outputs_whole(tmp_path, monkeypatch, failure):
    from glshade.tools.bench import report

    out = tmp_path / "out"
    report.write_all(_results(), {}, out, plots=False)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert set(before) == {"bench.json", "bench.csv", "summary.md", "report.html"}
    newer = _results()
    newer["meta"]["machine"] = "another machine"

    def broken(results):  # bench.json and bench.csv are written by then, summary.md is not
        raise failure

    monkeypatch.setattr(report, "summary_markdown", broken)
    with pytest.raises((GlshadeError, KeyboardInterrupt)):
        report.write_all(newer, {}, out, plots=False)
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert after == before  # no new bench.json beside the old summary
    assert sorted(p.name for p in out.iterdir()) == [
        "bench.csv",
        "bench.json",
        "report.html",
        "summary.md",
    ]
    monkeypatch.undo()
    report.write_all(newer, {}, out, plots=False)
    assert b"another machine" in (out / "bench.json").read_bytes()
    assert b"another machine" in (out / "summary.md").read_bytes()
    assert not list(out.glob(".staging-*"))
