"""Numeric edges of the scene and the Python API: float32 range, scale, clip planes,
huge and tiny vectors, bad types at the public calls.

Each test here was written against the defect it names and failed before the fix.
"""

from __future__ import annotations

import numpy as np
import pytest

from glshade import (
    Camera,
    GlshadeError,
    Light,
    Material,
    Mesh,
    RenderSettings,
    Scene,
    SceneError,
    SceneMesh,
    builtin,
)

METHODS = ("flat", "gouraud", "phong", "lee-jen", "walia-singh")


def _sphere_scene(scale: float = 1.0, method: str = "phong", **camera) -> Scene:
    """The paper's sphere, a specular material, a point and a directional light and a
    perspective camera, all scaled by ``scale`` about the origin."""
    s = builtin("sphere")
    mesh = Mesh(s.vertices * scale, s.faces, name="sphere")
    cam = {"eye": (0.4 * scale, 0.3 * scale, 4.0 * scale), **camera}
    lights = (
        Light("point", position=(2.0 * scale, 2.0 * scale, 3.0 * scale)),
        Light("directional", direction=(-1.0, -0.5, -1.0), intensity=0.5),
    )
    return Scene(
        (SceneMesh(mesh, material=Material(shininess=20.0)),),
        lights=lights,
        camera=Camera(**cam),
        render=RenderSettings(method=method, size=(48, 48), samples=0),
    )


def test_bright_scene_within_float32_renders_finite(glshade_gl):
    """The largest accepted radiance renders finite pixels (1e38 per light, kd 1)."""
    scene = Scene(
        (SceneMesh(builtin("sphere"), material=Material(specular=0.0, diffuse=1.0)),),
        lights=(Light(intensity=1e38),),
        render=RenderSettings(size=(16, 16), samples=0, method="phong"),
    )
    res = glshade_gl.render(scene)
    assert np.isfinite(res.color).all()
    assert res.color[..., :3].max() > 1e37


# --- 2. scale: every epsilon relative ------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("scale", [1e-13, 1e13])
def test_scaled_perspective_scene_shades_the_same(glshade_gl, method, scale):
    """Mesh, camera and point light scaled together by 1e±13 give the scale-1 image
    (1e-4): before, POINT_EPS was absolute (1e-12·max(1, |p|)), so at 1e-13 every
    keypoint was 'at' the light and the eye (walia-singh went dark)."""
    unit_img = glshade_gl.render(_sphere_scene(1.0, method))
    scaled = glshade_gl.render(_sphere_scene(scale, method))
    assert np.array_equal(unit_img.mask, scaled.mask)
    assert unit_img.mask.mean() > 0.2
    assert np.abs(scaled.color - unit_img.color).max() <= 1e-4


# --- 3. a tiny near plane --------------------------------------------------------------------


@pytest.mark.parametrize("method", ["phong", "walia-singh"])
def test_tiny_near_plane_renders_the_scene(glshade_gl, method):
    """near = 1e-7 with the automatic far left the 24-bit depth buffer no resolution at
    distance 4 (window depth 1 - 2.5e-8 rounds to 1): a blank image. The plane clips
    nothing in front of the scene, so it moves up to it: the same pixels as auto planes."""
    auto = glshade_gl.render(_sphere_scene(1.0, method))
    tiny = glshade_gl.render(_sphere_scene(1.0, method, near=1e-7))
    assert tiny.mask.mean() > 0.2
    assert np.array_equal(tiny.mask, auto.mask)
    assert np.abs(tiny.color - auto.color).max() <= 1e-6
    np.testing.assert_allclose(
        tiny.linear_depth()[auto.mask], auto.linear_depth()[auto.mask], rtol=1e-4
    )


def test_eye_at_1e200_renders_what_it_sees(glshade_gl):
    """The eye at 1e200 was 'up parallel to the view' (|f × u| overflowed). It is a valid
    camera: from there the unit sphere is far below a pixel, and the image is the empty
    background (the shader's frame grows with a perspective eye's distance, so no matrix
    overflows). Only a view that float32 cannot hold — the same eye with fov 1e-197°,
    whose projection scales by 1e199 — is refused, naming what overflows."""
    cam = Camera(eye=(1e200, 0.0, 0.0))
    assert cam.forward.tolist() == [-1.0, 0.0, 0.0]
    settings = RenderSettings(size=(16, 16), samples=0)
    res = glshade_gl.render(Scene((SceneMesh(builtin("sphere")),), camera=cam, render=settings))
    assert np.isfinite(res.color).all() and not res.mask.any()
    narrow = Camera(eye=(1e200, 0.0, 0.0), fov=1e-197)
    with pytest.raises(GlshadeError, match="u_mvp .* beyond the float32 range"):
        glshade_gl.render(Scene((SceneMesh(builtin("sphere")),), camera=narrow, render=settings))


def test_a_mesh_below_float64_resolution_at_its_position_frames(glshade_gl):
    """A 1e-73 triangle at z = 0.5: the automatic camera put its eye on its target
    (0.5 + 3e-73 == 0.5) and the scene was refused; the eye now steps out to a distance
    the coordinate holds, and the (sub-pixel) triangle renders as the empty background."""
    m = Mesh([[0, 0, 0.5], [1e-73, 0, 0.5], [0, 1e-73, 0.5]], [[0, 1, 2]])
    res = glshade_gl.render(Scene((SceneMesh(m),), render=RenderSettings(size=(8, 8), samples=0)))
    assert np.isfinite(res.color).all() and not res.mask.any()


def test_orthographic_eye_at_1e200_sees_the_scene(glshade_gl):
    def scene(x):
        cam = Camera("orthographic", eye=(x, 0.0, 0.0))
        return Scene(
            (SceneMesh(builtin("sphere")),),
            camera=cam,
            render=RenderSettings(size=(24, 24), samples=0),
        )

    near, far = glshade_gl.render(scene(5.0)), glshade_gl.render(scene(1e200))
    assert near.mask.mean() > 0.3
    assert np.array_equal(near.mask, far.mask)
    assert np.abs(near.color - far.color).max() <= 1e-5


# --- 2b. far beyond unit scale: the setup and the GPU work in the rescaled frame ---------


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("scale", [1e-150, 1e-30, 1e30, 1e150])
def test_far_scaled_scene_shades_the_same(glshade_gl, method, scale):
    """At 1e±30 the float32 shader under- or overflows (|v|² beyond float32) and at 1e±150
    the float64 setup does (cross products of edges): the recentred positions are also
    divided by the scene's radius before both, with the camera and lights moved into the
    same frame, so the image is the scale-1 one."""
    unit_img = glshade_gl.render(_sphere_scene(1.0, method))
    scaled = glshade_gl.render(_sphere_scene(scale, method))
    assert np.array_equal(unit_img.mask, scaled.mask)
    assert np.abs(scaled.color - unit_img.color).max() <= 1e-4
    # window depth is scale free; distances only where float32 (the result's) holds them
    assert np.abs(scaled.depth - unit_img.depth).max() <= 1e-6
    if 1e-30 <= scale <= 1e30:
        got = scaled.linear_depth()[scaled.mask] / np.float32(scale)
        np.testing.assert_allclose(got, unit_img.linear_depth()[unit_img.mask], rtol=1e-4)


@pytest.mark.parametrize("method", ["phong", "walia-singh"])
def test_a_far_point_light_shades_like_a_directional_one(glshade_gl, method):
    """A point light 1e39 scene radii away (finite in float64) lights like a directional
    light from its direction; its float32 position was inf, the image wrong."""
    sphere = builtin("sphere")
    settings = RenderSettings(method=method, size=(32, 32), samples=0)

    def render(light):
        return glshade_gl.render(Scene((SceneMesh(sphere),), lights=(light,), render=settings))

    far = render(Light("point", position=(1e39, 1e39, 2e39)))
    sun = render(Light("directional", direction=(-1.0, -1.0, -2.0)))
    assert np.isfinite(far.color).all()
    assert np.abs(far.color - sun.color).max() <= 1e-5


def test_the_renderer_checks_its_arguments_at_the_call(glshade_gl):
    """A path, a dict, a string of lights or None where a Scene, Prepared, Light list or
    Camera belongs: SceneErrors at the call (they were AttributeErrors deep inside)."""
    import glshade

    scene = _sphere_scene(1.0, "walia-singh")
    for call, fragment in (
        (lambda: glshade_gl.render("scene.toml"), "scene must be a glshade.Scene"),
        (lambda: glshade.render({"meshes": []}), "scene must be a glshade.Scene"),
        (lambda: glshade_gl.draw(scene), "prepared must be what Renderer.prepare returned"),
        (lambda: glshade_gl.read(None), "prepared must be what Renderer.prepare returned"),
    ):
        with pytest.raises(SceneError, match=fragment):
            call()
    with glshade_gl.prepare(scene) as prepared:
        with pytest.raises(SceneError, match="lights must be a list of glshade.Light, not str"):
            glshade_gl.relight(prepared, "point:1,2,3")
        with pytest.raises(SceneError, match="lights must be a list of glshade.Light, not dict"):
            glshade_gl.relight(prepared, [{"type": "point"}])
        with pytest.raises(SceneError, match="camera must be a glshade.Camera or None"):
            glshade_gl.set_camera(prepared, (0, 0, 4))
        glshade_gl.relight(prepared, list(scene.lights))  # a list is fine
        glshade_gl.draw(prepared)
        assert glshade_gl.read(prepared).mask.any()
