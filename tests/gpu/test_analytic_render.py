"""The GPU against analytic expectations, never against the oracle: the ``reference``
shader's exact normals of the wave and torus against their closed forms at each pixel's
surface point, and the lighting model evaluated by hand (``by_hand``, SPEC §2-§3) on scenes
whose every pixel is known. ``tests/unit/test_analytic.py`` holds the oracle to the same
values."""

from __future__ import annotations

import by_hand as bh
import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin

ATOL = 1e-4  # float32 shading; each mutation these tests catch moves pixels by >= 0.01


def _check(renderer, case, atol=ATOL):
    found, expected, pixels = case[:3]
    got = renderer.render(found)
    assert pixels.sum() > 300
    assert got.mask[pixels].all()
    err = np.abs(got.color[..., :3] - expected)[pixels]
    assert err.max() <= atol, f"max |gpu - by hand| = {err.max():.3g}"


# --- the reference method's exact normals (the bench's ground truth) -----------------------

SIZE = (64, 64)


def _top_view(item: SceneMesh, eye_axis: str, extent: float):
    """Orthographic, looking down -z (the wave) or -y (the torus) from 5 units away."""
    if eye_axis == "z":
        cam = Camera("orthographic", eye=(0, 0, 5), target=(0, 0, 0), height=extent)
    else:
        cam = Camera("orthographic", eye=(0, 5, 0), target=(0, 0, 0), up=(0, 0, -1), height=extent)
    scene = Scene(
        (item,), (Light(),), cam, RenderSettings(method="reference", size=SIZE, samples=0)
    )
    return scene, cam


def test_the_reference_shader_gives_the_wave_its_closed_form_normal(glshade_gl):
    """From above, a pixel centre's (x, y) is the surface point's, and the wave's normal
    depends on x, y alone: n = (-a k cos(kx) sin(ky), -a k sin(kx) cos(ky), 1) / |.|."""
    a, k = 0.25, 3.0
    mesh = builtin("wave", amplitude=a, frequency=k, resolution=12)
    scene, _ = _top_view(SceneMesh(mesh), "z", extent=2.0)
    res = glshade_gl.render(scene, outputs="normal")
    x, y = np.moveaxis(bh.pixel_xy(SIZE, 2.0), -1, 0)
    n = bh.unit(
        np.stack(
            [
                -a * k * np.cos(k * x) * np.sin(k * y),
                -a * k * np.sin(k * x) * np.cos(k * y),
                np.ones_like(x),
            ],
            axis=-1,
        )
    )
    on = res.mask
    assert on.sum() > 0.9 * on.size
    got = res.output("normal")[..., :3]
    assert np.abs(got - n)[on].max() < 1e-5


def test_the_reference_shader_gives_the_torus_its_closed_form_normal(glshade_gl):
    """From above (+y), a pixel centre gives x, z and the depth gives y; the angles
    u = atan2(z, x), v = atan2(y, sqrt(x² + z²) - R) give n = (cos v cos u, sin v,
    cos v sin u)."""
    R = 1.0
    mesh = builtin("torus", major=R, minor=0.35, segments=24, rings=12)
    scene, cam = _top_view(SceneMesh(mesh), "y", extent=2.8)
    res = glshade_gl.render(scene, outputs="normal,depth")
    # with up = -z, image right is +x and image up is -z
    px, py = np.moveaxis(bh.pixel_xy(SIZE, 2.8), -1, 0)
    x, z = px, -py
    depth = res.output("depth")
    on = res.mask
    assert on.sum() > 0.3 * on.size
    y = cam.eye[1] - depth  # depth: distance along the optical axis (-y)
    u = np.arctan2(z, x)
    v = np.arctan2(y, np.hypot(x, z) - R)
    n = np.stack([np.cos(v) * np.cos(u), np.sin(v), np.cos(v) * np.sin(u)], axis=-1)
    got = res.output("normal")[..., :3]
    assert np.abs(got - n)[on].max() < 1e-4


# --- the lighting model by hand ------------------------------------------------------------


def test_flat_is_lit_once_at_the_centroid(glshade_gl):
    _check(glshade_gl, bh.flat_under_a_point_light())


@pytest.mark.parametrize("method", bh.METHODS)
def test_half_intensity_scales_the_diffuse_term_by_half(glshade_gl, method):
    _check(glshade_gl, bh.half_intensity(method))


GATED = [pytest.param(m, {}, id=m) for m in bh.METHODS if m != "walia-singh"] + [
    pytest.param(
        "walia-singh",
        {"controls": c, "diffuse_culling": cull},
        id=f"walia-singh-{c}-{'culled' if cull else 'unculled'}",
    )
    for c in ("cpu", "gpu")
    for cull in (False, True)
]


@pytest.mark.parametrize(("method", "render"), GATED)
def test_no_highlight_where_the_diffuse_term_is_zero(glshade_gl, method, render):
    _check(glshade_gl, bh.unlit_but_facing_the_half_vector(method, **render))


@pytest.mark.parametrize("controls", ["cpu", "gpu"])
def test_walia_singh_clamps_after_interpolating_straddling_samples(glshade_gl, controls):
    _check(glshade_gl, bh.straddling_specular_samples(controls=controls))


@pytest.mark.parametrize("method", bh.METHODS)
def test_full_highlight_where_the_normal_is_the_half_vector(glshade_gl, method):
    _check(glshade_gl, bh.facing_the_half_vector(method))


@pytest.mark.parametrize("method", ["reference", "phong", "walia-singh"])
def test_the_highlight_peaks_where_the_normal_is_the_half_vector(glshade_gl, method):
    found, peak = bh.sphere_highlight(method)
    bh.assert_peak_at(glshade_gl.render(found).color[..., 0], peak)


def test_point_light_falls_off_by_the_cosine_at_each_pixel(glshade_gl):
    """Phong on a plane under a point light: each pixel is the model at its own point
    (x, y, 0), L = normalize(P - p), no specular."""
    tri = bh.plane_triangle()
    light = Light("point", position=(0.4, -0.3, 1.1), intensity=0.8)
    mat = Material(color=(0.7, 0.6, 0.5), ambient=0.05, diffuse=0.9, specular=0.0)
    xy = bh.pixel_xy()
    p = np.concatenate([xy, np.zeros(xy.shape[:2] + (1,))], axis=-1)
    expected = bh.model(np.array([0.0, 0.0, 1.0]), p, [light], mat)
    b = bh.barycentrics(tri)
    _check(glshade_gl, (bh.scene(tri, [light], mat, "phong"), expected, bh.inside(b)))
