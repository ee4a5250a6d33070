"""Invariants of the shading, property-tested with hypothesis over random meshes, lights,
materials and cameras (issue 4; the culling invariant of issue 5).

- no NaN or Inf in any setup array or rendered pixel, for every method;
- every covered pixel within the lighting model's bounds
  ``Cm ka <= I <= Cm ka + sum_l Il (kd Cm + ks Cs)`` (samples = 0, so no edge blending);
- the arch test and the midpoint normal do not depend on which end an edge is taken from,
  and the bi-quadratic function is continuous across every shared edge (float64 setup);
- translating, uniformly scaling and rotating the whole scene changes no pixel by more
  than 1e-4 (more only where a steep highlight magnifies float32 rounding; see
  :func:`transform_tolerance`), also at a 1e6 offset;
- the same input gives bit-identical output;
- highlight and diffuse culling change no pixel by 0.5/255 or more.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import EXAMPLES, lighting_bounds
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from strategies import (
    SIZE,
    directional,
    generic_heightfields,
    materials,
    point,
    scenes,
    unit_floats,
)

from glshade import builtin, cpu, load_mesh
from glshade.errors import GlshadeError
from glshade.geometry import controls, keypoints, setup
from glshade.meshes.mesh import Mesh
from glshade.scene.loader import parse_scene
from glshade.scene.model import METHODS, Camera, Light, Material, RenderSettings, Scene, SceneMesh

HALF_STEP = 0.5 / 255.0


def gl_settings(max_examples: int) -> settings:
    """Few examples (each renders), no deadline (llvmpipe compiles on first use)."""
    return settings(
        max_examples=max_examples,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    )


# --- strategies ----------------------------------------------------------------------------


def setup_arrays(scene: Scene) -> list[np.ndarray]:
    """Every numpy array the renderer's setup makes for the scene's first mesh."""
    plan = setup.plan_scene(scene)
    draw, frame = plan.draws[0], plan.frame
    geom = setup.geometry(draw.item, plan.offset, draw.method.keypoints)
    shade = setup.shading(draw.variant, geom, plan.lights, draw.item.material, frame, plan.offset)
    out = [geom.triangles, geom.normals, geom.face, frame.view, frame.projection]
    out += [a for a in (geom.keypoints, shade.tri) if a is not None]
    return out


# --- finite and bounded ---------------------------------------------------------------------


@gl_settings(30)
@given(scene=scenes())
@pytest.mark.slow
def test_random_scenes_are_finite_and_bounded_for_every_method(glshade_gl, scene):
    lo, hi = lighting_bounds(scene)
    slack = 1e-6 * (1.0 + hi)  # float32 rounding
    for method in METHODS:
        s = scene.with_render(method=method)
        for a in setup_arrays(s):
            assert np.isfinite(a).all()
            assert np.isfinite(a.astype(np.float32)).all()
        result = glshade_gl.render(s)
        color, covered = result.color, result.mask
        assert np.isfinite(color).all() and np.isfinite(result.depth).all()
        np.testing.assert_array_equal(color[~covered], 0.0)  # the background
        assert (color[covered, 3] == 1.0).all()
        rgb = color[covered, :3].astype(np.float64)
        assert (rgb >= lo - slack).all(), (method, rgb.min(axis=0), lo)
        assert (rgb <= hi + slack).all(), (method, rgb.max(axis=0), hi)


@pytest.mark.parametrize("method", ["gouraud", "phong", "lee-jen", "walia-singh", "flat"])
def test_screen_barycentrics_on_triangles_clipped_by_the_frustum(glshade_gl, method):
    """A square larger than the view (every pixel covered, its triangles clipped). Mesa
    llvmpipe 22.3 returns NaN for a shader whose only varyings are noperspective on such
    triangles; gouraud's screen-linear colour avoids it (smooth(c w) / smooth(w))."""
    v = np.array([[-1, -1, 0.25], [1, -1, 0], [-1, 1, 0], [1, 1, 0]], dtype=np.float64)
    mesh = Mesh(v, np.array([[0, 1, 3], [0, 3, 2]]))
    scene = Scene(
        (SceneMesh(mesh),),
        (Light(),),
        Camera(eye=(0.0, 0.0, 2.0), fov=20.0),
        RenderSettings(method=method, size=SIZE, samples=0, barycentrics="screen"),
    )
    result = glshade_gl.render(scene)
    assert result.mask.all()
    assert np.isfinite(result.color).all()
    oracle = cpu.render(scene)
    ok = oracle.covered & ~oracle.ambiguous
    assert np.abs(result.color - oracle.color)[ok].max() < 1e-4


def _bunny() -> Mesh:
    return load_mesh(EXAMPLES / "bunny.obj")


BUILTIN_MESHES = {
    "sphere": lambda: builtin("sphere"),
    "torus": lambda: builtin("torus"),
    "wave": lambda: builtin("wave"),
    "icosphere": lambda: builtin("icosphere"),
    "zigzag": lambda: builtin("zigzag"),
    "bunny": _bunny,
}


# --- transforming the whole scene ----------------------------------------------------------


def rotation(q: np.ndarray) -> np.ndarray:
    """(3, 3) rotation of the (not necessarily unit) quaternion q = (w, x, y, z)."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def transformed(scene: Scene, R: np.ndarray, s: float, t: np.ndarray) -> Scene:
    """The scene under p -> s R p + t: mesh, point lights, camera; directions rotate."""

    def f(p):
        return tuple(s * (R @ np.asarray(p, dtype=np.float64)) + t)

    items = tuple(
        dataclasses.replace(m, mesh=Mesh(s * (m.mesh.vertices @ R.T) + t, m.mesh.faces))
        for m in scene.meshes
    )
    lights_ = tuple(
        dataclasses.replace(
            li, direction=tuple(R @ np.asarray(li.direction)), position=f(li.position)
        )
        for li in scene.lights
    )
    c = scene.camera
    cam = dataclasses.replace(
        c, eye=f(c.eye), target=f(c.target), up=tuple(R @ np.asarray(c.up)), height=c.height * s
    )
    return dataclasses.replace(scene, meshes=items, lights=lights_, camera=cam)


def terminator_margin(scene: Scene) -> float:
    """Smallest |n.L| over the keypoint, corner and face normals and the lights.

    The lighting model gates the highlight with (d > 0) (SPEC §3), so at N.L = 0 exactly
    (a light in the plane of a flat face) the specular term jumps from 0 to (N.H)^n: a
    rotated copy of such a scene computes N.L = +-1e-17 and may land on either side. That
    tie is the model's, not the renderer's; the tests compare scenes away from it (the
    grazing-light hard case pins the exact tie to the ambient colour).
    """
    item = scene.meshes[0]
    offset = np.zeros(3)
    geom = setup.geometry(item, offset, True)
    pos = keypoints.keypoint_positions(geom.triangles)
    normals = [(geom.keypoints, pos), (geom.face[:, None], geom.triangles.mean(axis=1)[:, None])]
    margin = np.inf
    for n, p in normals:
        for light in scene.lights:
            L = controls.to_light(light, p, offset)
            margin = min(margin, float(np.abs(np.einsum("...k,...k->...", n, L)).min()))
    return margin


def transform_tolerance(scene: Scene) -> float:
    """1e-4, widened where a steep highlight magnifies float32 rounding.

    A transformed scene reaches the GPU as different float32 numbers (positions, normals,
    control values each rounded once, relative 2^-24 = 6e-8), and ``s^n`` multiplies an
    error in ``s`` by ``n``: the specular term of a light can move by up to about
    ``ks max(Il Cs) n`` times that rounding. Measured on llvmpipe the worst case is
    ~2e-6 per unit of ``ks max(Il Cs) n`` (walia-singh, whose six sampled cosines carry
    the rounding of the four-times-amplified edge coefficients); we allow 1e-5.
    """
    mat = scene.meshes[0].material
    steep = sum(
        mat.specular * float(np.max(li.radiance * mat.specular_color)) * mat.shininess
        for li in scene.lights
    )
    return max(1e-4, 1e-5 * steep)


@gl_settings(15)
@given(
    mesh=generic_heightfields(),
    material=materials,
    lights_=st.lists(st.one_of(directional, point), min_size=1, max_size=2).map(tuple),
    projection=st.sampled_from(["perspective", "orthographic"]),
    q=arrays(np.float64, (4,), elements=unit_floats).filter(lambda q: np.linalg.norm(q) > 0.1),
    log_scale=st.floats(-4.0, 4.0),
    shift=st.tuples(*[st.floats(-10.0, 10.0)] * 3),
    far=st.booleans(),
)
@pytest.mark.slow
def test_transforming_the_whole_scene_changes_no_pixel(
    glshade_gl, mesh, material, lights_, projection, q, log_scale, shift, far
):
    """p -> s R p + t, with t up to 10 or at a 1e6 offset: the renderer recentres on the
    bounds in float64 before the float32 upload, so nothing is lost. Pixels whose centre
    lies within 1e-2 px of an edge in either scene may flip coverage (llvmpipe snaps
    vertices to 1/256 px) and are not compared."""
    camera = Camera(projection, eye=(0.3, -0.5, 4.0), target=(0.0, 0.0, 0.0), height=3.0)
    probe = Scene((SceneMesh(mesh, material=material),), lights_, camera)
    assume(terminator_margin(probe) > 1e-6)
    t = np.asarray(shift) + (1e6 * np.array([1.0, -1.0, 0.5]) if far else 0.0)
    # At a 1e6 offset every coordinate carries ~1e-10 of rounding: edges shorter than ~0.1
    # then shift n.E/|E| by more than the arch test's 1e-9 tolerance (ZERO_EPS) and may
    # switch an edge of a boundary corner (n = its face normal, n.E = 0) between the linear
    # and the quadratic midpoint rule. Far scenes are therefore not shrunk.
    R, s = rotation(q), float(np.exp2(abs(log_scale) if far else log_scale))
    for method in METHODS:
        base = Scene(
            (SceneMesh(mesh, material=material),),
            lights_,
            camera,
            RenderSettings(method=method, size=(32, 32), samples=0),
        )
        moved = transformed(base, R, s, t)
        a, b = glshade_gl.render(base), glshade_gl.render(moved)
        sure = (
            ~cpu.render(base, edge_tol=1e-2).ambiguous & ~cpu.render(moved, edge_tol=1e-2).ambiguous
        )
        np.testing.assert_array_equal(a.mask[sure], b.mask[sure])
        both = sure & a.mask & b.mask
        assume(both.any())
        err = float(np.abs(a.color - b.color)[both].max())
        assert err <= transform_tolerance(base), (method, err)


# --- bit-identical repeats ------------------------------------------------------------------


@gl_settings(10)
@given(scene=scenes())
@pytest.mark.slow
def test_the_same_input_gives_bit_identical_output(glshade_gl, scene):
    for method in METHODS:
        s = scene.with_render(method=method)
        first = glshade_gl.render(s)
        again = glshade_gl.render(s)
        np.testing.assert_array_equal(first.color, again.color)
        np.testing.assert_array_equal(first.depth, again.depth)
        with glshade_gl.prepare(s) as p:  # prepare once, draw twice
            glshade_gl.draw(p, frames=2)
            np.testing.assert_array_equal(glshade_gl.read(p).color, first.color)
        for x, y in zip(setup_arrays(s), setup_arrays(s), strict=True):
            np.testing.assert_array_equal(x, y)


# --- culling --------------------------------------------------------------------------------


def culling_error(renderer, scene: Scene) -> float:
    """Largest per-channel change culling makes (walia-singh, all culling on vs off)."""
    on = scene.with_render(method="walia-singh", highlight_culling=True, diffuse_culling=True)
    off = on.with_render(highlight_culling=False, diffuse_culling=False)
    return float(np.abs(renderer.render(on).color - renderer.render(off).color).max())


many_lights = st.lists(st.one_of(directional, point), min_size=1, max_size=4).map(tuple)


@gl_settings(40)
@given(scene=scenes(), lights_=many_lights, repeat=st.booleans())
@pytest.mark.slow
def test_culling_changes_no_pixel_by_half_a_step(glshade_gl, scene, lights_, repeat):
    """Highlight and diffuse culling together, on random scenes with up to 4 (or 8, the
    same lights twice: the worst case for a per-light budget) point and directional
    lights."""
    scene = dataclasses.replace(scene, lights=lights_ * (2 if repeat else 1))
    assert culling_error(glshade_gl, scene) < HALF_STEP


def test_culling_of_a_grazing_light_changes_no_pixel_by_half_a_step(glshade_gl):
    # a counterexample the Hypothesis search above found (HYPOTHESIS_PROFILE=explore)
    v = np.array([[-1.0, -1, 0], [0, -1, 0], [1, -1, 0.5], [-1, 0, 0], [0, 0, 0], [1, 0, 0]])
    v = np.concatenate([v, [[-1.0, 1, 0], [0, 1, 0], [1, 1, 0]]])
    f = np.array([[0, 1, 4], [1, 2, 5], [3, 4, 7], [4, 5, 8], [0, 4, 3], [1, 5, 4], [3, 7, 6]])
    f = np.concatenate([f, [[4, 8, 7]]])
    shiny = Material(
        color=(0, 0, 0), ambient=0, diffuse=0, specular=1, shininess=1, specular_color=(0, 0, 1)
    )
    scene = Scene(
        meshes=(SceneMesh(Mesh(v, f, name="heightfield"), material=shiny, weld="exact"),),
        lights=(Light("directional", direction=(0, 1, 0), color=(0, 0, 1)),),
        render=RenderSettings(size=(24, 24), samples=0, barycentrics="screen"),
    )
    assert culling_error(glshade_gl, scene) < HALF_STEP


BUILTIN_LIGHTS = {
    "one": (Light(direction=(-1, -1, -1)),),
    "mixed": (
        Light(direction=(-1, -1, -1)),
        Light(direction=(1, -0.2, -0.5), intensity=0.7),
        Light("point", position=(0.5, 2, 2), intensity=0.8),
    ),
    "same-twice": (Light(direction=(-0.78, -0.26, 0.01)),) * 2,
    "points": (Light("point", position=(2, 2, 2)), Light("point", position=(-2, 0, 3))),
}


@pytest.mark.parametrize("lights_name", list(BUILTIN_LIGHTS))
@pytest.mark.parametrize("name", list(BUILTIN_MESHES))
def test_culling_changes_no_builtin_pixel_by_half_a_step(glshade_gl, name, lights_name):
    mesh = BUILTIN_MESHES[name]()
    worst = 0.0
    for shininess in (1.0, 40.0, 10000.0):
        material = Material(shininess=shininess, specular=1.0)
        scene = Scene(
            (SceneMesh(mesh, material=material),),
            BUILTIN_LIGHTS[lights_name],
            None,
            RenderSettings(size=(64, 64), samples=0),
        )
        worst = max(worst, culling_error(glshade_gl, scene))
    assert worst < HALF_STEP


# --- the scene parser through to a render ----------------------------------------------------

_numbers = st.one_of(st.integers(-2, 3), st.floats(allow_nan=True, allow_infinity=True))
_vec = st.lists(_numbers, min_size=2, max_size=4)
_value = st.one_of(_numbers, _vec, st.booleans(), st.text(max_size=4), st.none())
fuzz_scenes = st.fixed_dictionaries(
    {
        "render": st.fixed_dictionaries(
            {"size": st.one_of(st.just([16, 16]), _vec, _value)},
            optional={
                "method": st.one_of(st.sampled_from([*METHODS, "reference"]), _value),
                "samples": st.one_of(st.sampled_from([0, 2, 4, 64]), _value),
                "background": st.one_of(_vec, _value),
                "barycentrics": st.one_of(st.sampled_from(["perspective", "screen"]), _value),
                "cull": st.one_of(st.sampled_from(["none", "back"]), _value),
                "specular_lut": st.one_of(st.booleans(), _value),
            },
        ),
        "meshes": st.lists(
            st.fixed_dictionaries(
                {"builtin": st.sampled_from(["zigzag", "sphere", "wave", "icosphere", "cube"])},
                optional={
                    "resolution": st.one_of(st.integers(-1, 6), _value),
                    "segments": st.one_of(st.integers(2, 8), _value),
                    "amplitude": _value,
                    "level": st.one_of(st.integers(0, 1), _value),
                    "normals": st.one_of(st.sampled_from(["mean", "area", "angle"]), _value),
                    "midpoints": st.one_of(st.sampled_from(["adaptive", "quadratic"]), _value),
                    "material": st.dictionaries(
                        st.sampled_from(["color", "ambient", "specular", "shininess", "bad"]),
                        st.one_of(_vec, _value, st.floats(0, 1e4)),
                        max_size=3,
                    ),
                },
            ),
            min_size=0,
            max_size=2,
        ),
    },
    optional={
        "lights": st.lists(
            st.dictionaries(
                st.sampled_from(["type", "direction", "position", "color", "intensity"]),
                st.one_of(st.sampled_from(["point", "directional"]), _vec, _value),
                max_size=4,
            ),
            max_size=3,
        ),
        "camera": st.dictionaries(
            st.sampled_from(["projection", "eye", "target", "up", "fov", "height", "near"]),
            st.one_of(st.sampled_from(["orthographic", "perspective"]), _vec, _value),
            max_size=4,
        ),
    },
)


@gl_settings(50)
@given(data=fuzz_scenes)
@pytest.mark.slow
def test_fuzzed_scene_files_render_or_raise_a_glshade_error(glshade_gl, tmp_path, data):
    """Any scene dict: a finite 16x16-ish image or a GlshadeError, never a traceback."""
    try:
        scene = parse_scene(data, tmp_path, source="fuzz.toml")
        scene = scene.with_render(size=tuple(min(s, 32) for s in scene.render.size))
        result = glshade_gl.render(scene)
    except GlshadeError as e:
        assert str(e)
    else:
        assert np.isfinite(result.color).all()
