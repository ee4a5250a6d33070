"""``render --eye --target --up --fov --ortho``: each option replaces one camera field."""

from __future__ import annotations

import argparse

import pytest

from glshade import RenderSettings, Scene, SceneMesh, builtin
from glshade.errors import SceneError
from glshade.scene import camera as camera_mod
from glshade.tools.camera_options import add_camera_arguments, apply_camera_options


def _args(*argv):
    p = argparse.ArgumentParser()
    add_camera_arguments(p)
    return p.parse_args(list(argv))


SCENE = Scene((SceneMesh(builtin("sphere")),), render=RenderSettings(size=(40, 20), samples=0))


def test_no_option_keeps_the_scene():
    assert apply_camera_options(_args(), SCENE) is SCENE


def test_eye_alone_keeps_the_auto_framed_target_and_fov():
    auto = camera_mod.auto_camera(SCENE.bounds, 2.0, points=SCENE.points)
    cam = apply_camera_options(_args("--eye", "0,3,3"), SCENE).camera
    assert cam.eye == (0.0, 3.0, 3.0) and cam.target == auto.target and cam.fov == auto.fov


def test_ortho_and_fov_switch_the_projection():
    base = SCENE.with_render()
    ortho = apply_camera_options(_args("--ortho", "3.5", "--up", "0,0,1", "--eye", "0,4,0"), base)
    assert ortho.camera.projection == "orthographic" and ortho.camera.height == 3.5
    assert ortho.camera.up == (0.0, 0.0, 1.0)
    persp = apply_camera_options(_args("--fov", "25"), Scene(SCENE.meshes, camera=ortho.camera))
    assert persp.camera.projection == "perspective" and persp.camera.fov == 25.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--fov", "30", "--ortho", "2"], "exclude each other"),
        (["--eye", "0,0,0", "--target", "0,0,0"], "equals camera.target"),
        (["--fov", "180"], "camera.fov"),
        (["--eye", "0,5,0", "--up", "0,1,0", "--target", "0,0,0"], "parallel"),
    ],
)
def test_bad_camera_options_are_one_error(argv, message):
    with pytest.raises(SceneError, match=message):
        apply_camera_options(_args(*argv), SCENE)


def test_a_malformed_vector_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        _args("--eye", "1,2")
    assert exc.value.code == 2
    assert "three numbers" in capsys.readouterr().err
