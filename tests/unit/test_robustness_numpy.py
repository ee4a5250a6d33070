"""Hard cases (issue 4): every case of the catalogue renders finite, bounded and right, or
is refused with a GlshadeError naming the problem; bad input never writes a file.

The GPU renders are compared with :func:`glshade.cpu.render`, the float64 numpy oracle,
at the same pixel centres (``samples = 0``), away from the pixels whose centre lies within
1e-3 px of a triangle edge (``ambiguous``), where the two rasterizers may disagree.
"""

from __future__ import annotations

import numpy as np
import pytest

from glshade import cpu
from glshade.errors import MeshError, SceneError
from glshade.geometry import setup
from glshade.meshes import hard
from glshade.meshes.mesh import Mesh
from glshade.scene.model import METHODS, Camera, Light
from glshade.tools.gallery import hard_case_scene

SIZE = (32, 32)
RENDER_CASES = [c.name for c in hard.catalogue() if c.expect == "render"]
ERROR_CASES = [c.name for c in hard.catalogue() if c.expect == "error"]


def _case(name: str) -> hard.HardCase:
    return hard.CASES[name]()


# --- the gallery ------------------------------------------------------------------------


def test_hard_case_scene_applies_the_overrides():
    case = _case("shininess-10000")
    scene = hard_case_scene(case, "phong", (40, 30))
    assert scene.meshes[0].mesh is case.mesh
    assert scene.meshes[0].material.shininess == 10000.0
    assert scene.lights == (Light(direction=(-1.0, -1.0, -1.0)),)
    assert scene.camera is None
    assert (scene.render.method, scene.render.size, scene.render.samples) == ("phong", (40, 30), 0)
    near = hard_case_scene(_case("near-plane-cut"), "flat", SIZE, samples=4)
    assert near.camera == Camera(eye=(0.0, 0.0, 2.0), near=1.05)
    assert near.render.samples == 4
    grazing = hard_case_scene(_case("grazing-light"), "flat", SIZE)
    assert grazing.lights == (Light(direction=(1.0, 0.0, 0.0)),)
    # no light named: the scene default light
    assert hard_case_scene(_case("sliver"), "flat", SIZE).lights == (Light(),)


@pytest.mark.parametrize(
    ("name", "key"), [("light-direction-zero", "light.direction"), ("shininess-0", "shininess")]
)
def test_error_cases_are_refused_naming_the_key(name, key):
    assert name in ERROR_CASES
    for method in METHODS:
        with pytest.raises(SceneError, match=key.replace(".", r"\.")):
            hard_case_scene(_case(name), method, SIZE)


def test_every_error_case_is_named_above():
    assert ERROR_CASES == ["light-direction-zero", "shininess-0"]


@pytest.mark.parametrize(
    "method", ["lee-jen", "walia-singh", "phong", "flat", "pn-triangles", "bishop-weimer"]
)
@pytest.mark.parametrize("name", RENDER_CASES)
def test_hard_case_setup_arrays_are_finite(name, method):
    """The numpy setup (normals, keypoints, control values, flags) of every case: finite,
    unit normals, never NaN; the positions are the placed mesh's minus the offset, the
    face normal of each face with an area is its cross product by hand, the keypoints
    start with the corner normals, and flat's record is the face normal and centroid."""
    scene = hard_case_scene(_case(name), method, SIZE)
    plan = setup.plan_scene(scene)
    (draw,) = plan.draws
    geom = setup.geometry(draw.item, plan.offset, draw.method.keypoints)
    shade = setup.shading(
        draw.variant, geom, plan.lights, draw.item.material, plan.frame, plan.offset
    )
    unit = [geom.normals, geom.face] + ([geom.keypoints] if geom.keypoints is not None else [])
    for n in unit:
        assert np.isfinite(n).all()
        np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-12)
    if shade.tri is not None:
        assert np.isfinite(shade.tri).all()
        assert np.isfinite(shade.tri.astype(np.float32)).all()  # what is uploaded
    placed = draw.item.mesh.vertices[draw.item.mesh.faces]
    tri = geom.triangles
    np.testing.assert_allclose(tri, placed - plan.offset, rtol=0, atol=1e-12 * np.abs(placed).max())
    cross = np.cross(placed[:, 1] - placed[:, 0], placed[:, 2] - placed[:, 0])
    size = np.linalg.norm(cross, axis=1)
    edges = np.sum((placed - np.roll(placed, 1, axis=1)) ** 2, axis=(1, 2))
    has_area = size > 1e-6 * edges  # well away from the degenerate threshold
    assert has_area.any()
    np.testing.assert_allclose(
        geom.face[has_area], cross[has_area] / size[has_area, None], atol=1e-9
    )
    if geom.keypoints is not None:
        np.testing.assert_array_equal(geom.keypoints[:, :3], geom.normals)
    if method == "flat":
        np.testing.assert_allclose(shade.tri[:, :3], geom.face, atol=1e-15)
        centroid = (tri[:, 0] + tri[:, 1] + tri[:, 2]) / 3
        np.testing.assert_allclose(shade.tri[:, 3:6], centroid, rtol=1e-12, atol=1e-300)


def test_edge_on_faces_produce_no_pixels():
    """The cube's eight side triangles project to lines: numpy assigns no pixel to them,
    and (test_hard_case_renders_finite_and_bounded) the GPU coverage equals numpy's."""
    case = _case("edge-on")
    ref = cpu.render(hard_case_scene(case, "flat", SIZE))
    n = np.cross(*(case.mesh.triangles[:, 1:] - case.mesh.triangles[:, :1]).transpose(1, 0, 2))
    side = np.flatnonzero(n[:, 2] == 0)
    assert len(side) == 8
    assert ref.covered.sum() > 100
    assert not np.isin(ref.tri, side).any()


def test_point_light_on_a_vertex_gives_that_vertex_no_light():
    """position - p = 0 at the centre vertex: L = 0 there, so its diffuse sample is 0."""
    case = _case("point-light-on-vertex")
    scene = hard_case_scene(case, "walia-singh", SIZE)
    plan = setup.plan_scene(scene)
    (draw,) = plan.draws
    geom = setup.geometry(draw.item, plan.offset, draw.method.keypoints)
    shade = setup.shading(
        draw.variant, geom, plan.lights, draw.item.material, plan.frame, plan.offset
    )
    corner_samples = shade.tri.reshape(len(geom.triangles), 12)[:, :3]  # C200..C002 = c0..c2
    at_light = case.mesh.faces == 40
    assert at_light.sum() == 6
    np.testing.assert_array_equal(corner_samples[at_light], 0.0)
    assert np.abs(corner_samples[~at_light]).max() > 0.1


# --- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("vertices", "faces", "fragment"),
    [
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, np.nan, 0]], [[0, 1, 2]], "vertex 3 is not finite"),
        ([[0, 0, 0], [np.inf, 0, 0], [0, 1, 0]], [[0, 1, 2]], "vertex 1 is not finite"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 1, 3]], "face 1 has index out of"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, -1, 2]], "face 0 has index out of range"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1.5, 2]], "face indices must be integers"),
        ([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]], "vertices must have shape (n, 3)"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.zeros((0, 3), int), "no faces"),
    ],
)
def test_bad_mesh_arrays_name_the_first_bad_item(vertices, faces, fragment):
    with pytest.raises(MeshError) as info:
        Mesh(np.asarray(vertices, dtype=float), np.asarray(faces), name="m")
    assert str(info.value).startswith("m: ") and fragment in str(info.value)


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda: Light(type="point", position=(0, np.nan, 1)), "light.position[1] = nan"),
        (lambda: Light(color=(1, -0.5, 1)), "light.color[1] = -0.5 must be >= 0"),
        (lambda: Light(direction=(0, 0, 0)), "light.direction = [0.0, 0.0, 0.0] has zero length"),
        (lambda: Camera(eye=(0, 0, 0), target=(0, 0, 0)), "equals camera.target"),
        (lambda: Camera(up=(0, 0, 1)), "camera.up"),
    ],
)
def test_bad_scene_values_name_the_key(make, fragment):
    with pytest.raises(SceneError) as info:
        make()
    assert fragment in str(info.value)
