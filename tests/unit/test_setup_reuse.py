"""What the geometry stage computes once and reads twice: the weld found while orienting,
the corner-major face index and the gathers that read it; and the GPU-controls source,
written as the geometry forms it instead of from kept keypoint normals.

Each shortcut is checked against the plain computation it replaces: the exact row
grouping of ``np.unique``, numpy fancy indexing, and the setup of the same mesh with
nothing reused.
"""

from __future__ import annotations

import numpy as np
import pytest

from glshade.geometry import keypoints, normals, orient, parallel, setup
from glshade.meshes import builtin
from glshade.meshes.mesh import Mesh
from glshade.scene.model import Material, SceneMesh


def _seamed(flip: bool = True) -> Mesh:
    """A wave grid whose first column of vertices is duplicated (a seam: the faces on one
    side use the copies), with every third face wound the other way when ``flip``."""
    m = builtin("wave", resolution=10)
    v, f = m.vertices, m.faces.copy()
    cols = np.flatnonzero(np.isclose(v[:, 0], v[:, 0].min()))
    copy = {int(c): len(v) + i for i, c in enumerate(cols)}
    v = np.vstack([v, v[cols]])
    half = f[: len(f) // 2]
    for old, new in copy.items():
        half[half == old] = new  # the first half of the faces take the copies
    if flip:
        f[::3] = f[::3, ::-1]
    return Mesh(v, f)


def _groups(labels: np.ndarray) -> np.ndarray:
    """Labels renumbered by first appearance: equal exactly when the groupings are."""
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    return np.argsort(np.argsort(first))[inverse]


@pytest.mark.parametrize("weld", ["exact", 1e-6])
def test_weld_labels_group_the_equal_positions(weld):
    mesh = _seamed()
    labels = normals.weld_labels(mesh.vertices, mesh.faces, weld)
    assert labels is not None and labels.shape == (len(mesh.vertices),)
    # the exact grouping of equal rows, formed independently
    _, want = np.unique(mesh.vertices, axis=0, return_inverse=True)
    np.testing.assert_array_equal(_groups(labels), _groups(want.ravel()))
    welded = normals.weld_faces(mesh.vertices, mesh.faces, weld)
    by_face = want.ravel()[mesh.faces].ravel()
    np.testing.assert_array_equal(_groups(welded.ravel()), _groups(by_face))


def test_weld_labels_are_none_for_distinct_positions():
    mesh = builtin("wave", resolution=10)
    assert normals.weld_labels(mesh.vertices, mesh.faces) is None
    assert normals.weld_faces(mesh.vertices, mesh.faces) is mesh.faces


@pytest.mark.parametrize("flip", [True, False], ids=["re-wound", "as-stored"])
def test_oriented_item_keeps_the_weld_of_its_own_faces(flip):
    item = SceneMesh(_seamed(flip), material=Material(), orient=True, weld="exact")
    out = orient.oriented(item)
    assert (out is not item) == flip  # re-wound faces: a copy with the new rows
    got = orient.welded_faces(out)
    assert got is not None
    want = normals.weld_faces(out.mesh.vertices, out.mesh.faces, "exact")
    np.testing.assert_array_equal(got, want)
    # a mesh the stage does not orient kept nothing: the normals weld it themselves
    plain = SceneMesh(_seamed(flip), material=Material(), orient=False)
    assert orient.welded_faces(orient.oriented(plain)) is None


def test_take_rows_is_fancy_indexing(monkeypatch):
    monkeypatch.setattr(parallel, "BLOCK", 64)
    rng = np.random.default_rng(3)
    rows = rng.standard_normal((3, 50))
    faces = rng.integers(0, 50, size=(300, 3))
    index = normals.corner_index(faces)
    assert index.flags.c_contiguous and index.shape == (3, 300)
    np.testing.assert_array_equal(index, faces.T)
    for sl in (slice(0, 64), slice(64, 128), slice(256, 300)):
        out = np.empty((3, 3, sl.stop - sl.start))
        normals.take_rows(rows, index, sl, out)
        np.testing.assert_array_equal(out, rows.T[faces[sl]].transpose(2, 1, 0))


@pytest.mark.parametrize("weld", ["exact", 1e-6])
def test_geometry_of_a_seamed_re_wound_mesh_equals_its_plain_setup(weld, monkeypatch):
    # the weld reused from orienting and the shared face index give the keypoint normals
    # of the plain path: orient, weld, corner normals and midpoints formed one by one
    monkeypatch.setattr(parallel, "BLOCK", 50)
    monkeypatch.setattr(parallel, "SERIAL_BELOW", 100)
    item = SceneMesh(_seamed(), material=Material(), orient=True, weld=weld)
    geom = setup.geometry(item, np.zeros(3), True)
    mesh = orient.oriented(item).mesh
    assert mesh.faces is not item.mesh.faces  # the test's premise: some faces re-wound
    cn, face = normals.corner_normals(mesh.vertices, mesh.faces, "mean", weld=weld)
    want = keypoints.keypoint_normals(mesh.triangles, cn, face)
    np.testing.assert_array_equal(geom.keypoints, want)
    np.testing.assert_array_equal(geom.face, face)
    # across the seam the copies share one normal (the weld reached the normals)
    vn = normals.vertex_normals(mesh.vertices, mesh.faces, "mean", weld=weld)
    seam = len(builtin("wave", resolution=10).vertices)
    assert np.unique(vn.welded).size == seam


def _gpu_scene(mesh, lights, camera, **render):
    from glshade.scene.model import RenderSettings, Scene

    settings = RenderSettings(
        method="walia-singh", size=(32, 32), samples=0, controls="gpu", **render
    )
    item = SceneMesh(mesh, material=Material(shininess=20.0), orient=True, weld="exact")
    return Scene((item,), tuple(lights), camera, settings)


@pytest.mark.parametrize("point", [False, True], ids=["directional", "point"])
def test_gpu_source_written_as_the_geometry_forms_it(point, monkeypatch):
    # the keypoint normals go into the upload records block by block, on the threads, and
    # are not kept: the records are the keypoint normals of the plain path, cast, and the
    # same bytes as the method's own setup from kept blocks; the corners the shader reads
    # (SRC_CORNERS) are the position records', the plain path's corners cast
    from glshade.scene.model import Camera, Light

    monkeypatch.setattr(parallel, "BLOCK", 60)
    monkeypatch.setattr(parallel, "SERIAL_BELOW", 120)
    monkeypatch.setenv("GLSHADE_THREADS", "2")
    light = Light("point", position=(2.0, 1.0, 3.0)) if point else Light(direction=(-1, -1, -1))
    scene = _gpu_scene(_seamed(), [light], Camera(eye=(0.3, 0.5, 3.0)))
    plan = setup.plan_scene(scene)
    (draw,) = plan.draws
    assert draw.variant.gpu_controls
    arrays = setup.setup_draw(plan, draw)
    assert arrays.geom.keypoint_rows is None  # not kept
    m = arrays.geom.count
    floats = draw.variant.upload_floats
    assert floats == 18  # the six keypoint normals
    # a point light needs the corners, and so does a perspective specular eye
    assert draw.variant.src_corners and draw.variant.defines["SRC_CORNERS"]
    got = arrays.staging.records[:m, :floats]
    assert not arrays.staging.records[:, floats:].any()  # the record's padding
    # the plain path: oriented, welded, corner normals, keypoint normals
    mesh = orient.oriented(scene.meshes[0]).mesh
    cn, face = normals.corner_normals(mesh.vertices, mesh.faces, "mean", weld="exact")
    kn = keypoints.keypoint_normals(mesh.triangles, cn, face)
    p = (mesh.triangles - plan.offset) / plan.scale
    # (formed in the file's frame there, in the recentred one here: float32 rounding apart)
    np.testing.assert_allclose(got[:, :18], kn.reshape(m, 18), rtol=0, atol=1e-7)
    np.testing.assert_array_equal(arrays.corners[..., :3], p.astype(np.float32))
    np.testing.assert_array_equal(arrays.shade.tri, got)
    # the method's setup from kept keypoint blocks writes the same bytes
    kept = setup.geometry(draw.item, plan.offset, True, plan.scale)
    assert kept.keypoint_rows is not None
    staging = setup.Staging.of(draw.variant, m)
    assert draw.item.material is not None
    setup.shading(
        draw.variant,
        kept,
        plan.lights,
        draw.item.material,
        plan.frame,
        plan.offset,
        out=staging.views,
        scale=plan.scale,
    )
    assert staging.records.tobytes() == arrays.staging.records.tobytes()
    np.testing.assert_array_equal(arrays.geom.serpentine, kept.serpentine)
