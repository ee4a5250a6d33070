"""batch as a dataset generator: views over a sphere, --poses from a transforms.json, the
transforms.json a run writes, and re-rendering from it bit for bit."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

import glshade
from glshade.imaging.image import to_uint8
from glshade.scene import camera as cam_mod
from glshade.scene.model import Camera, Light
from glshade.scene.poses import read_transforms
from glshade.testing import image_uint8
from glshade.tools import batch
from glshade.tools.batch.scenes import MESH_CONTROLS
from glshade.tools.cli import main

SPHERE = "builtin:sphere:segments=24,rings=8"


def _cli(out, *extra):
    return main(
        ["batch", SPHERE, "-o", str(out), "--size", "40x30", "--workers", "1", "-q", *extra]
    )


def test_views_write_transforms_json_and_poses_re_render_bit_for_bit(glshade_gl, tmp_path):
    first, again, other = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    assert _cli(first, "--views", "4", "--samples", "0", "--format", "npy") == 0
    doc = json.loads((first / "transforms.json").read_text())
    assert (doc["w"], doc["h"], doc["cx"], doc["cy"]) == (40, 30, 20.0, 15.0)
    assert doc["fl_y"] == pytest.approx(15.0 / np.tan(np.radians(20.0)))
    assert [f["file_path"] for f in doc["frames"]] == [
        f"sphere_segments24_rings8_v{k:03d}.npy" for k in range(4)
    ]
    poses = read_transforms(first / "transforms.json")
    mesh = glshade.builtin("sphere", segments=24, rings=8)
    for frame, pose in zip(doc["frames"], poses, strict=True):
        # the matrix is the camera's, and the image is what the API renders from it (with
        # the controls a batch gives a mesh input)
        np.testing.assert_allclose(
            frame["transform_matrix"], cam_mod.camera_to_world(pose.camera), atol=0
        )
        scene = glshade.Scene(
            (glshade.SceneMesh(mesh),),
            lights=pose.lights,
            camera=pose.camera,
            render=glshade.RenderSettings(size=(40, 30), samples=0, controls=MESH_CONTROLS),
        )
        np.testing.assert_array_equal(
            np.load(first / frame["file_path"]), glshade_gl.render(scene).color
        )
    # the eyes are spread: no two views share a position
    eyes = np.array([p.camera.eye for p in poses])
    assert len(np.unique(eyes.round(9), axis=0)) == 4

    assert _cli(again, "--poses", str(first / "transforms.json"), "--format", "npy") == 0
    for frame in doc["frames"]:
        a = np.load(first / frame["file_path"])
        b = np.load(again / frame["file_path"])
        assert a.tobytes() == b.tobytes()
    assert (again / "transforms.json").read_text() == (first / "transforms.json").read_text()

    # the same views with another method: a shader comparison on the same poses
    assert _cli(other, "--poses", str(first / "transforms.json"), "--methods", "phong") == 0
    redo = read_transforms(other / "transforms.json")
    assert [p.camera for p in redo] == [p.camera for p in poses]
    assert [p.file_path for p in redo] == [
        f"sphere_segments24_rings8_phong_v{k:03d}.png" for k in range(4)
    ]


def test_a_foreign_poses_file_uses_the_input_lights(glshade_gl, tmp_path):
    cam = Camera(eye=(0.5, 1.0, 3.5), fov=35.0)
    fl = 15.0 / np.tan(np.radians(35.0 / 2))
    doc = {
        "fl_x": fl,
        "fl_y": fl,
        "cx": 20.0,
        "cy": 15.0,
        "w": 40,
        "h": 30,
        "frames": [
            {"file_path": "x.png", "transform_matrix": cam_mod.camera_to_world(cam).tolist()}
        ],
    }
    (tmp_path / "t.json").write_text(json.dumps(doc))
    out = tmp_path / "o"
    assert _cli(out, "--poses", str(tmp_path / "t.json"), "--samples", "0", "--format", "npy") == 0
    (pose,) = read_transforms(tmp_path / "t.json")
    scene = glshade.Scene(
        (glshade.SceneMesh(glshade.builtin("sphere", segments=24, rings=8)),),
        lights=(Light(),),
        camera=pose.camera,
        render=glshade.RenderSettings(size=(40, 30), samples=0, controls=MESH_CONTROLS),
    )
    got = np.load(out / "sphere_segments24_rings8_v000.npy")
    np.testing.assert_array_equal(got, glshade_gl.render(scene).color)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{oops", "not valid JSON"),
        ('{"frames": [{"file_path": "a.png"}], "w": 4, "h": 4, "fl_y": 3}', "transform_matrix"),
        ('{"frames": []}', "non-empty 'frames'"),
    ],
)
def test_a_bad_poses_file_is_one_error_and_nothing_written(tmp_path, capsys, content, message):
    (tmp_path / "t.json").write_text(content)
    out = tmp_path / "never"
    assert _cli(out, "--poses", str(tmp_path / "t.json")) == 2
    err = capsys.readouterr().err
    assert err.startswith("glshade: error: --poses") and message in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_views_zero_on_the_command_line(tmp_path, capsys):
    assert _cli(tmp_path / "never", "--views", "0") == 2
    assert "--views 0 must be" in capsys.readouterr().err
    assert not (tmp_path / "never").exists()


def test_background_writes_report_a_failed_write_and_keep_order(glshade_gl, tmp_path):
    """Files are written on a thread while the next view renders; a write that fails
    (here: the output's folder is a file) is that job's error, the others are ok."""
    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path / "ok", views=4, size=(16, 16))
    blocker = tmp_path / "blocked"
    blocker.write_text("a file, not a folder")
    jobs[2] = batch.Job(jobs[2].source, str(blocker / "x.png"), size=(16, 16))
    recs = batch.Worker(renderer=glshade_gl).run_many(jobs)
    assert [r["output"] for r in recs] == [j.output for j in jobs]
    assert [r["status"] for r in recs] == ["ok", "ok", "error", "ok"]
    assert "cannot" in recs[2]["error"]
    for r in recs:
        if r["status"] == "ok":
            assert os.path.getsize(r["output"]) > 0


def test_png_compression_level(glshade_gl, tmp_path):
    from PIL import Image

    sizes = {}
    for level, flag in ((0, "--png-compression"), (9, "--png-level")):  # the same option
        out = tmp_path / str(level)
        assert _cli(out, "--views", "1", flag, str(level)) == 0
        path = out / "sphere_segments24_rings8_v000.png"
        sizes[level] = path.stat().st_size
        sizes[f"px{level}"] = np.asarray(Image.open(path))
    assert sizes[0] > 2 * sizes[9]  # stored vs deflated
    np.testing.assert_array_equal(sizes["px0"], sizes["px9"])


def test_png_compression_out_of_range(tmp_path, capsys):
    assert _cli(tmp_path / "never", "--png-compression", "10") == 2
    assert "PNG compression 10 must be a whole number from 0" in capsys.readouterr().err
    assert not (tmp_path / "never").exists()


def test_views_of_one_input_are_prepared_once(glshade_gl, tmp_path, monkeypatch):
    """The view loop moves the camera (and the lights that follow it) of one prepared
    scene; each image still equals a fresh render (checked bit for bit above)."""
    calls = []
    real = type(glshade_gl).prepare

    def counting(self, scene, **kw):
        calls.append(scene)
        return real(self, scene, **kw)

    monkeypatch.setattr(type(glshade_gl), "prepare", counting)
    jobs = batch.plan(
        batch.expand_inputs([SPHERE, "builtin:torus"]),
        tmp_path,
        views=3,
        size=(16, 16),
        methods=["walia-singh", "phong"],
    )
    w = batch.Worker(renderer=glshade_gl)
    try:
        recs = w.run_many(jobs)
    finally:
        w.release()
    assert all(r["status"] == "ok" for r in recs) and len(recs) == 12
    assert len(calls) == 4  # one per (input, method)
    monkeypatch.undo()
    for j in (jobs[1], jobs[2], jobs[10]):
        scene = batch.build_scene(j)
        fresh = glshade_gl.render(scene).color
        np.testing.assert_array_equal(image_uint8(j.output), to_uint8(fresh))
