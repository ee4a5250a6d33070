"""Builtin meshes, mesh files and the hard-case catalogue (glshade.meshes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from helpers import EXAMPLES

from glshade.errors import MeshError, SceneError
from glshade.meshes import (
    BUILTINS,
    builtin,
    builtin_parameters,
    hard,
    icosphere,
    load_mesh,
    sphere,
    torus,
    wave,
    zigzag,
)
from glshade.meshes.mesh import Mesh


def face_normals(mesh: Mesh) -> np.ndarray:
    """(m, 3) unnormalized face normals (twice the area)."""
    t = mesh.triangles
    return np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# --- zigzag -------------------------------------------------------------------------------


def test_zigzag_geometry_matches_spec():
    m = zigzag()
    assert m.vertices.shape == (10, 3) and m.faces.shape == (8, 3)
    assert m.vertices.dtype == np.float64 and m.faces.dtype == np.int64
    assert m.vertices[:, 0].min() == -2.0 and m.vertices[:, 0].max() == 2.0
    assert set(m.vertices[:, 1]) == {-1.0, 1.0}
    np.testing.assert_array_equal(np.unique(m.vertices[:, 0]), [-2, -1, 0, 1, 2])
    # z alternates -0.5, 0.5, -0.5, 0.5, -0.5 with x, on both rows
    z_of_x = {-2.0: -0.5, -1.0: 0.5, 0.0: -0.5, 1.0: 0.5, 2.0: -0.5}
    np.testing.assert_array_equal(m.vertices[:, 2], [z_of_x[x] for x in m.vertices[:, 0]])
    assert m.analytic == {}


def test_zigzag_faces_ccw_from_plus_z_and_quads_planar():
    m = zigzag()
    n = face_normals(m)
    assert np.all(n[:, 2] > 0)
    # faces 2k and 2k+1 are the two halves of quad k: same unit normal, +-x alternating
    nu = unit(n)
    np.testing.assert_allclose(nu[0::2], nu[1::2], atol=1e-15)
    s = np.sqrt(0.5)
    expected = np.array([[-s, 0, s], [s, 0, s], [-s, 0, s], [s, 0, s]])
    np.testing.assert_allclose(nu[0::2], expected, atol=1e-15)
    # each quad's triangles cover exactly the quad's x range
    x = m.triangles[:, :, 0]
    np.testing.assert_array_equal(x.min(axis=1), np.repeat([-2, -1, 0, 1], 2))
    np.testing.assert_array_equal(x.max(axis=1), np.repeat([-1, 0, 1, 2], 2))


def test_zigzag_diagonals_per_spec():
    m = zigzag()
    v = m.vertices
    # for each quad, the edge shared by its two triangles is the diagonal
    diags = []
    for k in range(4):
        shared = np.intersect1d(m.faces[2 * k], m.faces[2 * k + 1])
        diags.append(sorted(map(tuple, v[shared][:, :2].tolist())))
    assert diags == [
        [(-2.0, -1.0), (-1.0, 1.0)],
        [(-1.0, 1.0), (0.0, -1.0)],
        [(0.0, -1.0), (1.0, 1.0)],
        [(1.0, 1.0), (2.0, -1.0)],
    ]


def test_zigzag_interior_vertex_normals_are_exactly_up():
    m = zigzag()
    nu = unit(face_normals(m))
    nv = len(m.vertices)
    # incidence from the quad on the left vs the right of each vertex
    centroid_x = m.triangles[:, :, 0].mean(axis=1)
    corner_x = m.vertices[m.faces][:, :, 0]
    left = np.zeros(nv, dtype=int)
    right = np.zeros(nv, dtype=int)
    np.add.at(left, m.faces, (centroid_x[:, None] < corner_x).astype(int))
    np.add.at(right, m.faces, (centroid_x[:, None] > corner_x).astype(int))
    interior = np.isin(m.vertices[:, 0], [-1.0, 0.0, 1.0])
    assert interior.sum() == 6
    np.testing.assert_array_equal(left[interior], right[interior])
    assert np.all(left[interior] >= 1)
    # normalized mean of unit face normals
    acc = np.zeros((nv, 3))
    np.add.at(acc, m.faces.ravel(), np.repeat(nu, 3, axis=0))
    vn = unit(acc)
    np.testing.assert_allclose(vn[interior], np.tile([0.0, 0.0, 1.0], (6, 1)), rtol=0, atol=1e-15)


# --- sphere, icosphere, torus, wave -----------------------------------------------------


def test_paper_sphere_has_136_faces():
    m = sphere(17, 5)
    assert m.faces.shape == (136, 3)
    assert m.vertices.shape == (2 + 4 * 17, 3)
    assert m.analytic == {"kind": "sphere", "center": (0.0, 0.0, 0.0), "radius": 1.0}


@pytest.mark.parametrize(("segments", "rings", "radius"), [(17, 5, 1.0), (3, 2, 2.5), (16, 8, 0.1)])
def test_sphere_counts_radius_and_outward_winding(segments, rings, radius):
    m = sphere(segments, rings, radius)
    assert len(m.faces) == 2 * segments + (rings - 2) * 2 * segments
    np.testing.assert_allclose(np.linalg.norm(m.vertices, axis=1), radius, rtol=1e-15)
    assert np.all(np.einsum("ij,ij->i", face_normals(m), m.triangles.mean(axis=1)) > 0)
    # poles on the y axis
    np.testing.assert_array_equal(m.vertices[0], [0, radius, 0])
    np.testing.assert_array_equal(m.vertices[-1], [0, -radius, 0])
    tm = trimesh.Trimesh(m.vertices, m.faces, process=False)
    assert tm.is_watertight and tm.volume > 0


@pytest.mark.parametrize("level", [0, 1, 2, 3])
def test_icosphere_counts(level):
    m = icosphere(level, radius=2.0)
    assert len(m.faces) == 20 * 4**level
    assert len(m.vertices) == 10 * 4**level + 2
    np.testing.assert_allclose(np.linalg.norm(m.vertices, axis=1), 2.0, rtol=1e-15)
    assert np.all(np.einsum("ij,ij->i", face_normals(m), m.triangles.mean(axis=1)) > 0)
    assert m.analytic["radius"] == 2.0 and m.analytic["kind"] == "sphere"


def test_torus_implicit_equation_and_winding():
    R, r = 1.5, 0.4
    m = torus(major=R, minor=r, segments=12, rings=8)
    x, y, z = m.vertices.T
    np.testing.assert_allclose((np.hypot(x, z) - R) ** 2 + y**2, r**2, rtol=1e-13)
    assert m.vertices.shape == (96, 3) and m.faces.shape == (192, 3)
    c = m.triangles.mean(axis=1)
    rho = np.hypot(c[:, 0], c[:, 2])
    tube = R * np.column_stack([c[:, 0] / rho, np.zeros_like(rho), c[:, 2] / rho])
    assert np.all(np.einsum("ij,ij->i", face_normals(m), c - tube) > 0)
    tm = trimesh.Trimesh(m.vertices, m.faces, process=False)
    assert tm.is_watertight and tm.is_winding_consistent
    assert m.analytic == {
        "kind": "torus",
        "center": (0.0, 0.0, 0.0),
        "axis": (0.0, 1.0, 0.0),
        "major": R,
        "minor": r,
    }


def test_wave_heights_counts_and_winding():
    a, k = 0.3, 2.0
    m = wave(amplitude=a, frequency=k, size=3.0, resolution=6)
    assert m.vertices.shape == (49, 3) and m.faces.shape == (72, 3)
    x, y, z = m.vertices.T
    np.testing.assert_array_equal(z, a * np.sin(k * x) * np.sin(k * y))
    assert x.min() == -1.5 and x.max() == 1.5 and y.min() == -1.5 and y.max() == 1.5
    assert np.all(face_normals(m)[:, 2] > 0)
    assert m.analytic == {"kind": "wave", "amplitude": a, "frequency": k}


def test_builtin_dispatch_and_parameters():
    assert set(BUILTINS) == {"zigzag", "sphere", "icosphere", "torus", "wave"}
    assert builtin_parameters("sphere") == {"segments": 17, "rings": 5, "radius": 1.0}
    assert builtin_parameters("zigzag") == {}
    assert builtin_parameters("wave") == {
        "amplitude": 0.25,
        "frequency": 3.0,
        "size": 2.0,
        "resolution": 16,
    }
    assert len(builtin("sphere", segments=17, rings=5).faces) == 136
    assert len(builtin("icosphere", level=1).faces) == 80
    assert len(builtin("zigzag").faces) == 8
    for name in BUILTINS:
        assert builtin(name).name == name


@pytest.mark.parametrize(
    ("name", "params", "fragments"),
    [
        ("sphere", {"segments": 2}, ["sphere", "segments = 2", ">= 3"]),
        ("sphere", {"rings": 1}, ["rings = 1", ">= 2"]),
        ("sphere", {"segments": 4.5}, ["segments = 4.5", "whole number"]),
        ("sphere", {"segments": True}, ["segments = True"]),
        ("sphere", {"radius": 0.0}, ["radius = 0.0", "> 0"]),
        ("sphere", {"radius": float("nan")}, ["radius = nan", "finite"]),
        ("icosphere", {"level": 9}, ["level = 9", "at most 7"]),
        ("torus", {"minor": 2.0}, ["minor = 2.0", "smaller than major = 1.0"]),
        ("torus", {"rings": "24"}, ["rings = '24'"]),
        ("wave", {"resolution": 0}, ["wave", "resolution = 0", ">= 1"]),
        ("wave", {"size": -1}, ["size = -1", "> 0"]),
        ("sphere", {"segmnts": 3}, ["unknown parameter segmnts", "segments, rings, radius"]),
        ("zigzag", {"size": 3}, ["unknown parameter size", "allowed: none"]),
        ("cube", {}, ["'cube'", "zigzag, sphere, icosphere, torus, wave"]),
    ],
)
def test_builtin_errors_name_parameter_value_and_range(name, params, fragments):
    with pytest.raises(SceneError) as info:
        builtin(name, **params)
    for fragment in fragments:
        assert fragment in str(info.value)


def test_builtin_accepts_integral_float_counts():
    assert len(sphere(segments=17.0, rings=5.0).faces) == 136


def test_builtin_parameters_unknown_name():
    with pytest.raises(SceneError, match="not a builtin mesh"):
        builtin_parameters("teapot")


# --- load_mesh ----------------------------------------------------------------------------


@pytest.mark.parametrize("ext", ["obj", "ply", "stl", "off", "glb", "gltf"])
def test_load_mesh_round_trips_formats(tmp_path, ext):
    box = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    path = tmp_path / f"box.{ext}"
    box.export(path)
    m = load_mesh(path)
    assert m.faces.shape == (12, 3)
    assert m.name == "box"
    np.testing.assert_allclose(m.bounds, [[-0.5, -1.0, -1.5], [0.5, 1.0, 1.5]], atol=1e-6)
    # not welded: STL stores three vertices per triangle and keeps them
    assert len(m.vertices) == (36 if ext == "stl" else 8)


def test_load_mesh_upper_case_extension_and_name(tmp_path):
    path = tmp_path / "BOX.OBJ"
    trimesh.creation.box().export(path, file_type="obj")
    m = load_mesh(str(path), name="crate")
    assert m.name == "crate" and len(m.faces) == 12


def test_load_mesh_applies_glb_node_transforms(tmp_path):
    scene = trimesh.Scene()
    box = trimesh.creation.box()
    moved = trimesh.transformations.translation_matrix([10.0, -2.0, 0.5])
    turned = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 0, 1])
    scene.add_geometry(box, node_name="moved", geom_name="a", transform=moved)
    scene.add_geometry(
        trimesh.creation.box(extents=(2.0, 0.5, 0.5)),
        node_name="turned",
        geom_name="b",
        transform=turned,
    )
    path = tmp_path / "scene.glb"
    scene.export(path)
    m = load_mesh(path)
    assert len(m.faces) == 24
    far = m.triangles.mean(axis=1)[:, 0] > 5.0  # trimesh may reorder the two geometries
    assert far.sum() == 12
    first, second = m.triangles[far].reshape(-1, 3), m.triangles[~far].reshape(-1, 3)
    np.testing.assert_allclose(first.min(0), [9.5, -2.5, 0.0], atol=1e-6)
    np.testing.assert_allclose(first.max(0), [10.5, -1.5, 1.0], atol=1e-6)
    # the 2 x 0.5 box turned by 90 degrees about z is 0.5 x 2
    np.testing.assert_allclose(second.max(0) - second.min(0), [0.5, 2.0, 0.5], atol=1e-6)


def test_load_example_meshes():
    bunny = load_mesh(EXAMPLES / "bunny.obj")
    assert len(bunny.faces) == 3674 and len(bunny.vertices) == 1839
    teapot = load_mesh(EXAMPLES / "teapot.obj")
    assert len(teapot.faces) == 992


def _write(path: Path, content: bytes | str) -> Path:
    if isinstance(content, str):
        content = content.encode()
    path.write_bytes(content)
    return path


def test_load_mesh_missing_file(tmp_path):
    path = tmp_path / "nowhere" / "bunny.obj"
    with pytest.raises(MeshError, match="no such file") as info:
        load_mesh(path)
    assert str(path) in str(info.value)


def test_load_mesh_directory(tmp_path):
    d = tmp_path / "meshes.obj"
    d.mkdir()
    with pytest.raises(MeshError, match="is a directory"):
        load_mesh(d)


@pytest.mark.parametrize("filename", ["mesh.xyz", "mesh.blend", "mesh"])
def test_load_mesh_unknown_extension_lists_supported(tmp_path, filename):
    path = _write(tmp_path / filename, "v 0 0 0\n")
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    msg = str(info.value)
    assert str(path) in msg
    for ext in (".obj", ".ply", ".stl", ".off", ".glb", ".gltf"):
        assert ext in msg


@pytest.mark.parametrize("ext", ["ply", "stl", "glb", "off", "obj"])
def test_load_mesh_random_bytes(tmp_path, ext):
    path = _write(tmp_path / f"noise.{ext}", np.random.default_rng(7).bytes(500))
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    assert str(path) in str(info.value)


def test_load_mesh_garbage_messages(tmp_path):
    with pytest.raises(MeshError, match=r"cannot parse the file as PLY \(ValueError"):
        load_mesh(_write(tmp_path / "a.ply", np.random.default_rng(1).bytes(300)))
    with pytest.raises(MeshError, match="neither valid binary data nor UTF-8 text"):
        load_mesh(_write(tmp_path / "a.stl", np.random.default_rng(2).bytes(300)))


@pytest.mark.parametrize("ext", ["ply", "stl"])
def test_load_mesh_truncated(tmp_path, ext):
    full = tmp_path / f"full.{ext}"
    trimesh.creation.icosphere(subdivisions=1).export(full)
    data = full.read_bytes()
    path = _write(tmp_path / f"cut.{ext}", data[: len(data) // 2])
    with pytest.raises(MeshError, match="cannot parse the file as"):
        load_mesh(path)


@pytest.mark.parametrize(
    ("faces", "bad"),
    [("f 1 2 99", "99"), ("f 1 2 0", "0"), ("f 1/1 2/2 -4/3", "-4"), ("f 1//1 2//1 4//1", "4")],
)
def test_load_mesh_obj_face_index_out_of_range(tmp_path, faces, bad):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1 2 3\n" + faces + "\n"
    path = _write(tmp_path / "bad.obj", text)
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    msg = str(info.value)
    assert f"line 9 ('{faces}')" in msg
    assert f"vertex index {bad}," in msg
    assert "defines 3 vertices" in msg


def test_load_mesh_obj_negative_indices_are_valid(tmp_path):
    path = _write(tmp_path / "rel.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n")
    m = load_mesh(path)
    np.testing.assert_array_equal(m.faces, [[0, 1, 2]])


def test_load_mesh_off_index_out_of_range(tmp_path):
    path = _write(tmp_path / "bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    with pytest.raises(MeshError, match="face index outside the range"):
        load_mesh(path)


@pytest.mark.parametrize(
    ("filename", "content", "fragment"),
    [
        ("empty.obj", "", "the file is empty"),
        ("junk.obj", "hello\nworld\n", "no triangles"),
        ("points.obj", "v 0 0 0\nv 1 0 0\n", "no triangles"),
        ("lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n", "no triangles"),
    ],
)
def test_load_mesh_empty(tmp_path, filename, content, fragment):
    with pytest.raises(MeshError, match=fragment):
        load_mesh(_write(tmp_path / filename, content))


def test_load_mesh_point_cloud_ply(tmp_path):
    path = tmp_path / "cloud.ply"
    trimesh.PointCloud(np.random.default_rng(0).random((10, 3))).export(path)
    with pytest.raises(MeshError, match="no triangles"):
        load_mesh(path)


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_load_mesh_non_finite_vertex(tmp_path, bad):
    text = f"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 {bad} 1\nf 1 2 3\nf 2 4 3\n"
    path = _write(tmp_path / "nan.obj", text)
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    msg = str(info.value)
    assert str(path) in msg and "vertex 3 is not finite" in msg


# --- hard cases ---------------------------------------------------------------------------


def test_catalogue_covers_the_issue():
    cases = hard.catalogue()
    names = [c.name for c in cases]
    assert len(names) == len(set(names)) == len(hard.CASES)
    assert names == list(hard.CASES)
    for required in [
        "zero-area",
        "duplicate-vertices",
        "sliver",
        "two-sided-sheet",
        "thin-wedge",
        "knife-edge",
        "zero-length-edges",
        "unused-vertices",
        "non-manifold",
        "inconsistent-winding",
        "offset-1e6",
        "scaled-1e-6",
        "grazing-light",
        "light-behind",
        "shininess-1",
        "shininess-10000",
        "ks-0",
        "point-light-on-vertex",
        "camera-inside",
        "near-plane-cut",
        "edge-on",
        "single-triangle",
    ]:
        assert required in names


@pytest.mark.parametrize("name", list(hard.CASES))
def test_hard_case_is_valid(name):
    case = hard.CASES[name]()
    assert isinstance(case, hard.HardCase) and case.name == name
    assert isinstance(case.mesh, Mesh)
    assert case.mesh.name in (name, *BUILTINS)
    assert 1 <= len(case.mesh.faces) <= 500
    assert case.expect in ("render", "error")
    assert case.description
    for light in case.lights:
        assert light["type"] in ("directional", "point")
        assert set(light) == {"type", "direction" if light["type"] == "directional" else "position"}
    assert set(case.material) <= {
        "color",
        "ambient",
        "diffuse",
        "specular",
        "shininess",
        "specular_color",
    }
    if case.camera is not None:
        assert set(case.camera) <= {"projection", "eye", "target", "up", "fov", "height", "near"}


def _aspect_ratios(mesh: Mesh) -> np.ndarray:
    """Longest edge / height on it = longest edge² / (2 area), per face."""
    t = mesh.triangles
    edges = np.linalg.norm(t - np.roll(t, 1, axis=1), axis=2)
    return edges.max(axis=1) ** 2 / np.linalg.norm(face_normals(mesh), axis=1)


def test_sliver_aspect_ratio():
    m = hard.sliver().mesh
    ratios = _aspect_ratios(m)
    assert ratios.max() >= 1e6
    np.testing.assert_allclose(ratios[0], 2e6, rtol=1e-6)
    assert np.all(face_normals(m)[:, 2] > 0)


def test_zero_area_and_zero_length_cases():
    m = hard.zero_area().mesh
    area2 = np.linalg.norm(face_normals(m), axis=1)
    assert np.count_nonzero(area2 == 0) == 3
    m = hard.zero_length_edges().mesh
    t = m.triangles
    edges = np.linalg.norm(t - np.roll(t, 1, axis=1), axis=2)
    assert np.count_nonzero((edges == 0).any(axis=1)) == 2
    assert np.count_nonzero(np.linalg.norm(face_normals(m), axis=1) == 0) == 2


def test_duplicate_vertices_case_welds_to_the_sphere():
    m = hard.duplicate_vertices().mesh
    assert len(m.vertices) == 3 * 136
    assert len(np.unique(m.vertices, axis=0)) == len(sphere().vertices)


def test_antiparallel_cases():
    nu = unit(face_normals(hard.two_sided_sheet().mesh))
    acc = np.zeros((4, 3))
    np.add.at(acc, hard.two_sided_sheet().mesh.faces.ravel(), np.repeat(nu, 3, axis=0))
    np.testing.assert_array_equal(acc, 0.0)
    knife = hard.knife_edge().mesh
    n = unit(face_normals(knife))
    assert n[0] @ n[2] < -1 + 1e-15  # top and bottom flaps antiparallel to ~1e-9
    wedge = hard.thin_wedge().mesh
    tm = trimesh.Trimesh(wedge.vertices, wedge.faces, process=False)
    assert tm.is_watertight and tm.volume > 0
    n = unit(face_normals(wedge))
    np.testing.assert_allclose(np.degrees(np.arccos(-n[0] @ n[2])), 2 * np.degrees(np.arctan(0.01)))


def test_non_manifold_edge_has_three_faces():
    m = hard.non_manifold().mesh
    has_spine = np.isin(m.faces, [0, 1]).sum(axis=1) == 2
    assert has_spine.sum() == 3


def test_inconsistent_winding_case():
    m = hard.inconsistent_winding().mesh
    outward = np.einsum("ij,ij->i", face_normals(m), m.triangles.mean(axis=1)) > 0
    assert 0 < outward.sum() < len(m.faces)
    np.testing.assert_array_equal(~outward, m.triangles.mean(axis=1)[:, 0] > 0)


def test_offset_and_scale_cases():
    case = hard.offset_1e6()
    np.testing.assert_allclose(case.mesh.vertices.mean(axis=0), 1e6, rtol=1e-12)
    assert case.camera["target"] == (1e6, 1e6, 1e6)
    small = hard.scaled_1e_6().mesh
    np.testing.assert_allclose(np.linalg.norm(small.vertices, axis=1), 1e-6, rtol=1e-15)


def test_lighting_cases_have_exact_geometry():
    grazing = hard.grazing_light()
    n = unit(face_normals(grazing.mesh))
    to_light = -np.asarray(grazing.lights[0]["direction"])
    np.testing.assert_array_equal(n @ to_light, 0.0)
    behind = hard.light_behind()
    to_light = -np.asarray(behind.lights[0]["direction"])
    np.testing.assert_array_equal(unit(face_normals(behind.mesh)) @ to_light, -1.0)
    on_vertex = hard.point_light_on_vertex()
    pos = np.asarray(on_vertex.lights[0]["position"])
    assert np.any(np.all(on_vertex.mesh.vertices == pos, axis=1))
    assert hard.shininess_1().material == {"shininess": 1.0}
    assert hard.shininess_10000().material == {"shininess": 10000.0}
    assert hard.ks_zero().material == {"specular": 0.0}


def test_camera_cases():
    inside = hard.camera_inside()
    assert np.linalg.norm(inside.camera["eye"]) < inside.mesh.analytic["radius"]
    cut = hard.near_plane_cut()
    plane_z = cut.camera["eye"][2] - cut.camera["near"]
    z = cut.mesh.triangles[:, :, 2]
    straddles = (z.max(axis=1) > plane_z) & (z.min(axis=1) < plane_z)
    assert straddles.sum() == 6
    edge_on = hard.edge_on()
    assert edge_on.camera["projection"] == "orthographic"
    n = face_normals(edge_on.mesh)
    assert np.count_nonzero(n[:, 2] == 0) == 8  # side faces: zero screen area
    tm = trimesh.Trimesh(edge_on.mesh.vertices, edge_on.mesh.faces, process=False)
    assert tm.is_watertight and tm.volume == pytest.approx(1.0)


def test_single_triangle_and_unused_vertices():
    assert hard.single_triangle().mesh.faces.shape == (1, 3)
    m = hard.unused_vertices().mesh
    unused = np.setdiff1d(np.arange(len(m.vertices)), m.faces)
    np.testing.assert_array_equal(unused, [10, 11, 12])
    np.testing.assert_array_equal(m.bounds, zigzag().bounds)


def test_error_cases_raise_scene_error():
    from glshade.scene.model import Camera, Light, Material

    with pytest.raises(SceneError, match="light.direction"):
        Light(**hard.light_direction_zero().lights[0])
    with pytest.raises(SceneError, match="material.shininess"):
        Material(**hard.shininess_zero().material)
    for case in hard.catalogue():
        if case.expect == "render":
            for light in case.lights:
                Light(**light)
            Material(**case.material)
            if case.camera is not None:
                Camera(**case.camera)
