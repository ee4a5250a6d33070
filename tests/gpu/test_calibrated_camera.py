"""Cameras from a calibration (SPEC §8): ``fx, fy, cx, cy`` in pixels of the render size
with pixel centres at half integers, the OpenCV conversion with its half-pixel shift, and
transforms.json files with non-square pixels and an off-centre principal point."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

import glshade
from glshade import Camera, Light, Mesh, RenderSettings, Scene, SceneMesh, builtin
from glshade.errors import SceneError
from glshade.scene import camera as cam_mod
from glshade.scene.loader import parse_scene
from glshade.scene.poses import from_opencv, read_transforms, to_opencv
from glshade.tools import batch

SIZE = (128, 96)
K_CAM = dict(fx=260.0, fy=190.0, cx=80.5, cy=40.25)  # fx != fy, principal point off centre


def _small_sphere(centre, radius=0.06):
    s = builtin("icosphere", level=3)
    return Mesh(s.vertices * radius + np.asarray(centre), s.faces, name="dot")


def _opencv_projection(K, R, t, point):
    """OpenCV's pinhole projection of a world point: (u, v) with integer pixel centres."""
    x = K @ (R @ point + t)
    return x[:2] / x[2]


@pytest.mark.parametrize("centre", [(0.3, -0.2, 0.1), (-0.5, 0.35, -0.4), (0.0, 0.0, 0.0)])
def test_a_small_sphere_lands_where_K_projects_it(glshade_gl, centre):
    camera = Camera(eye=(0.2, 0.3, 3.0), target=(0.0, 0.0, 0.0), **K_CAM)
    scene = Scene(
        (SceneMesh(_small_sphere(centre)),),
        (Light(),),
        camera=camera,
        render=RenderSettings(method="phong", size=SIZE, samples=0),
    )
    mask = glshade_gl.render(scene, outputs="mask").outputs["mask"]
    rows, cols = np.nonzero(mask)
    assert 20 < len(rows) < 2000
    # pixel (row i, column j) has its centre at (j + 0.5, i + 0.5) (SPEC §8)
    seen = np.array([cols.mean() + 0.5, rows.mean() + 0.5])
    # the numpy projection: OpenGL eye coordinates, then u = fx x / -z + cx, v = fy -y / -z + cy
    view = cam_mod.resolve(camera, scene.bounds, SIZE).view
    x, y, z = (view @ np.append(centre, 1.0))[:3]
    want = np.array([K_CAM["fx"] * x / -z + K_CAM["cx"], K_CAM["fy"] * -y / -z + K_CAM["cy"]])
    assert np.abs(seen - want).max() < 0.5, (seen, want)
    # the same through OpenCV's convention: K's principal point half a pixel up-left
    K, R, t = to_opencv(camera, SIZE)
    np.testing.assert_allclose(_opencv_projection(K, R, t, np.asarray(centre)) + 0.5, want)


def test_a_centred_calibration_renders_as_the_fov_camera(glshade_gl):
    w, h = SIZE
    fov = 38.0
    f = (h / 2) / np.tan(np.radians(fov) / 2)
    base = Camera(eye=(0.4, 0.6, 3.5), fov=fov)
    calib = Camera(eye=(0.4, 0.6, 3.5), fx=f, fy=f, cx=w / 2, cy=h / 2)
    np.testing.assert_allclose(
        cam_mod.resolve(calib, np.array([[-1.0] * 3, [1.0] * 3]), SIZE).projection,
        cam_mod.resolve(base, np.array([[-1.0] * 3, [1.0] * 3]), SIZE).projection,
        rtol=1e-12,
        atol=1e-12,
    )
    mesh = builtin("sphere", segments=24, rings=12)
    scenes = [
        Scene((SceneMesh(mesh),), camera=c, render=RenderSettings(size=SIZE, samples=0))
        for c in (base, calib)
    ]
    a, b = (glshade_gl.render(s).color for s in scenes)
    assert np.count_nonzero(a[..., 3]) > 1000
    np.testing.assert_allclose(a, b, atol=2e-5)


def test_opencv_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R = q * np.sign(np.linalg.det(q))
        t = rng.normal(size=3) * 2
        K = np.array([[300.0 + 100 * rng.random(), 0, 60.3], [0, 250.0, 44.7], [0, 0, 1]])
        cam = from_opencv(K, R, t, SIZE)
        assert (cam.cx, cam.cy) == (K[0, 2] + 0.5, K[1, 2] + 0.5)  # the half-pixel shift
        K2, R2, t2 = to_opencv(cam, SIZE)
        np.testing.assert_allclose(K2, K, atol=1e-12)
        np.testing.assert_allclose(R2, R, atol=1e-12)
        np.testing.assert_allclose(t2, t, atol=1e-9)
        # and the renderer's own projection of a world point agrees with OpenCV's + 0.5
        point = rng.normal(size=3) * 0.3
        frame = cam_mod.resolve(cam, np.array([[-1.0] * 3, [1.0] * 3]) * 30, SIZE)
        uvw = cam_mod.project(frame, point, SIZE)
        if uvw[2] > 0:
            np.testing.assert_allclose(uvw[:2], _opencv_projection(K, R, t, point) + 0.5)


def test_opencv_refusals():
    R, t = np.eye(3), np.zeros(3)
    with pytest.raises(SceneError, match="no skew"):
        from_opencv([[100, 1, 10], [0, 100, 10], [0, 0, 1]], R, t, SIZE)
    with pytest.raises(SceneError, match="not a rotation"):
        from_opencv(np.diag([100.0, 100, 1]), 2 * R, t, SIZE)
    with pytest.raises(SceneError, match="orthographic"):
        to_opencv(Camera("orthographic"), SIZE)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"fx": 100.0}, "needs all of fx, fy, cx, cy"),
        ({"fov": 30.0, **K_CAM}, "exclude each other"),
        ({"projection": "orthographic", **K_CAM}, "perspective camera"),
        ({**K_CAM, "fy": 0.0}, "camera.fy = 0.0 must be > 0"),
        ({**K_CAM, "cx": float("nan")}, "camera.cx = nan must be finite"),
    ],
)
def test_calibration_refusals(kwargs, message):
    with pytest.raises(SceneError, match=message):
        Camera(**kwargs)


def test_camera_table_reads_a_calibration():
    text = """
[render]
size = [128, 96]
[camera]
eye = [0, 0, 3]
fx = 260
fy = 190.0
cx = 80.5
cy = 40.25
[[meshes]]
builtin = "sphere"
"""
    cam = parse_scene(tomllib.loads(text), source="k.toml").camera
    assert (cam.fx, cam.fy, cam.cx, cam.cy, cam.fov) == (260.0, 190.0, 80.5, 40.25, None)
    with pytest.raises(SceneError, match=r"k.toml: \[camera\] fov = 30"):
        parse_scene(tomllib.loads(text.replace("fx = 260", "fx = 260\nfov = 30")), source="k.toml")


def _foreign_calibrated_file(path):
    """A transforms.json as COLMAP's converters write it: fl_x != fl_y, cx, cy off centre,
    one shared intrinsics block, no glshade block."""
    cams = [Camera(eye=(2.5 * np.sin(a), 0.8, 2.5 * np.cos(a)), **K_CAM) for a in (0.0, 1.3)]
    doc = {
        "camera_model": "OPENCV",
        "fl_x": K_CAM["fx"],
        "fl_y": K_CAM["fy"],
        "cx": K_CAM["cx"],
        "cy": K_CAM["cy"],
        "w": SIZE[0],
        "h": SIZE[1],
        "frames": [
            {
                "file_path": f"images/{k}.png",
                "transform_matrix": cam_mod.camera_to_world(c).tolist(),
            }
            for k, c in enumerate(cams)
        ],
    }
    path.write_text(json.dumps(doc))
    return cams


def test_transforms_with_a_calibration_re_render_from_their_own_output(glshade_gl, tmp_path):
    src = tmp_path / "colmap.json"
    cams = _foreign_calibrated_file(src)
    poses = read_transforms(src)
    for pose, cam in zip(poses, cams, strict=True):
        got = pose.camera
        assert (got.fx, got.fy, got.cx, got.cy) == tuple(K_CAM.values())
        np.testing.assert_allclose(
            cam_mod.camera_to_world(got), cam_mod.camera_to_world(cam), atol=1e-12
        )
    first, again = tmp_path / "a", tmp_path / "b"
    spec = "builtin:sphere:segments=24,rings=8"
    for out, poses_file in ((first, src), (again, first / "transforms.json")):
        jobs = batch.plan(batch.expand_inputs([spec]), out, poses=poses_file, samples=0, fmt="npy")
        s = batch.run_jobs(jobs, workers=1, progress=False, renderer=glshade_gl)
        assert (s.ok, s.failed) == (2, 0)
    doc = json.loads((first / "transforms.json").read_text())
    # written exactly: the intrinsics as given, shared at the top level
    assert [doc[k] for k in ("fl_x", "fl_y", "cx", "cy", "w", "h")] == [
        *K_CAM.values(),
        *SIZE,
    ]
    redo = json.loads((again / "transforms.json").read_text())
    assert [redo[k] for k in ("fl_x", "fl_y", "cx", "cy")] == list(K_CAM.values())
    for frame in doc["frames"]:
        a = np.load(first / frame["file_path"])
        b = np.load(again / frame["file_path"])
        assert np.count_nonzero(a[..., 3]) > 500
        assert a.tobytes() == b.tobytes()
    # and the images are those of the calibrated camera rendered directly
    mesh = glshade.builtin("sphere", segments=24, rings=8)
    for frame, cam in zip(doc["frames"], cams, strict=True):
        scene = Scene((SceneMesh(mesh),), camera=cam, render=RenderSettings(size=SIZE, samples=0))
        direct = glshade_gl.render(scene).color
        np.testing.assert_allclose(np.load(first / frame["file_path"]), direct, atol=1e-5)


def test_intrinsics_on_the_command_line(tmp_path):
    from helpers import cli

    out = tmp_path / "k.npz"
    p = cli(
        "render", "--builtin", "sphere", "-o", out, "--size", "128x96", "--samples", "0",
        "--intrinsics", "100,80,70.5,52.25", "--outputs", "mask",
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    mask = np.load(out)["mask"]
    rows, cols = np.nonzero(mask)
    # the auto camera's eye on +z looks at the sphere's centre: it lands on (cx, cy)
    np.testing.assert_allclose([cols.mean() + 0.5, rows.mean() + 0.5], [70.5, 52.25], atol=0.5)
    bad = cli("render", "--builtin", "sphere", "-o", out, "--fov", "30", "--intrinsics", "1,1,1,1")
    assert bad.returncode == 2 and "exclude each other" in bad.stderr
    jobs = batch.plan(
        batch.expand_inputs(["builtin:sphere"]), tmp_path, views=2, intrinsics=(260, 190, 80.5, 40)
    )
    cam = batch.build_scene(jobs[1]).camera
    assert (cam.fx, cam.fy, cam.cx, cam.cy, cam.fov) == (260.0, 190.0, 80.5, 40.0, None)
