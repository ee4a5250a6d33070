"""Input files that are not what they say: special files, links, declared sizes, and OBJ
details (relative indices, index overflow, encodings, file names) — glshade.files and
glshade.meshes.filechecks, through load_mesh, load_scene and the CLI."""

from __future__ import annotations

import os

import numpy as np
import pytest
import trimesh

from glshade.errors import EnvError, GlshadeError, MeshError, SceneError
from glshade.files import memory_budget, read_regular_file, regular_file
from glshade.meshes import load_mesh
from glshade.meshes.filechecks import resolve_relative_indices
from glshade.scene.loader import load_scene

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def test_read_regular_file_checks_the_open_descriptor(tmp_path):
    (tmp_path / "a.obj").write_text(TRI)
    assert read_regular_file(tmp_path / "a.obj") == TRI.encode()
    with pytest.raises(GlshadeError, match="is a directory, not a regular file"):
        read_regular_file(tmp_path)
    with pytest.raises(GlshadeError, match="budget of 10 B"):
        read_regular_file(tmp_path / "a.obj", budget=10)


def test_link_loops_and_broken_links_say_what_they_are(tmp_path):
    loop = tmp_path / "loop.obj"
    loop.symlink_to(loop)
    broken = tmp_path / "broken.obj"
    broken.symlink_to(tmp_path / "gone.obj")
    with pytest.raises(MeshError, match="loop.obj: is a symbolic link loop"):
        load_mesh(loop)
    with pytest.raises(MeshError, match=r"broken.obj: is a broken symbolic link \(to .*gone.obj"):
        load_mesh(broken)
    with pytest.raises(MeshError, match="nothing.obj: no such file"):
        load_mesh(tmp_path / "nothing.obj")
    scene = tmp_path / "loop.toml"
    scene.symlink_to(scene)
    with pytest.raises(SceneError, match="is a symbolic link loop"):
        load_scene(scene)
    with pytest.raises(GlshadeError, match="is a symbolic link loop"):
        regular_file(loop)


# --- the memory budget ---------------------------------------------------------------------


def sparse_ply(path, n_vertices):
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {n_vertices}\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode()
    with open(path, "wb") as f:  # a hole where the vertices would be: no disk used
        f.write(header)
        f.seek(len(header) + 12 * n_vertices)
        f.write(bytes([3]) + np.array([0, 1, 2], "<i4").tobytes())
    return path


def test_the_budget_admits_what_fits_and_is_validated(tmp_path, monkeypatch):
    path = sparse_ply(tmp_path / "small.ply", 1000)
    monkeypatch.setenv("GLSHADE_MAX_MEMORY", "1M")  # 1000 * 150 + 100 B < 1 MiB
    assert load_mesh(path).faces.tolist() == [[0, 1, 2]]
    monkeypatch.setenv("GLSHADE_MAX_MEMORY", "100K")  # 150 100 B > 102 400 B
    with pytest.raises(
        MeshError, match="needs about 147 KiB, more than the memory budget of 100 KiB"
    ):
        load_mesh(path)
    monkeypatch.setenv("GLSHADE_MAX_MEMORY", "lots")
    with pytest.raises(EnvError, match="GLSHADE_MAX_MEMORY='lots' is not allowed; use a number"):
        memory_budget()
    monkeypatch.delenv("GLSHADE_MAX_MEMORY")
    phys = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert memory_budget() == max(1 << 30, phys // 2)


def test_a_ply_header_count_that_is_not_a_number_is_one_error(tmp_path):
    path = tmp_path / "bad.ply"
    path.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 1e99\nproperty float x\nend_header\n")
    with pytest.raises(MeshError, match="element vertex has count '1e99', not a whole number"):
        load_mesh(path)


# --- OBJ: relative indices, overflow, encodings ---------------------------------------------

TWO_OBJECTS = (
    "o first\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"
    "o second\nv 0 0 5\nv 1 0 5\nv 0 1 5\nf -3 -2 -1\n"
)


def test_obj_relative_indices_count_back_from_their_line(tmp_path):
    """OBJ spec: "-1 refers to the vertex immediately above" the face line, so each object
    of a per-object file keeps its own triangle (trimesh counts back from the end of the
    file and puts both faces on the second object's vertices)."""
    path = tmp_path / "two.obj"
    path.write_text(TWO_OBJECTS)
    m = load_mesh(path)
    z = m.vertices[m.faces][:, :, 2]
    np.testing.assert_array_equal(np.sort(z.max(axis=1)), [0.0, 5.0])
    np.testing.assert_array_equal(
        m.vertices[m.faces].reshape(-1, 3), m.vertices[[0, 1, 2, 3, 4, 5]]
    )


def test_upstream_trimesh_relative_indices_with_the_resolver():
    """The same case as a trimesh test would state it: the loaded triangles must be the
    vertices each face line points at. Resolved first, trimesh gets them right."""
    raw = trimesh.load(
        trimesh.util.wrap_as_stream(TWO_OBJECTS), file_type="obj", force="mesh", process=False
    )
    fixed = trimesh.load(
        trimesh.util.wrap_as_stream(resolve_relative_indices(TWO_OBJECTS.encode())),
        file_type="obj",
        force="mesh",
        process=False,
    )
    want = {0.0, 5.0}
    assert {float(t[:, 2].max()) for t in fixed.vertices[fixed.faces]} == want
    if {float(t[:, 2].max()) for t in raw.vertices[raw.faces]} == want:  # pragma: no cover
        pytest.fail("trimesh resolves relative OBJ indices itself now; drop the resolver")


def test_relative_texture_and_normal_indices_count_their_own_records():
    text = (
        b"v 0 0 0\nv 1 0 0\nvt 0 0\nvt 1 0\nvn 0 0 1\nv 0 1 0\nvt 0 1\n"
        b"f -3/-3/-1 -2/-2/-1 -1/-1/-1\nf 1//1 -1//-1 2 # -9 in a comment\n"
    )
    got = resolve_relative_indices(text).decode().splitlines()[-2:]
    assert got == ["f 1/1/1 2/2/1 3/3/1", "f 1//1 3//1 2 # -9 in a comment"]


def test_a_relative_index_before_the_first_vertex_names_its_line(tmp_path):
    path = tmp_path / "early.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n")
    with pytest.raises(
        MeshError,
        match=r"line 3 \('f -1 -2 -3'\) uses vertex index -3, but the "
        r"file defines 2 vertices before that line",
    ):
        load_mesh(path)


def test_an_obj_index_beyond_int64_is_one_error(tmp_path):
    path = tmp_path / "huge.obj"
    path.write_text(TRI + "f 1 2 99999999999999999999\n")
    with pytest.raises(MeshError, match="line 5 uses index 99999999999999999999, beyond any"):
        load_mesh(path)


def test_a_latin1_byte_in_an_obj_comment_or_name_is_read(tmp_path):
    path = tmp_path / "latin1.obj"
    path.write_bytes(b"# mod\xe8le caf\xe9\no th\xe9i\xe8re\n" + TRI.encode())
    m = load_mesh(path)
    assert m.faces.tolist() == [[0, 1, 2]] and m.vertices.shape == (3, 3)
