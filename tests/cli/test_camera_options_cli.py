"""``render --eye --target --up --fov --ortho``: each option replaces one camera field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from glshade import Camera, RenderSettings, Scene, SceneMesh, builtin
from glshade.tools.cli import main

SCENE = Scene((SceneMesh(builtin("sphere")),), render=RenderSettings(size=(40, 20), samples=0))


def test_render_with_camera_options_equals_the_api(glshade_gl, tmp_path):
    out = tmp_path / "a.npy"
    argv = ["render", "--builtin", "sphere", "--size", "40x20", "--samples", "0"]
    assert (
        main([*argv, "--eye", "1,2,4", "--target", "0,0.2,0", "--fov", "30", "-o", str(out)]) == 0
    )
    cam = Camera(eye=(1.0, 2.0, 4.0), target=(0.0, 0.2, 0.0), fov=30.0)
    expect = glshade_gl.render(Scene(SCENE.meshes, camera=cam, render=SCENE.render)).color
    np.testing.assert_array_equal(np.load(out), expect)


def test_ortho_height_sets_the_image_scale(glshade_gl, tmp_path):
    """A unit sphere under an orthographic camera of height 4 at 64 px covers a disc of
    radius 16 px (less the polygon's inset: 17 segments x 5 rings is coarse, so use a fine
    sphere)."""
    out = tmp_path / "o.npy"
    assert (
        main(
            [
                "render",
                "--builtin",
                "sphere",
                "--param",
                "segments=256",
                "--param",
                "rings=128",
                "--size",
                "64x64",
                "--samples",
                "0",
                "--ortho",
                "4",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    covered = int((np.load(out)[..., 3] > 0).sum())
    assert covered == pytest.approx(math.pi * 16**2, rel=0.02)


def test_render_refuses_fov_with_ortho(capsys, tmp_path):
    code = main(
        [
            "render",
            "--builtin",
            "sphere",
            "--fov",
            "30",
            "--ortho",
            "2",
            "-o",
            str(tmp_path / "x.png"),
        ]
    )
    assert code == 2
    assert capsys.readouterr().err.startswith("glshade: error: --fov (perspective)")
    assert not (tmp_path / "x.png").exists()
