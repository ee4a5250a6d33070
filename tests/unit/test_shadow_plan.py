"""Shadow planning in numpy: which lights get a map (the occluder rule), the maps'
matrices (every bounding-box corner inside each frustum, the light's own direction), the
new keys' validation, the ground plane, and the oracle's ray cast against hand-made
triangles."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from glshade import Light, RenderSettings, Scene, SceneMesh, builtin
from glshade.errors import SceneError
from glshade.geometry import raycast, setup, shadowing
from glshade.scene.ground import MARGIN, ground_mesh, with_ground
from glshade.scene.loader import parse_scene

BOX = np.array([[-1.0, 0.0, -2.0], [3.0, 1.0, 0.5]])


def _clip(view: np.ndarray, points: np.ndarray) -> np.ndarray:
    p = np.concatenate([points, np.ones((len(points), 1))], axis=1) @ view.T
    return p[:, :3] / p[:, 3:]


def _corners(b):
    return shadowing._corners(b)


@pytest.mark.parametrize(
    ("mesh", "convex"),
    [("icosphere", True), ("sphere", True), ("torus", False), ("zigzag", False)],
)
def test_closed_convex_meshes_are_told_apart(mesh, convex):
    m = builtin(mesh)
    assert shadowing.is_closed_convex(m.vertices, m.faces) is convex


def test_one_convex_mesh_cannot_occlude_and_two_can():
    s = builtin("icosphere")
    ok, why = shadowing.can_occlude([(s.vertices, s.faces)])
    assert not ok and "closed convex" in why
    ok, why = shadowing.can_occlude([(s.vertices, s.faces), (s.vertices + 3, s.faces)])
    assert ok and "2 meshes" in why
    t = builtin("torus")
    assert shadowing.can_occlude([(t.vertices, t.faces)])[0]


def test_an_open_hemisphere_is_not_convex():
    s = builtin("icosphere", level=2)
    keep = s.vertices[s.faces].mean(axis=1)[:, 1] > 0
    assert not shadowing.is_closed_convex(s.vertices, s.faces[keep])


def test_directional_map_holds_the_box_and_looks_along_the_light():
    to_light = np.array([0.3, 0.9, -0.2]) / np.linalg.norm([0.3, 0.9, -0.2])
    m = shadowing.directional_map(0, to_light, BOX, 256)
    ndc = _clip(m.views[0], _corners(BOX))
    assert (np.abs(ndc) < 1).all()
    # xy margin of four texels at least on the widest side
    assert np.abs(ndc[:, :2]).max() <= 1 - 6 / 256
    # a point moved towards the light is nearer in the map
    c = BOX.mean(axis=0)
    z = _clip(m.views[0], np.stack([c, c + 0.1 * to_light]))[:, 2]
    assert z[1] < z[0]
    side = 2 / np.linalg.norm(m.views[0][0, :3])  # the x row: a rotation scaled
    assert m.texel == pytest.approx(side / 256)


def test_cube_faces_cover_every_direction_with_a_margin():
    pos = np.array([0.5, 0.5, -0.5])  # inside the box
    m = shadowing.cube_map(2, pos, BOX, 128)
    assert m.kind == "cube" and m.views.shape == (6, 4, 4) and m.atlas == (384, 256)
    rng = np.random.default_rng(1)
    d = rng.normal(size=(500, 3))
    pts = pos + d / np.linalg.norm(d, axis=1, keepdims=True) * 0.7
    major = np.argmax(np.abs(d), axis=1)  # the shader's face: +x, -x, +y, -y, +z, -z
    face = major * 2 + (d[np.arange(len(d)), major] < 0)
    for k in range(6):
        sel = face == k
        ndc = _clip(m.views[k], pts[sel])
        margin = 1 - 2 * shadowing.FACE_MARGIN / 128
        assert (np.abs(ndc[:, :2]) <= margin + 1e-9).all()
        assert (np.abs(ndc[:, 2]) < 1).all()


def test_a_spot_map_is_its_cone_and_a_wide_cone_takes_six_faces():
    pos, axis = np.array([1.0, 3.0, -1.0]), np.array([0.0, -1.0, 0.0])
    m = shadowing.spot_map(0, pos, axis, 30.0, BOX, 512)
    assert m.kind == "perspective"
    # a point on the cone's edge, 30 degrees off the axis, lands at the frustum's edge
    edge = pos + 1.5 * np.array([math.sin(math.radians(30)), -math.cos(math.radians(30)), 0])
    x = float(np.hypot(*_clip(m.views[0], edge[None])[0, :2]))
    assert x == pytest.approx(1 / (1 + 2 * shadowing.FACE_MARGIN / 512), rel=1e-9)
    assert shadowing.spot_map(0, pos, axis, 75.0, BOX, 512).kind == "cube"


def _scene(meshes, lights, **render):
    return Scene(tuple(meshes), tuple(lights), None, RenderSettings(size=(32, 32), **render))


def test_plan_scene_defines_n_shadow_only_where_a_map_is_made():
    ball, torus = SceneMesh(builtin("icosphere")), SceneMesh(builtin("torus"))
    lights = (Light(shadows=True), Light("point", position=(2, 2, 2)))
    convex = setup.plan_scene(_scene([ball], lights))
    assert "N_SHADOW" not in convex.draws[0].variant.defines
    assert [d.made for d in convex.shadows] == [False, False]
    assert "closed convex" in convex.shadows[0].reason
    assert convex.shadows[1].reason == "shadows off"
    lit = setup.plan_scene(_scene([torus], lights))
    d = lit.draws[0].variant.defines
    assert d["N_SHADOW"] == 1 and d["N_SHADOW_VIEWS"] == 1 and d["NEEDS_POSITION"]
    both = setup.plan_scene(_scene([torus], (lights[0], replace(lights[1], shadows=True))))
    assert both.draws[0].variant.defines["N_SHADOW_VIEWS"] == 7  # 1 + a cube's 6
    off = setup.plan_scene(_scene([torus], (Light(), lights[1])))
    plain = setup.plan_scene(_scene([torus], (Light(), lights[1])))
    assert off.draws[0].variant.defines == plain.draws[0].variant.defines
    assert "N_SHADOW" not in off.draws[0].variant.defines


def test_the_ground_lies_under_the_bounds_facing_up():
    g = ground_mesh(BOX, cells=4)
    assert g.faces.shape == (32, 3)
    assert np.all(g.vertices[:, 1] == 0.0)
    v = g.vertices[g.faces]
    assert (np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])[:, 1] > 0).all()
    half = MARGIN * np.linalg.norm(BOX[1] - BOX[0]) / 2
    centre = BOX.mean(axis=0)
    np.testing.assert_allclose(g.vertices[:, [0, 2]].min(axis=0), centre[[0, 2]] - half)
    np.testing.assert_allclose(g.vertices[:, [0, 2]].max(axis=0), centre[[0, 2]] + half)
    s = _scene([SceneMesh(builtin("icosphere"))], [Light()], ground=True)
    once = with_ground(s)
    assert [m.mesh.name for m in once.meshes] == ["icosphere", "ground"]
    assert with_ground(once) is once  # applied once only
    assert once.meshes[1].material.specular == 0.0


def test_the_new_keys_are_checked():
    assert Light(shadows=True).shadows is True
    with pytest.raises(SceneError, match=r"light\.shadows = 1 must be true or false"):
        Light(shadows=1)
    with pytest.raises(SceneError, match=r"render\.shadow_map_size = 8 must be a whole number"):
        RenderSettings(shadow_map_size=8)
    with pytest.raises(SceneError, match=r"render\.ground = 'yes' must be true or false"):
        RenderSettings(ground="yes")
    assert RenderSettings().shadow_map_size == 2048 and RenderSettings().ground is False


def test_toml_reads_shadows_ground_and_map_size():
    text = """
[render]
ground = true
shadow_map_size = 1024
[[lights]]
type = "spot"
position = [0, 3, 0]
direction = [0, -1, 0]
outer_angle = 30
shadows = true
[[meshes]]
builtin = "torus"
"""
    s = parse_scene(tomllib.loads(text))
    assert s.lights[0].shadows and s.render.ground and s.render.shadow_map_size == 1024
    with pytest.raises(SceneError, match="shadows"):
        parse_scene(tomllib.loads(text.replace("shadows = true", 'shadows = "on"')))


def test_ray_cast_finds_a_triangle_between_a_point_and_the_light():
    tri = np.array([[[-1.0, 1.0, -1.0], [1.0, 1.0, -1.0], [0.0, 1.0, 1.0]]])
    pts = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    up = Light(direction=(0, -1, 0))
    np.testing.assert_array_equal(raycast.visibility(up, pts, tri, 1e-9), [0.0, 1.0, 1.0])
    below = Light("point", position=(0.0, 0.5, 0.0))  # the light under the triangle
    np.testing.assert_array_equal(raycast.visibility(below, pts, tri, 1e-9), [1.0, 1.0, 0.0])
    # a point on the triangle itself is not its own occluder
    on = np.array([[0.0, 1.0, 0.0]])
    assert raycast.visibility(up, on, tri, 1e-9)[0] == 1.0
    # chunked over many rays and triangles: the same answers
    many = np.repeat(tri, 300, axis=0) + np.arange(300)[:, None, None] * [0, 0, 10.0]
    grid = np.stack(np.meshgrid(np.linspace(-3, 3, 50), [0.0], np.linspace(-2, 3000, 40)), -1)
    got = raycast.visibility(up, grid.reshape(-1, 3), many, 1e-9)
    z, x = grid.reshape(-1, 3)[:, 2], grid.reshape(-1, 3)[:, 0]
    k = np.round(z / 10)
    local = z - 10 * k
    inside = (k >= 0) & (k < 300) & (local >= -1) & (local <= 1) & (np.abs(x) <= (1 - local) / 2)
    np.testing.assert_array_equal(got == 0.0, inside)
