"""``glshade bench --only floor``: the section's structure, its sanity (the floor is no
higher than the frame) and what the floor draws. No test asserts a timing."""

import argparse
import json

import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin
from glshade.errors import RenderError
from glshade.tools import bench
from glshade.tools.bench import floor

METHODS = "gouraud,lee-jen,walia-singh,phong"


def _args(*argv):
    p = argparse.ArgumentParser()
    bench.configure_parser(p)
    return p.parse_args(list(argv))


@pytest.fixture(scope="module")
def floor_run(tmp_path_factory, glshade_renderer):
    out = tmp_path_factory.mktemp("floor")
    argv = ("--quick", "--only", "floor", "--methods", METHODS, "-o", str(out), "--no-progress")
    assert bench.run(_args(*argv)) == 0
    return out


def test_floor_rows_one_per_method_with_floor_below_frame(floor_run):
    rows = json.loads((floor_run / "bench.json").read_text())["floor"]
    assert [r["method"] for r in rows] == METHODS.split(",")
    for r in rows:
        # sanity, not speed: the pass-through floor draws a subset of the frame's work, so
        # its fastest round is no slower than the frame's slowest (on a loaded machine)
        assert r["fragment_floor_ms_min"] <= r["frame_ms_max"]
        assert r["frame_ms_min"] <= r["frame_ms"] <= r["frame_ms_max"]
        assert r["shading_ms"] == pytest.approx(r["frame_ms"] - r["fragment_floor_ms"])
        assert 0 < r["covered_pixels"] < r["size"] ** 2
        assert r["samples"] == max(bench.QUICK.rounds, 5)


def test_floor_claim_ratios_follow_their_definitions(floor_run):
    rows = json.loads((floor_run / "bench.json").read_text())["floor"]
    by = {r["method"]: r for r in rows}
    ws, lj, g = by["walia-singh"], by["lee-jen"], by["gouraud"]
    assert ws["against"] == "lee-jen"
    assert ws["frame_ratio"] == pytest.approx(ws["frame_ms"] / lj["frame_ms"])
    assert lj["frame_ratio"] == pytest.approx(1.0)
    base = lj["shading_ms"] - g["shading_ms"]
    if base > 0:
        want = (ws["shading_ms"] - g["shading_ms"]) / base
        assert ws["shading_over_gouraud"] == pytest.approx(want)
    else:
        assert ws["shading_over_gouraud"] is None


def test_floor_section_in_the_summary(floor_run):
    text = (floor_run / "summary.md").read_text()
    assert "## The floor: frame = floor + shading" in text
    assert "| walia-singh |" in text and "shading above gouraud" in text


def test_claim_without_gouraud_has_no_shading_ratio():
    rows = [
        {"method": "lee-jen", "frame_ms": 4.0, "shading_ms": 2.0},
        {"method": "walia-singh", "frame_ms": 3.0, "shading_ms": 1.0},
    ]
    out = floor.claim(rows)
    assert [r["frame_ratio"] for r in out] == [1.0, 0.75]
    assert all(r["shading_over_gouraud"] is None for r in out)
    with_g = floor.claim([*rows, {"method": "gouraud", "frame_ms": 2.0, "shading_ms": 0.5}])
    assert with_g[1]["shading_over_gouraud"] == pytest.approx((1.0 - 0.5) / (2.0 - 0.5))


def _scene(samples=0):
    return Scene(
        (SceneMesh(builtin("sphere", segments=16, rings=8), material=Material(shininess=20)),),
        (Light(direction=(-1, -0.7, -1.5)),),
        Camera("perspective", eye=(0.0, 0.0, 3.2), fov=40),
        RenderSettings(method="walia-singh", size=(48, 48), samples=samples),
    )


@pytest.mark.parametrize("samples", [0, 4])
def test_fragment_floor_draws_the_same_coverage_in_one_colour(glshade_gl, samples):
    scene = _scene(samples)
    with glshade_gl.prepare(scene) as p:
        glshade_gl.draw(p)
        shaded = glshade_gl.read(p)
        glshade_gl.draw(p, floor="fragment")
        flat = glshade_gl.read(p)
        # the same raster: the same depth buffer, bit for bit, and colour 1 on every
        # covered sample (resolved with MSAA: k / samples of the black background)
        assert np.array_equal(flat.depth, shaded.depth)
        steps = samples or 1
        grey = flat.color[flat.mask][:, :3]
        assert np.all(np.isin(grey, np.arange(steps + 1, dtype=np.float32) / steps))
        assert np.mean(grey == 1.0) > 0.8
        assert not np.allclose(shaded.color[shaded.mask][:, :3], 1.0)
        # raster only: colour writes off, so the colour stays the clear colour
        glshade_gl.draw(p, floor="raster")
        bare = glshade_gl.read(p)
        assert np.array_equal(bare.depth, shaded.depth)
        bg = np.asarray(scene.render.background[:3], dtype=np.float32)
        assert np.all(bare.color[..., :3] == bg)
        # and the scene draws as before afterwards (the colour mask is back on)
        glshade_gl.draw(p)
        assert np.array_equal(glshade_gl.read(p).color, shaded.color)


def test_unknown_floor_is_refused(glshade_gl):
    with glshade_gl.prepare(_scene()) as p, pytest.raises(RenderError, match="floor"):
        glshade_gl.draw(p, floor="vertex")
