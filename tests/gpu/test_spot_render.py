"""Spot lights on the GPU: every method against the numpy oracle at pixel centres, the cone
of a spot light straight down at a plane against KHR_lights_punctual's formula by hand,
walia-singh's GPU-formed controls, a spot light on a vertex, the distance falloff, and a
relight to and between spot lights."""

from __future__ import annotations

import by_hand as bh
import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin, cpu
from glshade.errors import SceneError
from glshade.methods import all_methods

SPOT = Light(
    "spot",
    position=(0.6, 0.9, 2.2),
    direction=(-0.25, -0.4, -1.0),
    inner_angle=8.0,
    outer_angle=22.0,
    color=(0.9, 0.8, 0.7),
    intensity=1.2,
)
MIXED = (Light(direction=(-1, -0.8, -2), intensity=0.4), Light("point", position=(2, 2, 3)), SPOT)
ORTHO = Camera("orthographic", eye=(0.4, 0.3, 4.0), target=(0, 0, 0), height=2.4)
PERSP = Camera("perspective", eye=(0.4, 0.3, 4.0), target=(0, 0, 0), fov=38)
#: bishop-weimer refuses spot lights (test_bishop_weimer_refuses_a_spot_light)
ORACLE_METHODS = [
    m.name for m in all_methods() if m.evaluate is not None and m.name != "bishop-weimer"
]


def _scene(method, lights=(SPOT,), camera=ORTHO, mesh=None, **render):
    mat = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.7, specular=0.5, shininess=16)
    mesh = builtin("icosphere", level=1) if mesh is None else mesh  # as tests/gpu/test_render.py
    settings = RenderSettings(method=method, size=(64, 64), samples=0, **render)
    return Scene((SceneMesh(mesh, material=mat),), tuple(lights), camera, settings)


def _error(gpu, oracle) -> float:
    ok = ~oracle.ambiguous
    assert np.array_equal(gpu.mask[ok], oracle.covered[ok]), "coverage differs"
    both = gpu.mask & oracle.covered & ok
    assert both.sum() > 100
    return float(np.abs(gpu.color[..., :3] - oracle.color[..., :3])[both].max())


@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
@pytest.mark.parametrize("method", ORACLE_METHODS)
def test_every_method_under_a_spot_light_equals_numpy(glshade_gl, method, camera):
    scene = _scene(method, MIXED, camera)
    oracle = cpu.render(scene)
    # the cone cuts through the sphere: some covered pixels lit by it, some outside it
    alone = cpu.render(_scene(method, (SPOT,), camera)).color[..., :3]
    dark = oracle.covered & (alone.max(axis=-1) <= 0.1 * 0.8 + 1e-12)  # ambient only
    assert dark.sum() > 200 and (oracle.covered & ~dark).sum() > 200
    assert _error(glshade_gl.render(scene), oracle) < 1e-4


@pytest.mark.parametrize("method", ["phong", "lee-jen", "walia-singh", "gouraud"])
def test_a_spot_light_lights_exactly_its_cone(glshade_gl, method):
    """A spot light straight down at a plane: every pixel farther than outer_angle from the
    axis is ambient alone, every nearer one is lit, and the falloff is KHR's formula by
    hand (walia-singh: B_d of the keypoint cosines times the cone at the pixel)."""
    scene, expected, angle, inside, ambient = bh.spot_plane(method)
    got = glshade_gl.render(scene).color[..., :3]
    band = np.abs(angle - bh.SPOT_OUTER) < 0.05  # float32 at the very edge
    dark = inside & (angle > bh.SPOT_OUTER) & ~band
    lit = inside & (angle < bh.SPOT_OUTER) & ~band
    falloff = lit & (angle > bh.SPOT_INNER)
    assert dark.sum() > 100 and falloff.sum() > 100
    if method == "gouraud":  # lit at the three corners, all outside the cone: ambient
        np.testing.assert_allclose(got[inside], np.broadcast_to(ambient, got[inside].shape))
        return
    # no light at all beyond the cone: the ambient term alone (float32 Cm ka)
    np.testing.assert_allclose(got[dark], np.broadcast_to(ambient, got[dark].shape), atol=1e-7)
    assert (got[lit] - ambient > 1e-6).all()
    np.testing.assert_allclose(got[inside], expected[inside], atol=1e-4)


@pytest.mark.parametrize("per_pixel", [False, True])
def test_walia_singh_gpu_controls_take_a_spot_light(glshade_gl, per_pixel):
    scene = _scene("walia-singh", MIXED, PERSP, controls="gpu")
    res = glshade_gl.render(scene, variant_overrides={"per_pixel": per_pixel})
    defines = res.info["draws"][0]["defines"]
    assert defines["N_SPOT"] == 1 and defines.get("GPU_CONTROLS")
    assert bool(defines.get("SRC_PER_PIXEL")) == per_pixel
    assert _error(res, cpu.render(scene)) < 1e-4


@pytest.mark.parametrize("method", ["phong", "walia-singh", "flat"])
def test_a_spot_light_on_a_vertex_shades_finite(glshade_gl, method):
    """A spot light at the wave's centre vertex, shining along the wave's normal there:
    position - p = 0 at that vertex (L = 0, cd = 0: no light there), never NaN."""
    wave = builtin("wave", resolution=8)
    at = tuple(wave.vertices[4 * 9 + 4].tolist())  # (0, 0, 0)
    light = Light("spot", position=at, direction=(0.0, 0.0, 1.0), outer_angle=80.0)
    cam = Camera("perspective", eye=(0.3, 0.2, 4.0), target=(0, 0, 0), fov=45)
    scene = _scene(method, (light,), cam, mesh=wave)
    res = glshade_gl.render(scene)
    assert np.isfinite(res.color).all()
    assert _error(res, cpu.render(scene)) < 1e-4


@pytest.mark.parametrize("method", ["phong", "walia-singh"])
def test_the_distance_falloff_equals_numpy_and_the_inverse_square_by_hand(glshade_gl, method):
    light = bh.down_spot(intensity=2.0, attenuation="inverse-square", range=3.0)
    scene, _, angle, inside, ambient = bh.spot_plane(method, light)
    base, *_ = bh.spot_plane(method, bh.down_spot(intensity=2.0))
    got = glshade_gl.render(scene).color[..., :3]
    plain = glshade_gl.render(base).color[..., :3]
    assert _error(glshade_gl.render(scene), cpu.render(scene)) < 1e-4
    # on the plane d = H / cos(angle): the lit part scales by window(d) / d^2
    d = bh.SPOT_HEIGHT / np.cos(np.radians(angle))
    ratio = np.clip(1 - (d / 3.0) ** 4, 0, 1) / d**2
    lit = inside & (angle < bh.SPOT_OUTER - 1.0)
    np.testing.assert_allclose(
        (got - ambient)[lit], ((plain - ambient) * ratio[..., None])[lit], atol=1e-5
    )


@pytest.mark.parametrize("method", ["walia-singh", "phong"])
def test_relight_to_and_between_spot_lights_equals_a_fresh_render(glshade_gl, method):
    scene = _scene(method, MIXED)
    narrower = Light(
        "spot",
        position=(-0.5, 0.4, 2.0),
        direction=(0.2, -0.2, -1.0),
        inner_angle=2.0,
        outer_angle=12.0,
        attenuation="inverse-square",
    )
    moved = (MIXED[0], MIXED[1], narrower)
    with glshade_gl.prepare(scene) as p:
        glshade_gl.relight(p, moved)
        glshade_gl.draw(p)
        relit = glshade_gl.read(p).color
    fresh = glshade_gl.render(Scene(scene.meshes, moved, scene.camera, scene.render)).color
    assert np.array_equal(relit, fresh)
    assert not np.array_equal(relit, glshade_gl.render(scene).color)


def test_bishop_weimer_refuses_a_spot_light(glshade_gl):
    with pytest.raises(SceneError, match="bishop-weimer takes directional and point lights"):
        glshade_gl.render(_scene("bishop-weimer"))
