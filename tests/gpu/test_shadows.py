"""Shadow maps on the GPU against analytic shadows and the ray-cast oracle.

The analytic scenes: an orthographic camera straight down at the plane y = 0, a sphere of
radius r whose centre is at height h. A pixel counts as shadowed where it lost more than
half of its direct light against the same scene without shadows (the filtered edge
crosses one half where the shadow's true edge is).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from helpers import assert_finite_and_bounded

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin, cpu
from glshade.errors import RenderError
from glshade.geometry import raycast
from glshade.meshes import hard
from glshade.meshes.mesh import Mesh
from glshade.methods import all_methods
from glshade.scene.ground import ground_mesh
from glshade.scene.model import METHODS
from glshade.tools.gallery import hard_case_scene

PLANE_MATERIAL = Material(color=(1.0, 1.0, 1.0), ambient=0.2, diffuse=0.8, specular=0.0)
BALL_MATERIAL = Material(color=(0.8, 0.4, 0.3), ambient=0.1, diffuse=0.7, specular=0.4)
R, H_BALL = 0.5, 1.5
#: the camera's view: x to the right, -z up the image, a square ``VIEW`` world units wide
VIEW = 6.0
DOWN = Camera("orthographic", eye=(0, 10, 0), target=(0, 0, 0), up=(0, 0, -1), height=VIEW)
ORACLE_METHODS = [m.name for m in all_methods() if m.evaluate is not None]
#: methods that light at the vertices, and so take their shadows there
VERTEX_LIT = {"gouraud", "hybrid"}


def plane(half: float = 4.0, cells: int = 8) -> SceneMesh:
    """The plane y = 0, from -half to half in x and z."""
    bounds = np.array([[-half, 0.0, -half], [half, 0.0, half]])
    mesh = ground_mesh(bounds, cells=cells, margin=half / np.linalg.norm(bounds[1] - bounds[0]) * 2)
    return SceneMesh(mesh, material=PLANE_MATERIAL)


def ball(level: int = 3, at=(0.0, H_BALL, 0.0), radius: float = R) -> SceneMesh:
    return SceneMesh(
        builtin("icosphere", level=level), material=BALL_MATERIAL, translate=at, scale=radius
    )


def cube(side: float = 1.0, height: float | None = None) -> Mesh:
    """A closed box resting on y = 0 (a cube without ``height``), centred on the y axis,
    wound outwards."""
    c = np.array([[i >> 0 & 1, i >> 1 & 1, i >> 2 & 1] for i in range(8)], dtype=np.float64)
    v = (c - [0.5, 0.0, 0.5]) * side
    v[:, 1] *= (side if height is None else height) / side
    f = [
        [0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
        [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5],
    ]  # fmt: skip
    return Mesh(v, np.array(f, dtype=np.int64), name="cube")


def scene(meshes, light, size=256, camera=DOWN, method="phong", **render) -> Scene:
    settings = RenderSettings(method=method, size=(size, size), samples=0, **render)
    return Scene(tuple(meshes), (light,), camera, settings)


def world_xz(size: int, view: float = VIEW, centre=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """World x and z of each pixel centre of the camera straight down."""
    t = (np.arange(size) + 0.5) / size * view - view / 2
    x, z = np.meshgrid(centre[0] + t, centre[1] + t, indexing="xy")
    return x, z


def shadowed(renderer, meshes, light, **kw) -> tuple[np.ndarray, np.ndarray, dict]:
    """(shadowed mask, plane mask, info) of a render with shadows against one without."""
    on = renderer.render(scene(meshes, light, **kw), outputs="id")
    off = renderer.render(scene(meshes, replace(light, shadows=False), **kw))
    amb = PLANE_MATERIAL.ambient
    c_on, c_off = on.color[..., 0], off.color[..., 0]
    on_plane = on.outputs["id"] == 0
    lost = (c_off - c_on) > 0.5 * (c_off - amb)
    return lost & on_plane, on_plane, on.info


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


@pytest.mark.parametrize("theta", [30.0, 45.0])
def test_a_directional_light_casts_the_analytic_ellipse(glshade_gl, theta):
    t = math.radians(theta)
    light = Light("directional", direction=(math.sin(t), -math.cos(t), 0.0), shadows=True)
    got, on_plane, info = shadowed(glshade_gl, [plane(), ball()], light)
    x, z = world_xz(256)
    want = ((x - H_BALL * math.tan(t)) * math.cos(t) / R) ** 2 + (z / R) ** 2 <= 1.0
    seen = on_plane & (x**2 + z**2 > (1.05 * R) ** 2)  # the plane outside the ball's image
    assert want[seen].sum() > 1000
    assert iou(got & seen, want & seen) >= 0.97
    assert info["shadows"][0]["map"] and "orthographic" in info["shadows"][0]["reason"]


def test_a_point_light_straight_above_casts_the_analytic_disc(glshade_gl):
    top = 4.0
    light = Light("point", position=(0.0, top, 0.0), shadows=True)
    got, on_plane, info = shadowed(glshade_gl, [plane(), ball()], light)
    x, z = world_xz(256)
    radius = top * R / math.sqrt((top - H_BALL) ** 2 - R**2)
    want = x**2 + z**2 <= radius**2
    seen = on_plane & (x**2 + z**2 > (1.05 * R) ** 2)
    assert want[seen].sum() > 1000
    assert iou(got & seen, want & seen) >= 0.97
    assert "cube" in info["shadows"][0]["reason"]


def test_a_spot_light_casts_the_same_disc_within_its_cone(glshade_gl):
    top = 4.0
    light = Light(
        "spot", position=(0.0, top, 0.0), direction=(0, -1, 0), outer_angle=40, shadows=True
    )
    got, on_plane, info = shadowed(glshade_gl, [plane(), ball()], light)
    x, z = world_xz(256)
    radius = top * R / math.sqrt((top - H_BALL) ** 2 - R**2)
    want = x**2 + z**2 <= radius**2
    seen = on_plane & (x**2 + z**2 > (1.05 * R) ** 2)
    assert iou(got & seen, want & seen) >= 0.97
    assert "perspective" in info["shadows"][0]["reason"]


@pytest.mark.parametrize(
    "light",
    [
        Light(
            "directional", direction=(math.sin(math.radians(80)), -math.cos(math.radians(80)), 0)
        ),
        Light("directional", direction=(0.7, -math.cos(math.radians(85)), 0.7)),
        Light("point", position=(0.0, 0.3, 0.0)),  # 84° at the plane's edge
        Light("spot", position=(-3.9, 0.35, 0.0), direction=(1, -0.05, 0), outer_angle=50),
    ],
    ids=["directional-80", "directional-85", "point-low", "spot-low"],
)
def test_grazing_light_leaves_no_shadowed_pixel_on_an_unoccluded_plane(glshade_gl, light):
    lit = replace(light, shadows=True)
    settings = RenderSettings(method="phong", size=(128, 128), samples=0)
    on = glshade_gl.render(Scene((plane(),), (lit,), DOWN, settings))
    off = glshade_gl.render(Scene((plane(),), (light,), DOWN, settings))
    assert on.info["shadows"][0]["map"]  # an open plane gets a map
    np.testing.assert_array_equal(on.color, off.color)  # visibility 1 at every pixel


@pytest.mark.parametrize("height", [1.0, 0.05], ids=["cube", "tile"])
@pytest.mark.parametrize("size", [512, 2048])
def test_a_cube_resting_on_the_plane_leaves_no_lit_gap_wider_than_a_texel(glshade_gl, size, height):
    # the tile: its top lies 0.05 above the plane, so a depth bias of more than that
    # (peter-panning) would light the plane beside it
    light = Light("directional", direction=(1.0, -1.0, 0.0), shadows=True)
    meshes = [plane(), SceneMesh(cube(1.0, height), material=BALL_MATERIAL)]
    view, centre = 0.6, (0.75, 0.0)
    cam = Camera("orthographic", eye=(centre[0], 10, 0), target=(centre[0], 0, 0), up=(0, 0, -1))
    cam = Camera("orthographic", eye=cam.eye, target=cam.target, up=cam.up, height=view)
    got, on_plane, _ = shadowed(
        glshade_gl, meshes, light, size=300, camera=cam, shadow_map_size=size
    )
    x, z = world_xz(300, view, centre)
    rows = np.abs(z[:, 0]) < 0.2
    beside = on_plane & (x > 0.5)  # the plane beyond the face away from the light
    assert beside[rows].any(axis=1).all()
    # per row, the lit stretch between the box and the first shadowed pixel
    first = np.where(got & beside, x, np.inf)[rows].min(axis=1)
    assert np.isfinite(first).all(), "no shadow beside the box"
    # the map is fitted to the scene's bounds, seen at 45°: its texel in world units
    texel = 2 * 4.0 * math.sqrt(2) * (1 + 8 / size) / size
    gap = float((first - 0.5).max())
    assert gap <= texel, f"a lit gap of {gap:.4f} beside the cube, a texel is {texel:.4f}"


def test_a_lone_convex_sphere_renders_bit_identical_and_makes_no_map(glshade_gl):
    mesh = SceneMesh(builtin("icosphere", level=2), material=BALL_MATERIAL)
    cam = Camera("perspective", eye=(0.3, 0.4, 4.0), target=(0, 0, 0), fov=40)
    for light in (Light(direction=(-1, -1, -1)), Light("point", position=(2, 2, 3))):
        settings = RenderSettings(method="walia-singh", size=(64, 64), samples=4)
        on = replace(light, shadows=True)
        a = glshade_gl.render(Scene((mesh,), (on,), cam, settings))
        b = glshade_gl.render(Scene((mesh,), (light,), cam, settings))
        np.testing.assert_array_equal(a.color, b.color)
        assert "N_SHADOW" not in a.info["draws"][0]["defines"]
        (said,) = a.info["shadows"]
        assert not said["map"] and "closed convex" in said["reason"]


def _away_from_edges(vis: np.ndarray, covered: np.ndarray, radius: int = 3) -> np.ndarray:
    """Pixels whose ray-cast visibility equals that of every pixel within ``radius``."""
    v = np.where(covered, vis, -1.0)
    ok = covered.copy()
    pad = np.pad(v, radius, mode="edge")
    h, w = v.shape
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            ok &= pad[radius + dy : radius + dy + h, radius + dx : radius + dx + w] == v
    return ok


@pytest.mark.parametrize("kind", ["directional", "point"])
@pytest.mark.parametrize("method", ORACLE_METHODS)
def test_every_method_renders_shadows_as_the_ray_cast_oracle(glshade_gl, method, kind):
    if kind == "directional":
        light = Light(direction=(0.6, -1.0, 0.3), shadows=True)
    else:
        light = Light("point", position=(-1.0, 3.0, 0.5), shadows=True)
    cam = Camera("perspective", eye=(0.5, 5.0, 4.0), target=(0.3, 0, 0), fov=45)
    # a small ball over a big one (both analytic builtins, for the reference method too)
    under = ball(level=3, at=(0.0, -2.0, 0.0), radius=2.0)
    meshes = [under, ball(level=1, at=(0.0, 0.9, 0.0), radius=0.6)]
    if method == "reference":  # analytic meshes only, as made: a torus shadows itself
        meshes = [SceneMesh(builtin("torus"), material=BALL_MATERIAL)]  # under a low light
        cam = Camera("perspective", eye=(0.0, 2.5, 3.5), target=(0, 0, 0), fov=40)
        low = {"directional": (1.0, -0.4, 0.2), "point": (-3.0, 1.0, 0.3)}[kind]
        light = replace(light, **{"direction" if kind == "directional" else "position": low})
    s = scene(meshes, light, size=128 if method == "reference" else 72, camera=cam, method=method)
    gpu = glshade_gl.render(s)
    oracle = cpu.render(s)
    tris = np.concatenate([m.mesh.vertices[m.mesh.faces] for m in s.meshes])
    t_min = cpu.SHADOW_EPS * float(np.linalg.norm(np.ptp(tris.reshape(-1, 3), axis=0)))
    points = np.einsum("hwk,hwkc->hwc", oracle.bary, tris[np.maximum(oracle.tri, 0)])
    vis = raycast.visibility(light, points, tris, t_min)
    ok = _away_from_edges(vis, oracle.covered) & ~oracle.ambiguous & gpu.mask
    if method in VERTEX_LIT:  # whole triangles with mixed corner visibility are the edge
        corner = raycast.visibility(light, tris, tris, t_min)
        mixed = corner.min(axis=1) != corner.max(axis=1)
        ok &= ~mixed[np.maximum(oracle.tri, 0)]
    shade = ok & (vis == 0)
    assert shade.sum() > 20 and (ok & (vis == 1)).sum() > 400  # both shadow and light seen
    err = np.abs(gpu.color[..., :3] - oracle.color[..., :3])[ok]
    # a corner within the filter's reach of the edge takes a filtered visibility, and a
    # vertex-lit method spreads it over its triangles
    assert float(err.max()) < (1e-2 if method in VERTEX_LIT else 2e-3)


#: every case of the hard-case catalogue that renders (the others are refused as before)
HARD = [c.name for c in hard.catalogue() if c.expect == "render"]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", HARD)
def test_hard_cases_still_render_finite_and_bounded_with_shadows_on(glshade_gl, name, method):
    base = hard_case_scene(hard.CASES[name](), method, (32, 32))
    s = replace(base, lights=tuple(replace(li, shadows=True) for li in base.lights))
    result = glshade_gl.render(s)
    assert result.mask.any(), "the case must be visible"
    assert [d["light"] for d in result.info["shadows"]] == list(range(len(s.lights)))
    # a shadow only takes light away: within the lighting model's bounds still
    assert_finite_and_bounded(s, result.color, result.mask)
    if not any(d["map"] for d in result.info["shadows"]):  # no map: the image without
        np.testing.assert_array_equal(result.color, glshade_gl.render(base).color)


def test_a_map_beyond_the_texture_size_is_refused_naming_the_key(glshade_gl):
    top = glshade_gl.limits.max_texture_size
    size = min(8192, top // 3 + 1)  # a point light's six faces are three faces wide
    s = scene([plane(), ball(level=1)], Light("point", position=(0, 3, 0), shadows=True),
              size=16, shadow_map_size=size)  # fmt: skip
    with pytest.raises(RenderError, match=rf"render\.shadow_map_size = {size}: .*{top // 3}"):
        glshade_gl.render(s)


def test_a_relight_redraws_the_maps_as_a_fresh_render(glshade_gl):
    a = Light(direction=(0.6, -1.0, 0.2), shadows=True)
    b = Light(direction=(-0.8, -1.0, -0.4), shadows=True)
    s = scene([plane(2.0, cells=4), ball(level=1)], a, size=48)
    with glshade_gl.prepare(s) as p:
        glshade_gl.draw(p)
        first = glshade_gl.read(p).color.copy()
        glshade_gl.relight(p, [b])
        glshade_gl.draw(p)
        moved = glshade_gl.read(p).color
    np.testing.assert_array_equal(first, glshade_gl.render(s).color)
    np.testing.assert_array_equal(moved, glshade_gl.render(replace(s, lights=(b,))).color)
    assert not np.array_equal(first, moved)
