"""batch as a dataset generator that vision pipelines can trust: one lighting for every
view, the depth encoding chosen before the first view, a folder whose inputs are never
overwritten and whose transforms.json always matches its manifest."""

from __future__ import annotations

import json

import numpy as np
import pytest

from glshade.scene.model import Light
from glshade.scene.poses import read_transforms
from glshade.tools import batch

SPHERE = "builtin:sphere:segments=24,rings=8"


def _run(out, renderer, **kw):
    kw.setdefault("size", (40, 30))
    kw.setdefault("samples", 0)
    jobs = batch.plan(batch.expand_inputs([kw.pop("spec", SPHERE)]), out, **kw)
    return jobs, batch.run_jobs(jobs, workers=1, progress=False, renderer=renderer)


@pytest.mark.parametrize("kind", [{"views": 5}, {"turntable": 4}])
def test_lights_are_identical_across_frames_by_default(glshade_gl, tmp_path, kind):
    lights = ("directional:-1,-0.5,-1+point:2,3,1:0.5",)
    jobs, s = _run(tmp_path, glshade_gl, light_sets=lights, **kind)
    assert s.failed == 0
    want = batch.parse_light_set(lights[0])
    seen = [batch.build_scene(j).lights for j in jobs]
    assert all(li == want for li in seen)
    # transforms.json records them once, at the top, in world coordinates
    doc = json.loads((tmp_path / "transforms.json").read_text())
    assert [Light(**{k: tuple(v) if isinstance(v, list) else v for k, v in rec.items()})
            for rec in doc["glshade"]["lights"]] == list(want)  # fmt: skip
    assert all("lights" not in f["glshade"] for f in doc["frames"])
    assert all(p.lights == want for p in read_transforms(tmp_path / "transforms.json"))
    # the cameras did move
    assert len({f["transform_matrix"][0][3] for f in doc["frames"]}) == len(jobs)


def test_light_frame_camera_stays_an_option(tmp_path):
    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=3, light_frame="camera")
    dirs = [batch.build_scene(j).lights[0].direction for j in jobs]
    assert not np.allclose(dirs[0], dirs[1])


# --- the depth encoding, settled before the first view ------------------------------------


def _far_scene(folder, distance=70.0):
    """A scene file with the unit sphere ``distance`` in front of its camera."""
    path = folder / "far.toml"
    path.write_text(
        f"""
[render]
size = [32, 24]
samples = 0
[camera]
eye = [0, 0, {distance}]
fov = 3
[[meshes]]
builtin = "sphere"
"""
    )
    return str(path)


def test_a_depth_png_that_cannot_hold_the_range_is_refused_before_any_view(glshade_gl, tmp_path):
    spec = _far_scene(tmp_path)
    out = tmp_path / "out"
    jobs = batch.plan(batch.expand_inputs([spec]), out, views=6, outputs="color,depth")
    from glshade.errors import SceneError

    # the far side of the bounding sphere: 70 + 1 (z-depth) -> 71 000 > 65 535 at 1000
    with pytest.raises(SceneError, match=r"--depth-scale 1000: .* reach 71\b.*--depth-scale 500"):
        batch.run_jobs(jobs, workers=1, progress=False, renderer=glshade_gl)
    assert not out.exists() or not any(out.iterdir())  # nothing rendered, nothing written
    jobs = batch.plan(
        batch.expand_inputs([spec]), out, views=6, outputs="color,depth", depth_scale=500
    )
    s = batch.run_jobs(jobs, workers=1, progress=False, renderer=glshade_gl)
    assert (s.ok, s.failed) == (6, 0)


def test_depth_scale_auto_fits_and_is_written_as_nerfstudios_factor(glshade_gl, tmp_path):
    from PIL import Image

    spec = _far_scene(tmp_path)
    out = tmp_path / "auto"
    jobs = batch.plan(
        batch.expand_inputs([spec]), out, views=3, outputs="color,depth", depth_scale="auto"
    )
    s = batch.run_jobs(jobs, workers=1, progress=False, renderer=glshade_gl)
    assert (s.ok, s.failed) == (3, 0)
    doc = json.loads((out / "transforms.json").read_text())
    factor = doc["depth_unit_scale_factor"]
    assert factor == pytest.approx(1 / 500)  # 65535 / 71 = 923: the round scale below is 500
    frame = doc["frames"][0]
    png = np.asarray(Image.open(out / frame["depth_file_path"])).astype(np.float64)
    hit = png > 0
    # z-depth of the sphere seen from 70 away: between 69 and 70 on the surface
    assert hit.sum() > 20
    assert np.all(png[hit] * factor > 68.9) and np.all(png[hit] * factor < 70.0)


# --- a dataset folder that stays true ------------------------------------------------------


def _foreign_poses(folder):
    from glshade.scene import camera as cam_mod
    from glshade.scene.model import Camera

    folder.mkdir(parents=True, exist_ok=True)
    cams = [Camera(eye=(3.0 * np.sin(a), 0.5, 3.0 * np.cos(a)), fov=40.0) for a in (0.0, 1.0)]
    doc = {
        "camera_model": "OPENCV",
        "aabb_scale": 16,
        "k1": 0.01,
        "fl_x": 41.2,
        "fl_y": 41.2,
        "cx": 20.0,
        "cy": 15.0,
        "w": 40,
        "h": 30,
        "frames": [
            {
                "file_path": f"images/frame_{k:05d}.jpg",
                "colmap_im_id": k + 1,
                "transform_matrix": cam_mod.camera_to_world(c).tolist(),
            }
            for k, c in enumerate(cams)
        ],
    }
    path = folder / "transforms.json"
    path.write_text(json.dumps(doc, indent=1))
    return path, doc


def test_a_poses_file_in_the_output_folder_is_never_overwritten(glshade_gl, tmp_path):
    from glshade.errors import SceneError

    path, doc = _foreign_poses(tmp_path / "ds")
    before = path.read_text()
    with pytest.raises(SceneError, match="would write into -o"):
        batch.plan(batch.expand_inputs([SPHERE]), tmp_path / "ds", poses=path)
    assert path.read_text() == before
    # into another folder: glshade's file carries the input's other keys
    _, s = _run(tmp_path / "out", glshade_gl, poses=path, size=None)
    assert s.ok == 2
    written = json.loads((tmp_path / "out" / "transforms.json").read_text())
    assert (written["camera_model"], written["aabb_scale"]) == ("OPENCV", 16)
    assert "k1" not in written  # glshade renders no lens distortion
    assert [f["colmap_im_id"] for f in written["frames"]] == [1, 2]
    assert path.read_text() == before


def test_an_edited_transform_matrix_wins_over_the_glshade_block(glshade_gl, tmp_path):
    from glshade.scene import camera as cam_mod

    _run(tmp_path / "a", glshade_gl, views=2)
    path = tmp_path / "a" / "transforms.json"
    doc = json.loads(path.read_text())
    m = np.array(doc["frames"][1]["transform_matrix"])
    m[:3, 3] *= 1.5  # the camera moved back along its ray
    doc["frames"][1]["transform_matrix"] = m.tolist()
    path.write_text(json.dumps(doc))
    poses = read_transforms(path)
    np.testing.assert_allclose(cam_mod.camera_to_world(poses[1].camera), m, atol=1e-12)
    # the untouched frame keeps its exact camera, bit for bit
    assert poses[0].camera.eye == tuple(doc["frames"][0]["glshade"]["camera"]["eye"])


def test_resume_rebuilds_transforms_from_the_manifest_with_every_frame(glshade_gl, tmp_path):
    jobs, _ = _run(tmp_path, glshade_gl, views=5)
    manifest = tmp_path / "manifest.jsonl"
    lines = manifest.read_text().splitlines()
    manifest.write_text("\n".join(lines[:2]) + "\n")  # a stop lost the last 3 records
    (tmp_path / "transforms.json").unlink()
    jobs, s = _run(tmp_path, glshade_gl, views=5)
    assert (s.skipped, s.ok) == (5, 0)
    recs = [json.loads(x) for x in manifest.read_text().splitlines()]
    assert all("frame" in r for r in recs if r["status"] == "ok")
    doc = json.loads((tmp_path / "transforms.json").read_text())
    assert [f["file_path"] for f in doc["frames"]] == [
        f"sphere_segments24_rings8_v{k:03d}.png" for k in range(5)
    ]


def test_outputs_without_colour_are_first_class(glshade_gl, tmp_path):
    jobs, s = _run(tmp_path, glshade_gl, views=3, outputs="depth:npy,mask")
    assert (s.ok, s.failed) == (3, 0)
    doc = json.loads((tmp_path / "transforms.json").read_text())
    for f in doc["frames"]:
        assert "file_path" not in f  # no colour image: no path to a missing one
        assert (tmp_path / f["depth_file_path"]).is_file()
        assert (tmp_path / f["mask_path"]).is_file()
    # a second run finds them all done
    _, again = _run(tmp_path, glshade_gl, views=3, outputs="depth:npy,mask")
    assert (again.skipped, again.ok) == (3, 0)


def test_resume_into_another_jobs_outputs_is_refused_or_starts_fresh(glshade_gl, tmp_path):
    from glshade.errors import GlshadeError

    _run(tmp_path, glshade_gl, turntable=4)
    with pytest.raises(GlshadeError, match=r"4 of the outputs .*params.views = 4 there, 8 in"):
        _run(tmp_path, glshade_gl, turntable=8)
    # --no-resume: the new sweep alone, no camera of the old one kept
    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, turntable=8, size=(40, 30))
    s = batch.run_jobs(jobs, workers=1, progress=False, renderer=glshade_gl, resume=False)
    assert s.ok == 8
    poses = read_transforms(tmp_path / "transforms.json")
    want = [batch.build_scene(j).camera for j in jobs]
    assert [p.camera for p in poses] == want


def test_resume_refusal_names_the_size(glshade_gl, tmp_path):
    from glshade.errors import GlshadeError

    _run(tmp_path, glshade_gl, views=2)
    with pytest.raises(GlshadeError, match=r"params.size = \[40, 30\] there, \[20, 20\]"):
        _run(tmp_path, glshade_gl, views=2, size=(20, 20))
    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=2, size=(20, 20), samples=0)
    s = batch.run_jobs(jobs, workers=1, progress=False, renderer=glshade_gl, resume=False)
    assert s.ok == 2
    doc = json.loads((tmp_path / "transforms.json").read_text())
    assert doc["w"] == 20 and len(doc["frames"]) == 2


def test_a_nan_size_in_a_poses_file_is_a_clean_error(tmp_path):
    from glshade.scene.poses import PosesError

    path, doc = _foreign_poses(tmp_path)
    path.write_text(path.read_text().replace('"w": 40', '"w": NaN'))
    with pytest.raises(PosesError, match=r"frames\[0\].w = nan must be a whole number"):
        read_transforms(path)


def test_a_band_at_the_pole_is_refused_at_planning(tmp_path):
    from glshade.errors import SceneError

    with pytest.raises(SceneError, match="every view at the pole"):
        batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=4, band=(90.0, 90.0))
    # a band of some width at the pole is fine
    assert len(batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=4, band=(80, 90))) == 4


def test_chunk_size_below_one_is_refused(tmp_path):
    from glshade.errors import SceneError

    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=2)
    with pytest.raises(SceneError, match="--chunk-size -1"):
        batch.run_jobs(jobs, workers=1, progress=False, chunk_size=-1)


def test_dry_run_lists_every_file(tmp_path, capsys):
    from glshade.tools.cli import main

    argv = ["batch", SPHERE, "-o", str(tmp_path), "--views", "2", "--dry-run"]
    assert main([*argv, "--outputs", "color,depth,mask"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = sorted(line.split("\t")[2].rsplit("/", 1)[1] for line in lines)
    stem = "sphere_segments24_rings8_v00"
    assert names == sorted(
        f"{stem}{k}{suffix}.png" for k in range(2) for suffix in ("", "_depth", "_mask")
    )


def test_the_worker_count_follows_the_jobs_size(glshade_gl, tmp_path):
    from glshade.tools.batch.runner import JOBS_PER_WORKER, default_workers

    assert default_workers(100, 2) == 1  # a pool's start costs more than 100 views take
    assert default_workers(2 * JOBS_PER_WORKER, 2) == 2
    assert default_workers(100 * JOBS_PER_WORKER, 16) == 16
    assert default_workers(3 * JOBS_PER_WORKER - 1, 16) == 2
    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=3, size=(16, 16))
    s = batch.run_jobs(jobs, progress=False, renderer=glshade_gl)  # workers not given
    assert s.ok == 3 and s.workers == "1 (in process)"


def test_a_view_recorded_as_an_error_but_written_is_ok_with_its_frame_on_resume(
    glshade_gl, tmp_path
):
    """A chunk reported failed (its worker lost) whose images were written after all: the
    next run records them ok, with their frames, and transforms.json lists them."""
    jobs, _ = _run(tmp_path, glshade_gl, views=3)
    manifest = tmp_path / "manifest.jsonl"
    recs = [json.loads(x) for x in manifest.read_text().splitlines()]
    recs[1] = {**recs[1], "status": "error", "error": "the worker process died", "job": None}
    recs[1].pop("frame")
    manifest.write_text("".join(json.dumps(r) + "\n" for r in recs))
    jobs, s = _run(tmp_path, glshade_gl, views=3)
    assert s.skipped == 3
    last = [json.loads(x) for x in manifest.read_text().splitlines()][-1]
    assert last["output"] == jobs[1].output and last["status"] == "ok" and "frame" in last
    doc = json.loads((tmp_path / "transforms.json").read_text())
    assert len(doc["frames"]) == 3


def test_views_written_before_a_ctrl_c_keep_their_frames(glshade_gl, tmp_path):
    """Ctrl-C lands after a chunk's files are written but before all its records are: the
    settled ok lines carry their frames, and the resumed run's transforms.json has every
    view (it lost the last few for good)."""
    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=6, size=(24, 24))

    def stop(rec):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        batch.run_jobs(
            jobs, workers=1, progress=False, renderer=glshade_gl, chunk_size=3, on_record=stop
        )
    recs = [json.loads(x) for x in (tmp_path / "manifest.jsonl").read_text().splitlines()]
    assert len(recs) == 3 and all(r["status"] == "ok" and "frame" in r for r in recs)
    s = batch.run_jobs(jobs, workers=1, progress=False, renderer=glshade_gl)
    assert (s.skipped, s.ok) == (3, 3)
    doc = json.loads((tmp_path / "transforms.json").read_text())
    assert len(doc["frames"]) == 6
