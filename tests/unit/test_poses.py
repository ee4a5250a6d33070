"""Camera poses: camera-to-world matrices, views over a sphere, transforms.json in and out
(no GL: the matrices are checked against the renderer's own projection)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from glshade.errors import SceneError
from glshade.scene import camera as cam_mod
from glshade.scene.model import Camera, Light
from glshade.scene.poses import (
    PosesError,
    frame_record,
    intrinsics,
    read_transforms,
    write_transforms,
)

BOUNDS = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
CAMERAS = [
    Camera(eye=(0.0, 0.0, 4.0)),
    Camera(eye=(3.0, 2.0, -1.5), target=(0.2, -0.1, 0.3), up=(0.0, 1.0, 0.2), fov=55.0),
    Camera("orthographic", eye=(-2.0, 5.0, 1.0), target=(0.0, 0.0, 0.0), up=(0, 0, 1), height=3.0),
]


@pytest.mark.parametrize("camera", CAMERAS)
def test_camera_to_world_inverts_the_view_matrix(camera):
    frame = cam_mod.resolve(camera, BOUNDS, (64, 48))
    c2w = cam_mod.camera_to_world(camera)
    np.testing.assert_allclose(c2w @ frame.view, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(c2w[:3, 3], camera.eye)
    forward = np.subtract(camera.target, camera.eye)
    np.testing.assert_allclose(-c2w[:3, 2], forward / np.linalg.norm(forward), atol=1e-15)


def test_camera_to_world_of_the_default_camera_is_a_translation():
    expect = np.eye(4)
    expect[2, 3] = 4.0
    np.testing.assert_array_equal(cam_mod.camera_to_world(Camera()), expect)


@pytest.mark.parametrize("size", [(64, 64), (80, 40), (30, 90)])
@pytest.mark.parametrize("camera", CAMERAS)
def test_intrinsics_project_like_the_renderer(camera, size):
    """A pinhole (or orthographic) projection with fl_x, fl_y, cx, cy and the inverse of
    transform_matrix lands points on the same pixels as the renderer's matrices."""
    frame = cam_mod.resolve(camera, BOUNDS, size)
    k = intrinsics(camera, size)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-0.8, 0.8, (50, 3))
    window = cam_mod.project(frame, pts, size)
    p = np.c_[pts, np.ones(len(pts))] @ np.linalg.inv(cam_mod.camera_to_world(camera)).T
    if camera.orthographic:
        u, v = k["cx"] + k["fl_x"] * p[:, 0], k["cy"] - k["fl_y"] * p[:, 1]
    else:
        u = k["cx"] + k["fl_x"] * p[:, 0] / -p[:, 2]
        v = k["cy"] - k["fl_y"] * p[:, 1] / -p[:, 2]
    np.testing.assert_allclose(u, window[:, 0], atol=1e-9)
    np.testing.assert_allclose(v, window[:, 1], atol=1e-9)
    if not camera.orthographic:
        assert k["camera_angle_x"] == pytest.approx(
            2 * math.atan(math.tan(math.radians(camera.fov) / 2) * size[0] / size[1])
        )


@pytest.mark.parametrize("camera", CAMERAS[:2])
def test_camera_from_matrix_gives_back_the_view(camera):
    c2w = cam_mod.camera_to_world(camera)
    again = cam_mod.camera_from_matrix(c2w, fov=camera.fov, distance=2.5)
    a = cam_mod.resolve(camera, BOUNDS, (32, 32)).view
    b = cam_mod.resolve(again, BOUNDS, (32, 32)).view
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_camera_from_matrix_refuses_a_bad_matrix():
    with pytest.raises(SceneError, match="4x4"):
        cam_mod.camera_from_matrix(np.eye(3))
    with pytest.raises(SceneError, match="back"):
        cam_mod.camera_from_matrix(np.diag([1.0, 1.0, 0.0, 1.0]))


def _angles(eyes, target, up):
    d = eyes - target
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d, np.degrees(np.arcsin(np.clip(d @ up, -1, 1)))


@pytest.mark.parametrize("n", [1, 7, 200])
def test_sphere_views_cover_the_sphere_evenly(n):
    base = CAMERAS[1]
    views = cam_mod.sphere_views(base, n)
    assert len(views) == n
    eyes = np.array([v.eye for v in views])
    target = np.array(base.target)
    dist = np.linalg.norm(np.subtract(base.eye, base.target))
    np.testing.assert_allclose(np.linalg.norm(eyes - target, axis=1), dist, rtol=1e-12)
    assert all(v.target == base.target and v.up == base.up for v in views)
    if n == 200:
        d, _ = _angles(eyes, target, np.array(base.up) / np.linalg.norm(base.up))
        # equal area: the centroid of the directions is near 0 and no two views crowd
        assert np.linalg.norm(d.mean(axis=0)) < 0.01
        cos = d @ d.T
        np.fill_diagonal(cos, -1.0)
        nearest = np.degrees(np.arccos(cos.max(axis=1)))
        spacing = np.degrees(math.sqrt(4 * math.pi / n))
        assert nearest.min() > 0.5 * spacing and nearest.max() < 1.5 * spacing


def test_sphere_views_in_a_band_stay_in_it_and_start_at_the_camera_azimuth():
    base = Camera(eye=(0.0, 0.0, 3.0))
    views = cam_mod.sphere_views(base, 64, elevation=(10.0, 40.0))
    eyes = np.array([v.eye for v in views])
    _, el = _angles(eyes, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    assert el.min() > 10.0 and el.max() < 40.0
    # equal areas: sin(elevation) is uniform over the band
    s = np.sort(np.sin(np.radians(el)))
    np.testing.assert_allclose(np.diff(s), np.diff(s)[0], rtol=1e-9)
    assert eyes[0][0] == pytest.approx(0.0, abs=1e-12) and eyes[0][2] > 0  # azimuth 0


@pytest.mark.parametrize("n", [0, -3, 2.5, True])
def test_sphere_views_refuse_a_bad_count(n):
    with pytest.raises(SceneError, match="--views"):
        cam_mod.sphere_views(Camera(), n)


def test_sphere_views_refuse_a_bad_band():
    with pytest.raises(SceneError, match="band"):
        cam_mod.sphere_views(Camera(), 4, elevation=(30.0, 10.0))


def test_rotation_between_turns_one_camera_into_the_other():
    a, b = CAMERAS[0], CAMERAS[1]
    r = cam_mod.rotation_between(a, b)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(
        r @ cam_mod.camera_to_world(a)[:3, :3], cam_mod.camera_to_world(b)[:3, :3], atol=1e-12
    )


# --- transforms.json ---------------------------------------------------------------------


LIGHTS = (Light(direction=(-1.0, -0.5, -0.25), intensity=0.7), Light("point", position=(1, 2, 3)))


def test_transforms_round_trip_exactly(tmp_path):
    frames = [
        frame_record(c, (40, 30), f"v{i:03d}.png", lights=LIGHTS, paths={"depth": f"v{i}.npy"})
        for i, c in enumerate(CAMERAS)
    ]
    path = write_transforms(tmp_path / "transforms.json", frames)
    data = json.loads(path.read_text())
    # shared intrinsics at the top level, the focal lengths (fovs differ) in the frames
    assert data["w"] == 40 and data["h"] == 30 and data["cx"] == 20.0 and "fl_y" not in data
    assert "w" not in data["frames"][0] and data["frames"][0]["fl_y"] == pytest.approx(
        15 / math.tan(math.radians(20))
    )
    assert data["frames"][0]["depth_file_path"] == "v0.npy"
    np.testing.assert_array_equal(
        data["frames"][1]["transform_matrix"], cam_mod.camera_to_world(CAMERAS[1])
    )
    poses = read_transforms(path)
    assert [p.camera for p in poses] == CAMERAS
    assert all(p.lights == LIGHTS and p.size == (40, 30) for p in poses)
    assert [p.file_path for p in poses] == ["v000.png", "v001.png", "v002.png"]


def test_differing_intrinsics_stay_in_each_frame(tmp_path):
    frames = [
        frame_record(CAMERAS[0], (40, 30), "a.png"),
        frame_record(CAMERAS[1], (40, 30), "b.png"),
    ]
    data = json.loads(write_transforms(tmp_path / "t.json", frames).read_text())
    assert "fl_y" not in data and data["frames"][1]["fl_y"] == pytest.approx(
        15 / math.tan(math.radians(55 / 2))
    )


def test_a_foreign_transforms_file_gives_the_same_view(tmp_path):
    """Only the standard fields (as nerfstudio writes them): the camera comes from
    transform_matrix and fl_y."""
    cam = CAMERAS[1]
    k = intrinsics(cam, (64, 48))
    doc = {
        **{key: k[key] for key in ("fl_x", "fl_y", "cx", "cy", "w", "h")},
        "camera_model": "OPENCV",
        "frames": [
            {"file_path": "images/a.png", "transform_matrix": cam_mod.camera_to_world(cam).tolist()}
        ],
    }
    (tmp_path / "t.json").write_text(json.dumps(doc))
    (pose,) = read_transforms(tmp_path / "t.json")
    assert pose.lights is None and pose.size == (64, 48)
    assert pose.camera.fov == pytest.approx(cam.fov, rel=1e-12)
    a = cam_mod.resolve(cam, BOUNDS, (64, 48))
    b = cam_mod.resolve(pose.camera, BOUNDS, (64, 48))
    np.testing.assert_allclose(b.view_projection, a.view_projection, atol=1e-12)


def test_camera_angle_x_alone_is_enough(tmp_path):
    doc = {
        "camera_angle_x": 2 * math.atan(math.tan(math.radians(20)) * 2.0),
        "w": 80,
        "h": 40,
        "frames": [{"file_path": "a", "transform_matrix": np.eye(4).tolist()}],
    }
    (tmp_path / "t.json").write_text(json.dumps(doc))
    assert read_transforms(tmp_path / "t.json")[0].camera.fov == pytest.approx(40.0)


def _doc(**top):
    base = {"fl_x": 50.0, "fl_y": 50.0, "cx": 32.0, "cy": 32.0, "w": 64, "h": 64}
    base.update(top)
    base.setdefault("frames", [{"file_path": "a.png", "transform_matrix": np.eye(4).tolist()}])
    return {k: v for k, v in base.items() if v is not None}


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ("{not json", "not valid JSON"),
        ("[1, 2]", "top level"),
        (_doc(frames=[]), "non-empty 'frames'"),
        (_doc(frames=None), "non-empty 'frames'"),
        (_doc(frames=[{"file_path": "a.png"}]), r"frames\[0\] lacks 'transform_matrix'"),
        (_doc(w=None), "lacks 'w'"),
        (_doc(h=0), "h = 0"),
        (_doc(fl_x=None, fl_y=None), "focal length"),
        (_doc(fl_x=-60.0), "fl_x = -60.0 must be a positive number"),
        (_doc(cx="left"), "cx = 'left' must be a number"),
        (_doc(frames=[{"transform_matrix": np.full((4, 4), np.nan).tolist()}]), "finite"),
        (_doc(frames=[{"transform_matrix": [[1, 0], [0, 1]]}]), "4x4"),
        (_doc(fl_y="wide"), "fl_y = 'wide' must be a number"),
    ],
)
def test_bad_poses_files_are_one_clear_error(tmp_path, doc, message):
    path = tmp_path / "transforms.json"
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    with pytest.raises(PosesError, match=message):
        read_transforms(path)


def test_a_missing_poses_file(tmp_path):
    with pytest.raises(PosesError, match="no such file"):
        read_transforms(tmp_path / "nope.json")
