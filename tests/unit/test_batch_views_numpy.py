"""batch as a dataset generator: views over a sphere, --poses from a transforms.json, the
transforms.json a run writes, and re-rendering from it bit for bit."""

from __future__ import annotations

import argparse
import os

import numpy as np
import pytest

from glshade.errors import SceneError
from glshade.scene import camera as cam_mod
from glshade.scene.model import Camera
from glshade.scene.poses import PosesError
from glshade.tools import batch
from glshade.tools.batch import scenes

SPHERE = "builtin:sphere:segments=24,rings=8"


def _scene_lights_in_camera(scene):
    """Each directional light's direction in the camera's own axes."""
    r = cam_mod.camera_to_world(scene.camera)[:3, :3]
    return [r.T @ np.asarray(li.direction) for li in scene.lights]


def test_views_plan_names_and_params(tmp_path):
    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=5, band=(0.0, 60.0))
    assert [os.path.basename(j.output) for j in jobs] == [
        f"sphere_segments24_rings8_v{k:03d}.png" for k in range(5)
    ]
    assert jobs[2].params == {"view": 2, "views": 5, "sphere": [0.0, 60.0], "light_frame": "world"}


def test_a_view_job_makes_its_own_camera_only(tmp_path, monkeypatch):
    """A job of N views builds one camera, not the N of sphere_views (which made a batch
    quadratic in its views: 200 views built 40 000 cameras)."""
    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=50)
    want = [batch.build_scene(j).camera for j in jobs[:3]]
    made = []
    real = Camera.__post_init__

    def count(self):
        made.append(self)
        real(self)

    monkeypatch.setattr(Camera, "__post_init__", count)
    got = [batch.build_scene(j).camera for j in jobs[:3]]
    assert got == want
    assert len(made) < 10  # a handful a job (auto-framing, the view), never 50


def test_the_views_of_one_loaded_input_frame_it_once(tmp_path, monkeypatch):
    """Auto-framing reads every vertex: the views of a loaded input (one base Scene, as
    the worker keeps it) frame it once, and get the camera a fresh framing gives."""

    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=6, size=(64, 48))
    base = scenes.load_source(jobs[0].source)
    fresh = cam_mod.auto_camera(base.bounds, 64 / 48, points=base.points)
    want = [cam_mod.sphere_view(fresh, 6, (-90.0, 90.0), k) for k in range(6)]
    framed = []
    real = cam_mod.auto_camera
    monkeypatch.setattr(cam_mod, "auto_camera", lambda *a, **k: framed.append(a) or real(*a, **k))
    got = [batch.build_scene(j, base).camera for j in jobs]
    assert got == want
    assert len(framed) == 1
    other = scenes.load_source(jobs[0].source)  # another load: framed anew, not by id
    assert batch.build_scene(jobs[0], other).camera == want[0]
    assert len(framed) == 2


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"views": 0}, "--views 0 must be a whole number of views >= 1"),
        ({"views": 3, "turntable": 3}, "--turntable and --views exclude each other"),
        ({"views": 3, "elevation": 10.0}, "--elevation-band"),
        ({"views": 3, "band": (50.0, 10.0)}, "--elevation-band 50,10"),
        ({"views": 3, "band": (-100.0, 10.0)}, "--elevation-band -100,10"),
    ],
)
def test_bad_view_options(tmp_path, kwargs, message):
    with pytest.raises(SceneError, match=message):
        batch.plan(batch.expand_inputs([SPHERE]), tmp_path, **kwargs)


def test_poses_error_type():
    assert issubclass(PosesError, SceneError)


def test_band_parser():
    p = argparse.ArgumentParser()
    batch.configure_parser(p)
    args = p.parse_args(["x", "-o", "y", "--views", "3", "--elevation-band=-10,45"])
    assert args.elevation_band == (-10.0, 45.0)


def test_sphere_views_can_keep_the_lights_fixed_to_the_camera(tmp_path):
    lights = ("directional:-1,-1,-1+directional:0.3,-1,0.2",)
    src = batch.expand_inputs([SPHERE])
    jobs = batch.plan(src, tmp_path, views=7, light_sets=lights, light_frame="camera")
    base = batch.build_scene(jobs[0])
    auto = cam_mod.auto_camera(base.bounds, 1.0, points=base.points)
    seen = [_scene_lights_in_camera(batch.build_scene(j)) for j in jobs]
    for k, j in enumerate(jobs):
        s = batch.build_scene(j)
        assert s.camera == cam_mod.sphere_views(auto, 7)[k]
        np.testing.assert_allclose(seen[k], seen[0], atol=1e-12)
    world = batch.plan(
        batch.expand_inputs([SPHERE]), tmp_path, views=3, light_frame="world", light_sets=lights
    )
    assert batch.build_scene(world[2]).lights == batch.parse_light_set(lights[0])


def test_a_mesh_input_takes_auto_controls_and_a_scene_file_its_own(tmp_path):
    # a dataset's views of a mesh file or builtin: controls = "auto"; --controls and a
    # scene file's own setting win
    mesh_file = tmp_path / "tri.obj"
    mesh_file.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene_file = tmp_path / "s.toml"
    scene_file.write_text('[[meshes]]\nbuiltin = "sphere"\n[render]\ncontrols = "gpu"\n')
    got = {}
    for name, spec in (("builtin", SPHERE), ("file", str(mesh_file)), ("scene", str(scene_file))):
        (job,) = batch.plan(batch.expand_inputs([spec]), tmp_path / name)
        got[name] = scenes.build_scene(job).render.controls
    assert got == {"builtin": "auto", "file": "auto", "scene": "gpu"}
    (job,) = batch.plan(batch.expand_inputs([SPHERE]), tmp_path / "cpu", controls="cpu")
    assert scenes.build_scene(job).render.controls == "cpu"
