"""Data outputs as vision pipelines read them: z-depth and ray distance, the method's
smooth unit normal (walia-singh's and gouraud's from the vertex normals they are built
on), every data output at the pixel centre under MSAA."""

from __future__ import annotations

import numpy as np
import pytest

from glshade import Camera, Light, Mesh, RenderSettings, Scene, SceneMesh, builtin

SIZE = (96, 72)


def _wall(camera, samples):
    quad = Mesh(
        np.array([[-3.0, -3.0, 0.0], [3.0, -3.0, 0.0], [3.0, 3.0, 0.0], [-3.0, 3.0, 0.0]]),
        np.array([[0, 1, 2], [0, 2, 3]]),
        name="wall",
    )
    return Scene(
        (SceneMesh(quad),),
        (Light(direction=(0.0, 0.0, -1.0)),),
        camera=camera,
        render=RenderSettings(method="phong", size=SIZE, samples=samples),
    )


@pytest.mark.parametrize("samples", [0, 4])
def test_z_depth_is_constant_on_a_wall_facing_the_camera(glshade_gl, samples):
    cam = Camera(eye=(0.3, -0.2, 2.5), target=(0.3, -0.2, 0.0), fov=70.0)
    res = glshade_gl.render(_wall(cam, samples), outputs="depth,distance,mask")
    depth, dist, mask = (res.outputs[k] for k in ("depth", "distance", "mask"))
    assert mask.all()  # the wall fills the image
    np.testing.assert_allclose(depth, 2.5, rtol=2e-6)
    # the ray length grows off axis: sqrt(z^2 + x^2 + y^2) at each pixel centre
    w, h = SIZE
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    f = (h / 2) / np.tan(np.radians(35.0))
    want = 2.5 * np.sqrt(1 + ((xs - w / 2) / f) ** 2 + ((ys - h / 2) / f) ** 2)
    np.testing.assert_allclose(dist, want, rtol=2e-6)
    assert dist.max() / depth.max() > 1.3


def _sphere(method, samples):
    return Scene(
        (SceneMesh(builtin("sphere", segments=96, rings=48)),),
        (Light(direction=(-1.0, -0.5, -1.0)),),
        camera=Camera(eye=(0.6, 0.5, 3.4), fov=45.0),
        render=RenderSettings(method=method, size=SIZE, samples=samples),
    )


def test_walia_singh_normal_is_smooth_unit_and_phongs_at_msaa_4(glshade_gl):
    ws = glshade_gl.render(_sphere("walia-singh", 4), outputs="normal,mask")
    ph = glshade_gl.render(_sphere("phong", 4), outputs="normal,mask")
    m = ws.outputs["mask"]
    np.testing.assert_array_equal(m, ph.outputs["mask"])
    assert m.sum() > 2000
    a, b = ws.outputs["normal"][m], ph.outputs["normal"][m]
    np.testing.assert_allclose(np.linalg.norm(a, axis=-1), 1.0, atol=1e-5)  # edges too
    angle = np.degrees(np.arccos(np.clip(np.einsum("nc,nc->n", a, b), -1.0, 1.0)))
    assert angle.max() < 1.0
    # and smooth, not the face normals (what the output was): those are farther off
    res = glshade_gl.render(_sphere("flat", 4), outputs="normal,mask")
    flat = res.outputs["normal"][m]
    face_off = np.degrees(np.arccos(np.clip(np.einsum("nc,nc->n", flat, b), -1.0, 1.0)))
    assert np.percentile(face_off, 90) > 2 * np.percentile(angle, 90)


@pytest.mark.parametrize("method", ["walia-singh", "gouraud"])
def test_the_vertex_normals_are_compiled_in_only_for_the_normal_output(glshade_gl, method):
    plain = glshade_gl.render(_sphere(method, 0), outputs="depth")
    with_normal = glshade_gl.render(_sphere(method, 0), outputs="depth,normal")
    (d0,), (d1,) = plain.info["draws"], with_normal.info["draws"]
    assert "OUT_VERTEX_NORMAL" not in d0["defines"] and "OUT_VERTEX_NORMAL" in d1["defines"]
    if method == "walia-singh":  # it uploads no vertex normals of its own
        assert "VERTEX_NORMAL" not in d0["defines"] and "VERTEX_NORMAL" in d1["defines"]
    # the colour is the same program's either way
    assert plain.color.tobytes() == with_normal.color.tobytes()
