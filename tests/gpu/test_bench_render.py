"""The bench: its metrics on cases with a known answer, the reference method against the
numpy oracle, and a ``--quick`` run whose outputs hold every method and sweep. No test
asserts a timing."""

import argparse
import csv
import json

import numpy as np
import pytest
from helpers import ROOT

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin, cpu
from glshade.tools import bench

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


# -- the quick bench ---------------------------------------------------------------------


def _args(*argv):
    p = argparse.ArgumentParser()
    bench.configure_parser(p)
    return p.parse_args(list(argv))


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory, glshade_renderer):
    out = tmp_path_factory.mktemp("bench")
    assert bench.run(_args("--quick", "-o", str(out), "--no-progress")) == 0
    return out


@pytest.mark.slow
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
        # the 18 source floats in 21 words; the GPU's corners are read from the positions,
        # which carry two spare 12-byte records for it
        m = cpu["triangles"]
        assert cpu["upload_bytes"] == 36 * m + 4 * 3 * -(-(12 * n + 1) // 3) * (m + 1)
        assert gpu["upload_bytes"] == 36 * m + 24 + 84 * (m + 1)
        # per pixel from two lights where the corners outnumber the pixels (PER_PIXEL_RULE)
        per_pixel = n >= 2 and 3 * m > gpu["size"] ** 2
        assert gpu["where"] == ("per pixel" if per_pixel else "vertex stage")
        assert cpu["where"] == "numpy"
        assert gpu["frame_ratio_cpu"] > 0 and cpu["frame_ms"] > 0


@pytest.mark.slow
def test_quick_bench_errors_fall_with_tessellation(quick_run):
    """On both surfaces, every interpolating method's error against the exact normals
    falls at each step of the tessellation."""
    data = json.loads((quick_run / "bench.json").read_text())
    for surface in ("sphere", "wave"):
        for m in ("gouraud", "phong", "lee-jen", "walia-singh"):
            got = sorted(
                (r for r in data["tessellation"] if r["surface"] == surface and r["method"] == m),
                key=lambda r: r["triangles"],
            )
            assert len(got) >= 3, (surface, m)
            errors = [r["err_rmse"] for r in got]
            assert all(np.diff(errors) < 0), (surface, m, errors)


@pytest.mark.slow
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

    mesh = ROOT / "examples" / "teapot.obj"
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
