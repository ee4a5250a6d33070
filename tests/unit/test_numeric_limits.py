"""Numeric edges of the scene and the Python API: float32 range, scale, clip planes,
huge and tiny vectors, bad types at the public calls.

Each test here was written against the defect it names and failed before the fix.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from glshade import (
    Camera,
    GlshadeError,
    Light,
    Material,
    Mesh,
    MeshError,
    RenderSettings,
    Scene,
    SceneError,
    SceneMesh,
    builtin,
)
from glshade.numeric import FLOAT32_MAX, cross3, max_abs, scaled_norm, unit
from glshade.scene import camera as camera_mod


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


# --- 1. values finite in float64 but beyond float32 ----------------------------------------


@pytest.mark.parametrize(
    ("make", "key"),
    [
        (lambda: Light(intensity=1e39), "light.intensity = 1e+39"),
        (lambda: Light(color=(1.0, 1e39, 1.0)), "light.color[1] = 1e+39"),
        (lambda: Light(color=(1e20, 1, 1), intensity=1e20), "light.color × light.intensity"),
        (lambda: Material(color=(1e39, 0.0, 0.0)), "material.color[0] = 1e+39"),
        (lambda: Material(specular_color=(0, 0, 4e38)), "material.specular_color[2]"),
        (lambda: Material(ambient=1e39), "material.ambient = 1e+39"),
        (lambda: Material(diffuse=1e39), "material.diffuse = 1e+39"),
        (lambda: Material(specular=1e39), "material.specular = 1e+39"),
        (lambda: RenderSettings(background=(0, 0, 0, 1e39)), "render.background[3]"),
        (lambda: Light(intensity=10**400), "light.intensity = 1000"),  # beyond float64
    ],
)
def test_values_beyond_float32_are_refused_naming_the_key(make, key):
    with pytest.raises(SceneError) as info:
        make()
    assert key in str(info.value)


def test_a_brightest_pixel_beyond_float32_is_refused():
    """Each value fits float32, but Cm·ka + Σ Il·(kd·Cm + ks·Cs) does not (it would be
    inf on the GPU, and inf - inf = NaN in the blend)."""
    lights = (Light(intensity=3e38), Light(intensity=3e38))
    with pytest.raises(SceneError, match=r"meshes\[0\]: the brightest pixel .* = 6\.36e\+38"):
        Scene((SceneMesh(builtin("sphere")),), lights=lights)
    Scene((SceneMesh(builtin("sphere")),), lights=lights[:1])  # 3.18e38 fits


def test_point_eps_is_relative_to_the_scene():
    from glshade.geometry import controls

    for scale in (1e-13, 1.0, 1e13):
        light = Light("point", position=(0.0, 0.0, 3.0 * scale))
        pts = np.array([[0.0, 0.0, scale], [0.0, 0.0, 3.0 * scale]])
        L = controls.to_light(light, pts, np.zeros(3))
        np.testing.assert_array_equal(L, [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])


def test_tiny_near_plane_inside_the_scene_is_refused():
    """With the eye inside the scene the near plane does clip, and near/far = 1e-7 cannot
    be held: an error naming camera.near and the least near that can."""
    scene = _sphere_scene(1.0, eye=(0.0, 0.0, 0.2), near=1e-7)
    with pytest.raises(SceneError, match=r"camera.near = 1e-07 .* at least 1\.\d+e-05"):
        camera_mod.resolve(scene.camera, scene.bounds, (8, 8), scene.points)
    ok = _sphere_scene(1.0, eye=(0.0, 0.0, 0.2), near=1e-3)  # 1e-3 of far ≈ 1.2: fine
    frame = camera_mod.resolve(ok.camera, ok.bounds, (8, 8), ok.points)
    assert frame.near == 1e-3


# --- 4. huge and tiny vectors ----------------------------------------------------------------


@pytest.mark.parametrize("big", [1e200, 1e-200, 1e-310])
def test_huge_and_tiny_directions_have_a_direction(big):
    light = Light(direction=(big, big, 0.0))
    np.testing.assert_allclose(light.to_light, [-(0.5**0.5), -(0.5**0.5), 0.0], rtol=1e-15)
    cam = Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -big), up=(0.0, big, 0.0))
    np.testing.assert_allclose(cam.forward, [0.0, 0.0, -1.0])


def test_up_parallel_and_zero_up_still_refused():
    with pytest.raises(SceneError, match="parallel"):
        Camera(eye=(0, 0, 1e200), up=(0, 0, 1e-200))
    with pytest.raises(SceneError, match="camera.up = .* zero length"):
        Camera(up=(0, 0, 0))


def test_scaled_norm_and_unit():
    v = np.array([[3e200, 4e200, 0.0], [3e-300, 4e-300, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(scaled_norm(v), [5e200, 5e-300, 0.0], rtol=1e-15)
    np.testing.assert_allclose(unit(v), [[0.6, 0.8, 0], [0.6, 0.8, 0], [0, 0, 0]], rtol=1e-15)
    assert FLOAT32_MAX == float(np.finfo(np.float32).max)


@pytest.mark.parametrize("shape", [(7, 3), (4, 5, 2), (3, 1), (0, 3), (3,)])
def test_max_abs_is_numpys_reduction(shape):
    v = np.random.default_rng(3).normal(size=shape) * np.logspace(-300, 300, shape[-1])
    v.flat[::3] *= -1
    np.testing.assert_array_equal(max_abs(v), np.abs(v).max(axis=-1))
    assert max_abs(v).dtype == np.float64


@pytest.mark.parametrize("scale", [1e-200, 1.0, 1e200])
def test_the_farthest_point_by_blocks_is_the_whole_arrays(scale):
    from glshade.geometry import parallel
    from glshade.scene.camera import farthest

    n = 3 * parallel.BLOCK + 17  # several blocks and a short last one, on the threads
    points = np.random.default_rng(5).normal(size=(n, 3)) * scale
    points[n - 3] *= 9.0  # the farthest in the last block
    centre = np.array([0.5, -0.25, 2.0]) * scale
    assert farthest(points, centre) == float(scaled_norm(points - centre).max())
    assert np.isfinite(farthest(points, centre))


# --- 6. wrong types at the public calls ------------------------------------------------------

TRI = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]


@pytest.mark.parametrize(
    ("vertices", "faces", "fragment"),
    [
        ([["a", "b", "c"]] * 3, [[0, 1, 2]], "vertices must be numbers, got dtype <U1"),
        (np.array(TRI) * (1 + 1j), [[0, 1, 2]], "vertices must be real numbers, got complex"),
        ([[0, 0, 0], [1, 0], [0, 1, 0]], [[0, 1, 2]], "vertices must be an array of numbers"),
        ([[object()] * 3] * 3, [[0, 1, 2]], "vertices must be numbers, got Python objects"),
        (TRI, [["0", "1", "2"]], "faces must be numbers"),
        (TRI, [[True, False, True]], "faces must be numbers, got dtype bool"),
        (TRI, np.array([[0.0, 1.0, 1e30]]), "face 0 has index out of range ([0, 1, 1"),
        (TRI, np.array([[0, 1, 2**64 - 1]], dtype=np.uint64), "face 0 has index out of"),
        (TRI, None, "faces must have shape (m, 3), got ()"),
    ],
)
def test_bad_mesh_types_are_mesh_errors(vertices, faces, fragment):
    """No TypeError/ValueError, no ComplexWarning or cast RuntimeWarning: a MeshError."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(MeshError) as info:
            Mesh(vertices, faces, name="m")
    assert str(info.value).startswith("m: ")
    assert fragment in str(info.value)


def test_mesh_name_and_analytic_types():
    with pytest.raises(MeshError, match="mesh name = 3 must be a string"):
        Mesh(TRI, [[0, 1, 2]], name=3)
    with pytest.raises(MeshError, match="analytic"):
        Mesh(TRI, [[0, 1, 2]], analytic=[1])


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda m: Scene(meshes=None), "meshes = None must be a list"),
        (lambda m: Scene(meshes=m), "meshes = Mesh("),
        (lambda m: Scene(meshes="sphere"), "meshes = 'sphere' must be a list"),
        (lambda m: Scene(meshes=(m,), lights=None), "lights = None must be a list"),
        (lambda m: Scene(meshes=(m,), lights=Light()), "lights = Light("),
        (lambda m: Scene(meshes=("x",)), "expected a glshade.Mesh, got str"),
        (lambda m: Scene(meshes=(m,), lights=("x",)), "expected glshade.Light, got str"),
        (lambda m: Light(direction=np.zeros((3, 1))), "light.direction"),
    ],
)
def test_bad_scene_types_are_scene_errors(make, fragment):
    mesh = Mesh(TRI, [[0, 1, 2]])
    with pytest.raises(SceneError) as info:
        make(mesh)
    assert fragment in str(info.value)
    assert isinstance(info.value, GlshadeError)


def test_sorted_runs_group_equal_keys_in_a_stable_order():
    from glshade.geometry.weld import sorted_runs

    keys = np.array([5, 2, 5, 9, 2, 2])
    order, sk, first, starts, counts = sorted_runs(keys)
    np.testing.assert_array_equal(order, [1, 4, 5, 0, 2, 3])  # ties keep their order
    np.testing.assert_array_equal(sk, [2, 2, 2, 5, 5, 9])
    np.testing.assert_array_equal(first, [True, False, False, True, False, True])
    np.testing.assert_array_equal(starts, [0, 3, 5])
    np.testing.assert_array_equal(counts, [3, 2, 1])
    empty = sorted_runs(np.array([], dtype=np.int64))
    assert [len(a) for a in empty] == [0, 0, 0, 0, 0]


def test_cross3_has_np_cross_s_bits_at_every_scale():
    rng = np.random.default_rng(7)
    a = rng.normal(size=(2000, 3)) * 10.0 ** rng.uniform(-150, 150, (2000, 3))
    b = rng.normal(size=(2000, 3)) * 10.0 ** rng.uniform(-150, 150, (2000, 3))
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(cross3(x, y), np.cross(x, y), equal_nan=True)
    assert cross3([0, 1, 0], (1.0, 0.0, 0.0)).tolist() == [0.0, 0.0, -1.0]
    assert cross3(np.float32([1, 2, 3]), [4, 5, 6]).dtype == np.float64


def test_look_at_rotation_has_pyrr_s_bits():
    """The view rotation is pyrr's ``create_look_at`` with the eye at the origin,
    transposed, bit for bit: unit and scaled directions, integer up vectors, an up along
    the view (a zero side: NaN, as pyrr's division by zero gives) and a zero direction."""
    from pyrr import matrix44

    from glshade.scene.camera import look_at_rotation

    rng = np.random.default_rng(11)
    fwd = rng.normal(size=(1500, 3)) * 10.0 ** rng.uniform(-100, 100, (1500, 1))
    ups = rng.normal(size=(1500, 3))
    cases = [*zip(fwd, ups, strict=True), ([0.0, 0.0, -1.0], (0, 1, 0)), ([0, 2, 0], (0, 1, 0))]
    cases += [([0.0, 0.0, 0.0], (0.0, 1.0, 0.0)), ([1e-300, 0.0, 0.0], (0.0, 0.0, 1.0))]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore", under="ignore"):
        for f, up in cases:
            want = np.asarray(
                matrix44.create_look_at(np.zeros(3), np.asarray(f, float), np.array(up)),
                dtype=np.float64,
            ).T
            want[:3, 3] = 0.0  # the translation: the caller's (an eye at the origin here)
            got = look_at_rotation(np.asarray(f, float), up)
            assert got.tobytes() == want.tobytes() or np.array_equal(got, want, equal_nan=True)
    assert np.isnan(look_at_rotation(np.array([0.0, 1.0, 0.0]), (0, 1, 0))[0, :3]).all()
