"""The bench: its metrics on cases with a known answer, the reference method against the
numpy oracle, and a ``--quick`` run whose outputs hold every method and sweep. No test
asserts a timing."""

import argparse
import csv
import json

import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin, cpu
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


# -- the reference method against numpy at pixel centres ---------------------------------

ORTHO = Camera("orthographic", eye=(0.5, 0.8, 4.0), height=2.6)
PERSP = Camera("perspective", eye=(0.5, 0.8, 4.0), fov=40)
WAVE_ORTHO = Camera("orthographic", eye=(0.3, -2.0, 2.5), up=(0, 0, 1), height=2.4)
WAVE_PERSP = Camera("perspective", eye=(0.3, -2.0, 2.5), up=(0, 0, 1), fov=45)
MESHES = {
    "sphere": (lambda: builtin("sphere", segments=12, rings=6), ORTHO, PERSP),
    "torus": (lambda: builtin("torus", segments=12, rings=8), ORTHO, PERSP),
    "wave": (lambda: builtin("wave", resolution=6), WAVE_ORTHO, WAVE_PERSP),
}


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
@pytest.mark.parametrize("kind", sorted(MESHES))
def test_reference_method_equals_numpy_exact_normals(glshade_gl, kind, projection):
    make, ortho, persp = MESHES[kind]
    lights = (
        Light(direction=(-1, -0.7, -1.5)),
        Light("point", position=(2, 1.5, 3), intensity=0.6),
    )
    scene = Scene(
        (SceneMesh(make(), material=Material(color=(0.8, 0.6, 0.4), shininess=20)),),
        lights,
        ortho if projection == "orthographic" else persp,
        RenderSettings(method="reference", size=(64, 64), samples=0),
    )
    gpu = glshade_gl.render(scene)
    oracle = cpu.render(scene)
    sure = ~oracle.ambiguous
    assert np.array_equal(gpu.mask[sure], oracle.covered[sure]), "coverage differs"
    both = gpu.mask & oracle.covered & sure
    assert both.sum() > 300
    err = np.abs(gpu.color[..., :3] - oracle.color[..., :3])[both].max()
    assert err < 1e-4
    # and it is not Phong: the exact normal shades differently on these coarse meshes
    phong = cpu.render(scene.with_render(method="phong"))
    assert np.abs(phong.color[..., :3] - oracle.color[..., :3])[both].max() > 1e-2


def test_exact_normal_of_the_sphere_is_radial():
    p = np.array([[0.0, 0.0, 2.0], [3.0, 4.0, 0.0]])
    n = cpu.exact_normal({"kind": "sphere", "center": (0.0, 0.0, 0.0)}, p)
    assert np.allclose(n, [[0, 0, 1], [0.6, 0.8, 0]])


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


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory, glshade_renderer):
    out = tmp_path_factory.mktemp("bench")
    assert bench.run(_args("--quick", "-o", str(out), "--no-progress")) == 0
    return out


def test_quick_bench_writes_every_method_and_sweep(quick_run):
    data = json.loads((quick_run / "bench.json").read_text())
    for sweep in bench.SWEEPS:
        assert data[sweep], f"sweep {sweep} is empty"
    methods = {r["method"] for r in data["tessellation"]}
    assert methods == set(bench.default_methods())
    assert {"hybrid", "schlick"} <= methods
    assert {r["surface"] for r in data["tessellation"]} == {"sphere", "wave"}
    assert {r["lights"] for r in data["lights"]} == {1, 2, 4, 8}
    assert {r["method"] for r in data["setup"]} == {"phong", "lee-jen", "walia-singh"}
    options = {r["option"] for r in data["options"]}
    for name in ("highlight culling", "specular", "barycentrics", "light", "camera"):
        assert name in options
    assert any(o.startswith("spec: ") for o in options)
    assert data["headline"]
    assert data["meta"]["machine"]
    for r in data["tessellation"]:
        assert r["frame_ms"] > 0 and r["setup_s"] > 0
        if r["method"] == "reference":
            assert r["err_rmse"] == 0.0  # against itself
        else:
            assert r["err_rmse"] >= 0 and r["err_pixels"] > 100
            assert r["err_coverage_mismatch"] == 0  # same triangles: same silhouette
    for r in data["highlights"]:
        assert 0.0 <= r["highlight_culled_pixels"] <= 1.0
    # the controls sweep: numpy and vertex-stage control values at each light count
    ct = {(r["lights"], r["controls"]): r for r in data["controls"]}
    assert set(ct) == {(n, c) for n in (1, 4) for c in ("cpu", "gpu")}
    for n in (1, 4):
        cpu, gpu = ct[(n, "cpu")], ct[(n, "gpu")]
        # 36 bytes a triangle of corner positions, then m + 1 records (a spare one at
        # the end) of 12 values a light + the flags word in whole 3-word groups, or of
        # 27 source floats in 30 words
        m = cpu["triangles"]
        assert cpu["upload_bytes"] == 36 * m + 4 * 3 * -(-(12 * n + 1) // 3) * (m + 1)
        assert gpu["upload_bytes"] == 36 * m + 120 * (m + 1)
        # per pixel from two lights where the corners outnumber the pixels (PER_PIXEL_RULE)
        per_pixel = n >= 2 and 3 * m > gpu["size"] ** 2
        assert gpu["where"] == ("per pixel" if per_pixel else "vertex stage")
        assert cpu["where"] == "numpy"
        assert gpu["frame_ratio_cpu"] > 0 and cpu["frame_ms"] > 0


def test_quick_bench_errors_fall_with_tessellation(quick_run):
    data = json.loads((quick_run / "bench.json").read_text())
    for m in ("gouraud", "phong", "lee-jen", "walia-singh"):
        got = sorted(
            (r for r in data["tessellation"] if r["surface"] == "sphere" and r["method"] == m),
            key=lambda r: r["triangles"],
        )
        assert got[-1]["err_rmse"] < got[0]["err_rmse"], m


def test_quick_bench_csv_summary_and_plots(quick_run):
    with open(quick_run / "bench.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["sweep"] for r in rows} >= set(bench.SWEEPS)
    text = (quick_run / "summary.md").read_text()
    assert "## Headline" in text and "walia-singh" in text
    for name in ("error-time", "error-triangles", "lights", "resolution"):
        assert (quick_run / f"bench-{name}.png").stat().st_size > 1000
    assert list((quick_run / "errors").glob("*.png"))


# -- methods, a user's mesh, atomic outputs ------------------------------------------------


def test_quick_bench_of_chosen_methods_on_a_users_mesh(glshade_renderer, tmp_path):
    from pathlib import Path

    mesh = Path(__file__).resolve().parent.parent / "examples" / "teapot.obj"
    out = tmp_path / "b"
    argv = ["--quick", "--size", "64", "--no-progress", "--no-plots", "-o", str(out)]
    argv += ["--mesh", str(mesh), "--methods", "phong,hybrid,walia-singh", "--against", "phong"]
    assert bench.run(_args(*argv)) == 0
    data = json.loads((out / "bench.json").read_text())
    assert data["meta"]["methods"] == ["phong", "hybrid", "walia-singh"]
    assert data["meta"]["against"] == "phong" and data["meta"]["mesh"] == "teapot"
    rows = {r["method"]: r for r in data["mesh"]}
    assert set(rows) == {"phong", "hybrid", "walia-singh"}
    assert rows["phong"]["err_rmse"] == 0.0  # against itself
    assert rows["hybrid"]["err_rmse"] > 0.0 and rows["hybrid"]["err_pixels"] > 100
    assert rows["walia-singh"]["relight_s"] > 0 and rows["hybrid"]["triangles"] == 992
    assert {r["method"] for r in data["mesh-setup"]} == {"phong", "hybrid", "walia-singh"}
    assert "tessellation" not in data  # the sphere sweeps only when --only names them
    assert "## Your mesh: teapot (992 triangles)" in (out / "summary.md").read_text()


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
