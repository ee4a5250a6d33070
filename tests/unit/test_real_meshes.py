"""Meshes as files hold them: file normals, creases, welding, winding, placement, scene
graphs and file materials (SPEC §7), against the numpy oracle and analytic expectations.

Every asset is generated here with trimesh and pillow; nothing is downloaded.
"""

from pathlib import Path

import numpy as np
import pytest
import trimesh

from glshade import SceneMesh, builtin
from glshade.errors import GlshadeError, MeshError, SceneError
from glshade.geometry import normals as N
from glshade.meshes import hard, load_meshes
from glshade.meshes.mesh import Mesh
from glshade.scene.loader import load_scene
from glshade.scene.placement import placement_matrix


def _split_box() -> trimesh.Trimesh:
    """A 2-unit cube stored like an exporter writes it: four private vertices per face
    (so the file's normals can be the face normals), with texture coordinates."""
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    v = box.vertices[box.faces].reshape(-1, 3)
    f = np.arange(len(v)).reshape(-1, 3)
    out = trimesh.Trimesh(v, f, process=False)
    out.vertex_normals = np.repeat(box.face_normals, 3, axis=0)  # the file's normals
    return out


def test_crease_angle_above_the_dihedral_smooths_like_no_crease():
    s = builtin("sphere", segments=24, rings=12)  # neighbouring faces differ by < 30 deg
    a, _ = N.corner_normals(s.vertices, s.faces, "mean", crease_angle=60.0)
    b, _ = N.corner_normals(s.vertices, s.faces, "mean")
    assert np.abs(a - b).max() < 1e-12


# --- welding and winding --------------------------------------------------------------------


def _noisy_split_sphere(noise: float) -> Mesh:
    s = builtin("sphere")
    v = s.triangles.reshape(-1, 3)
    v = v + np.random.default_rng(1).normal(scale=noise, size=v.shape)
    return Mesh(v, np.arange(len(v)).reshape(-1, 3), name="noisy")


def test_default_weld_joins_float_noise_seams_and_exact_keeps_them():
    ref, _ = N.corner_normals(builtin("sphere").vertices, builtin("sphere").faces, "mean")
    noisy = _noisy_split_sphere(1e-7)
    from_file = Mesh(noisy.vertices, noisy.faces, source="noisy.obj")
    assert SceneMesh(noisy).weld == "exact" and SceneMesh(from_file).weld == 1e-6
    weld = SceneMesh(from_file).weld
    default, _ = N.corner_normals(noisy.vertices, noisy.faces, "mean", weld=weld)
    exact, _ = N.corner_normals(noisy.vertices, noisy.faces, "mean", weld="exact")
    assert np.abs(default - ref).max() < 1e-5  # smooth: the seam copies share normals
    assert np.abs(exact - ref).max() > 0.1  # split: every corner keeps its face normal


def test_weld_tolerance_is_relative_to_the_mesh_size():
    for size in (1e-6, 1.0, 1e6):
        m = _noisy_split_sphere(0.0)
        v = m.vertices * size
        v = v + np.random.default_rng(2).normal(scale=1e-8 * size, size=v.shape)
        welded = N.weld_faces(v, m.faces, 1e-6)
        assert len(np.unique(welded)) == 70  # the 136-triangle sphere's vertex count
        assert len(np.unique(N.weld_faces(v, m.faces, 1e-12))) == len(v)


def test_weld_joins_pairs_across_grid_cells():
    # pairs straddling every kind of cell side: along one, two and three axes
    rng = np.random.default_rng(3)
    base = rng.uniform(-1, 1, size=(500, 3))
    twin = base + rng.normal(scale=1e-7, size=base.shape)
    v = np.concatenate([base, twin, [[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]]])
    faces = np.arange(len(v) - 2).reshape(-1, 2)
    faces = np.column_stack([faces, np.full(len(faces), len(v) - 1)])
    faces = np.concatenate([faces, [[len(v) - 2, 0, 1]]])
    labels = N.weld_faces(v, faces, 1e-6)
    flat = np.empty(len(v), dtype=np.int64)
    flat[faces.ravel()] = labels.ravel()
    assert np.array_equal(flat[:500], flat[500:1000])
    assert len(np.unique(flat[:500])) == 500


def test_orient_is_on_for_files_and_off_for_meshes_made_in_code(tmp_path):
    m = hard.inconsistent_winding().mesh
    path = tmp_path / "wound.obj"
    trimesh.Trimesh(m.vertices, m.faces, process=False).export(path)
    (part,) = load_meshes(path)
    from glshade.geometry.orient import oriented

    assert np.array_equal(oriented(SceneMesh(part)).mesh.faces, builtin("sphere").faces)
    assert np.array_equal(oriented(SceneMesh(m)).mesh.faces, m.faces)
    assert SceneMesh(part).mesh.faces is part.faces  # the scene stays a description


def test_the_file_weld_default_changes_no_hard_case_normal():
    # the catalogue's closest distinct vertices: knife-edge's flaps, 2e-9 apart (welded,
    # and their normals fall back to the face normal either way); the sliver's apex, 1e-6
    # off an edge but a whole unit from any vertex (kept)
    for case in hard.catalogue():
        m = case.mesh
        loose, _ = N.corner_normals(m.vertices, m.faces, "mean", weld=1e-6)
        exact, _ = N.corner_normals(m.vertices, m.faces, "mean", weld="exact")
        assert np.abs(loose - exact).max() < 1e-12, case.name


# --- placement ------------------------------------------------------------------------------


def test_placement_composes_translate_rotate_scale_in_that_order():
    m = placement_matrix(translate=(1, 2, 3), rotate=(0, 0, 1, 90), scale=(2, 1, 1))
    p = m @ np.array([1.0, 0.0, 0.0, 1.0])  # S: (2,0,0); R: (0,2,0); T: (1,4,3)
    assert np.allclose(p[:3], [1.0, 4.0, 3.0])


def test_placed_normals_follow_the_inverse_transpose():
    plane = _split_box()
    mesh = Mesh(plane.vertices, plane.faces, normals=np.asarray(plane.vertex_normals))
    item = SceneMesh(mesh, scale=(1.0, 3.0, 1.0), rotate=(1, 1, 0, 40))
    model = placement_matrix(scale=(1.0, 3.0, 1.0), rotate=(1, 1, 0, 40))
    fn, _, _ = N.face_normals(item.mesh.triangles)
    # the file's normals were face normals; placed, they must still be the face normals
    assert np.abs(item.mesh.normals[item.mesh.faces[:, 0]] - fn).max() < 1e-12
    assert np.allclose(item.mesh.vertices, mesh.vertices @ model[:3, :3].T)


@pytest.mark.parametrize(
    "keys, named",
    [
        ("scale = 0", "scale = 0 must be > 0"),
        ("scale = [1, -1, 1]", "scale = [1, -1, 1] must be > 0"),
        ("crease_angle = 190", "crease_angle = 190 must be <= 180"),
        ("crease_angle = -1", "crease_angle = -1 must be >= 0"),
        ("matrix = [[1,0,0,0],[0,1,0,0],[0,0,0,0],[0,0,0,1]]", "matrix = "),
        (
            "matrix = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\ntranslate = [1,0,0]",
            "matrix cannot",
        ),
        ('weld = "loose"', "weld = 'loose' is not allowed"),
        ("rotate = [0, 0, 0, 45]", "zero axis"),
    ],
)
def test_bad_placement_and_normal_keys_name_the_key(tmp_path, keys, named):
    path = tmp_path / "bad.toml"
    path.write_text(f'[[meshes]]\nbuiltin = "zigzag"\n{keys}\n', encoding="utf-8")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert message.startswith(f"{path}: [[meshes]] #1 ") and named in message
    assert "\n" not in message


def test_obj_mtl_material_is_used_unless_the_scene_sets_it(tmp_path):
    box = _split_box()
    box.export(tmp_path / "box.obj", include_normals=True)
    (tmp_path / "box.mtl").write_text("newmtl m\nKd 0.2 0.4 0.6\nKs 0.5 0.5 0.5\nNs 25\n")
    text = (tmp_path / "box.obj").read_text()
    (tmp_path / "box.obj").write_text("mtllib box.mtl\nusemtl m\n" + text)
    (tmp_path / "s.toml").write_text('[[meshes]]\nfile = "box.obj"\n')
    (tmp_path / "t.toml").write_text(
        '[[meshes]]\nfile = "box.obj"\n[meshes.material]\ncolor = [1, 1, 1]\n'
    )
    (item,) = load_scene(tmp_path / "s.toml").meshes
    assert item.material.color == (0.2, 0.4, 0.6)
    assert item.material.specular_color == (0.5, 0.5, 0.5) and item.material.shininess == 25
    (item,) = load_scene(tmp_path / "t.toml").meshes
    assert item.material.color == (1.0, 1.0, 1.0) and item.material.shininess == 25
    assert set(item.report()["used"]) >= {"Kd", "Ks", "Ns", "vertex normals"}


# --- bad input ------------------------------------------------------------------------------


def _textured_obj(tmp_path: Path, image: str = "tex.png", uv: str = "0 0") -> Path:
    (tmp_path / "m.mtl").write_text(f"newmtl m\nKd 1 1 1\nmap_Kd {image}\n")
    path = tmp_path / "m.obj"
    path.write_text(
        "mtllib m.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
        f"vt {uv}\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    )
    return path


def test_a_texture_or_material_library_that_is_a_fifo_or_a_loop_is_named_as_such(tmp_path):
    # the shared regular-file check, not "no such file" (and never a decoder blocked on
    # a named pipe)
    import os

    path = _textured_obj(tmp_path)
    os.mkfifo(tmp_path / "tex.png")
    with pytest.raises(MeshError, match=r"map_Kd tex.png: is a named pipe \(FIFO\)"):
        load_meshes(path, strict=True)
    (tmp_path / "m.mtl").unlink()
    os.symlink(tmp_path / "m.mtl", tmp_path / "m.mtl")
    with pytest.raises(MeshError, match=r"mtllib m.mtl: is a symbolic link loop"):
        load_meshes(path, strict=True)


def test_normals_file_without_file_normals_is_refused():
    with pytest.raises(GlshadeError, match='normals = "file"'):
        SceneMesh(builtin("zigzag"), normals="file")


def test_orient_repairs_each_connected_surface_on_its_own():
    from glshade.geometry.orient import orient_faces

    rng = np.random.default_rng(5)
    s = builtin("sphere", segments=20, rings=9)
    n = len(s.vertices)
    v = np.concatenate([s.vertices + [3.0 * k, 0.0, 0.0] for k in range(4)])
    wound = []
    for k in range(4):  # 40 % of each sphere's faces reversed at random
        f = s.faces.copy()
        flip = rng.random(len(f)) < 0.4
        f[flip] = f[flip][:, ::-1]
        wound.append(f + k * n)
    f = np.concatenate(wound)
    fixed = orient_faces(v, f, N.weld_faces(v, f))
    assert np.array_equal(fixed, np.concatenate([s.faces + k * n for k in range(4)]))
    inside_out = s.faces[:, ::-1].copy()  # consistent, only inside out: kept as the file has it
    assert orient_faces(s.vertices, inside_out, N.weld_faces(s.vertices, s.faces)) is inside_out
