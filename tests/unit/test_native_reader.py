"""The numpy OBJ/PLY reader (glshade/meshes/native.py) returns what the trimesh path returns.

Every file here is read both ways, ``GLSHADE_MESH_READER=trimesh`` forcing trimesh, and the
meshes are compared field by field, bit for bit. Each case also says whether the native
reader must take the file or leave it to trimesh, so a reader that declines everything
fails.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from glshade.errors import EnvError, MeshError
from glshade.meshes.io import _checked, load_meshes
from glshade.meshes.native import READER_ENV, read_native
from glshade.meshes.policy import Loader, current
from tests.helpers import vertex_coloured_ball

ROOT = Path(__file__).resolve().parents[2]
BUNNY = ROOT / "examples" / "bunny.obj"
TEAPOT = ROOT / "examples" / "teapot.obj"


def _both(path: Path, monkeypatch) -> tuple[list, list]:
    monkeypatch.setenv(READER_ENV, "trimesh")
    slow = load_meshes(path)
    monkeypatch.delenv(READER_ENV)
    fast = load_meshes(path)
    return slow, fast


def _native_takes(path: Path) -> bool:
    ext, data = _checked(path)
    return read_native(path, ext, data, Loader(path, current(None, None))) is not None


def _assert_same(slow: list, fast: list) -> None:
    assert len(slow) == len(fast)
    for a, b in zip(slow, fast, strict=True):
        for f in dataclasses.fields(a):
            x, y = getattr(a, f.name), getattr(b, f.name)
            if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
                assert isinstance(x, np.ndarray) and isinstance(y, np.ndarray), f.name
                assert x.dtype == y.dtype and x.shape == y.shape, f.name
                assert np.array_equal(x, y, equal_nan=True), f.name
                # bit for bit (array_equal would call -0.0 and 0.0 equal)
                assert x.tobytes() == y.tobytes(), f.name
            else:
                assert x == y, (f.name, x, y)


def check(path: Path, monkeypatch, native: bool) -> list:
    """Read ``path`` both ways, assert the results equal and who read it; the meshes."""
    assert _native_takes(path) is native, path.name
    slow, fast = _both(path, monkeypatch)
    _assert_same(slow, fast)
    return fast


# --- writers ------------------------------------------------------------------------------


def _bunny_arrays() -> tuple[np.ndarray, np.ndarray]:
    m = load_meshes(BUNNY)[0]
    return m.vertices, m.faces


def write_ply(
    path: Path,
    vertices: np.ndarray,
    faces: np.ndarray,
    fmt: str = "binary_little_endian",
    coord: str = "float",
    count: str = "uchar",
    index: str = "int",
    normals: np.ndarray | None = None,
    rgba: np.ndarray | None = None,
    comment: str = "written by a test",
    face_name: str = "vertex_indices",
    newline: str = "\n",
) -> Path:
    """A PLY with the given property types, written with numpy (not trimesh)."""
    types = {"float": "f4", "double": "f8", "uchar": "u1", "int": "i4", "uint": "u4"}
    types.update({"ushort": "u2", "short": "i2", "char": "i1"})
    end = ">" if fmt == "binary_big_endian" else "<"
    props = [(k, coord) for k in "xyz"]
    if normals is not None:
        props += [(k, coord) for k in ("nx", "ny", "nz")]
    if rgba is not None:
        props += [(k, "uchar") for k in ("red", "green", "blue", "alpha")[: rgba.shape[1]]]
    head = ["ply", f"format {fmt} 1.0", f"comment {comment}", f"element vertex {len(vertices)}"]
    head += [f"property {t} {k}" for k, t in props]
    head += [f"element face {len(faces)}", f"property list {count} {index} {face_name}"]
    head += ["end_header", ""]
    out = newline.join(head).encode()
    columns = [vertices[:, i] for i in range(3)]
    if normals is not None:
        columns += [normals[:, i] for i in range(3)]
    if rgba is not None:
        columns += [rgba[:, i] for i in range(rgba.shape[1])]
    if fmt == "ascii":
        lines = [
            " ".join(repr(float(x)) if isinstance(x, float) else str(x) for x in row)
            for row in zip(*[c.tolist() for c in columns], strict=True)
        ]
        lines += [" ".join(map(str, [len(row), *row])) for row in faces.tolist()]
        out += (newline.join(lines) + newline).encode()
    else:
        vdt = np.dtype([(k, end + types[t]) for k, t in props])
        v = np.empty(len(vertices), dtype=vdt)
        for (k, _), c in zip(props, columns, strict=True):
            v[k] = c
        fdt = np.dtype([("n", end + types[count]), ("i", end + types[index], (faces.shape[1],))])
        f = np.empty(len(faces), dtype=fdt)
        f["n"] = faces.shape[1]
        f["i"] = faces
        out += v.tobytes() + f.tobytes()
    path.write_bytes(out)
    return path


# --- the corpus ---------------------------------------------------------------------------


@pytest.mark.parametrize("path", [BUNNY, TEAPOT], ids=lambda p: p.name)
def test_examples_read_natively_and_equal(path, monkeypatch):
    check(path, monkeypatch, native=True)


def test_reading_never_imports_trimesh(tmp_path):
    v, f = _bunny_arrays()
    ply = write_ply(tmp_path / "b.ply", v, f)
    stl = tmp_path / "b.stl"
    stl.write_bytes(_stl(v[f]))
    code = (
        "import sys, glshade\n"
        f"glshade.load_mesh({str(BUNNY)!r}); glshade.load_meshes({str(ply)!r})\n"
        f"glshade.load_mesh({str(stl)!r})\n"
        "print('trimesh' in sys.modules, 'scipy' in sys.modules, 'networkx' in sys.modules)\n"
    )
    env = {k: x for k, x in os.environ.items() if k != READER_ENV}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False", "False"]


def test_trimesh_switch_imports_trimesh():
    code = (
        f"import sys, glshade; glshade.load_mesh({str(BUNNY)!r}); print('trimesh' in sys.modules)"
    )
    env = dict(os.environ, **{READER_ENV: "trimesh"})
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True"]


def test_bad_switch_is_an_error(monkeypatch):
    monkeypatch.setenv(READER_ENV, "fast")
    with pytest.raises(
        EnvError, match="GLSHADE_MESH_READER='fast' is not allowed; use one of: auto, trimesh"
    ):
        load_meshes(BUNNY)


def _trimesh_export(tmp_path: Path, name: str, encoding: str, normals: bool, colours: bool):
    import trimesh

    tm = trimesh.load(BUNNY, force="mesh", process=False)
    if colours:
        rgba = np.random.default_rng(0).integers(0, 256, (len(tm.vertices), 4), dtype=np.uint8)
        tm.visual.vertex_colors = rgba
    data = trimesh.exchange.ply.export_ply(tm, encoding=encoding, vertex_normal=normals)
    path = tmp_path / name
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("encoding", ["binary", "ascii"])
@pytest.mark.parametrize("normals", [False, True])
@pytest.mark.parametrize("colours", [False, True])
def test_trimesh_exported_ply(tmp_path, monkeypatch, encoding, normals, colours):
    path = _trimesh_export(tmp_path, "bunny.ply", encoding, normals, colours)
    (mesh,) = check(path, monkeypatch, native=True)
    assert mesh.faces.shape == (3674, 3)
    assert (mesh.normals is not None) is normals
    assert (mesh.colors is not None) is colours
    assert mesh.report["used"] == ["vertex normals"] * normals + ["vertex colours"] * colours


@pytest.mark.parametrize("normals", [False, True])
def test_trimesh_exported_obj(tmp_path, monkeypatch, normals):
    import trimesh

    tm = trimesh.load(BUNNY, force="mesh", process=False)
    if normals:
        assert tm.vertex_normals.shape == (1839, 3)  # computed: the export writes them
    text = trimesh.exchange.obj.export_obj(tm, include_normals=normals, include_texture=False)
    assert ("vn " in text) is normals
    path = tmp_path / "exported.obj"
    path.write_text(text)
    (mesh,) = check(path, monkeypatch, native=True)
    assert (mesh.normals is not None) is normals


def test_obj_with_texture_coordinates_and_normals(tmp_path, monkeypatch):
    """The bunny with a vt per vertex and a vn per face corner: every corner's vertex is
    split where its (position, texture, normal) tuple differs, as trimesh splits it."""
    v, f = _bunny_arrays()
    rng = np.random.default_rng(5)
    vt = rng.random((len(v), 2))
    vn = rng.normal(size=(len(f), 3))
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in v.tolist()]
    lines += [f"vt {a!r} {b!r}" for a, b in vt.tolist()]
    lines += [f"vn {a!r} {b!r} {c!r}" for a, b, c in vn.tolist()]
    lines += [
        "f " + " ".join(f"{i + 1}/{i + 1}/{k + 1}" for i in row) for k, row in enumerate(f.tolist())
    ]
    path = tmp_path / "uv.obj"
    path.write_text("\n".join(lines) + "\n")
    (mesh,) = check(path, monkeypatch, native=True)
    assert mesh.uvs is not None and mesh.normals is not None
    assert len(mesh.vertices) > len(v)  # split at the per-face normals
    assert np.array_equal(mesh.vertices[mesh.faces], v[f])  # the same triangles


def test_coloured_ball_of_the_tests(tmp_path, monkeypatch):
    path, rgb = vertex_coloured_ball(tmp_path)
    (mesh,) = check(path, monkeypatch, native=True)
    from glshade.meshes.texture import srgb_to_linear

    assert np.array_equal(mesh.colors, srgb_to_linear(rgb / 255.0))


PLY_VARIANTS = {
    "little-float": {},
    "big-float": {"fmt": "binary_big_endian"},
    "big-double-uint": {"fmt": "binary_big_endian", "coord": "double", "index": "uint"},
    "int-counts": {"count": "int"},
    "ushort-counts-index": {"count": "ushort", "index": "ushort"},
    "vertex_index": {"face_name": "vertex_index"},
    "ascii-double": {"fmt": "ascii", "coord": "double"},
    "ascii-crlf": {"fmt": "ascii", "newline": "\r\n"},
    "binary-crlf-header": {"newline": "\r\n"},
}


@pytest.mark.parametrize("name", PLY_VARIANTS)
def test_ply_variants(tmp_path, monkeypatch, name):
    v, f = _bunny_arrays()
    rng = np.random.default_rng(3)
    n = rng.normal(size=v.shape)
    rgb = rng.integers(0, 256, (len(v), 3), dtype=np.uint8)
    path = write_ply(tmp_path / "m.ply", v, f, normals=n, rgba=rgb, **PLY_VARIANTS[name])
    (mesh,) = check(path, monkeypatch, native=True)
    assert mesh.faces.tolist() == f.tolist()
    assert np.abs(np.linalg.norm(mesh.normals, axis=1) - 1.0).max() < 1e-12


def test_binary_ply_with_properties_trimesh_ignores(tmp_path, monkeypatch):
    v, f = _bunny_arrays()
    rng = np.random.default_rng(9)
    vdt = np.dtype([("x", "<f4"), ("flags", "u1"), ("y", "<f4"), ("z", "<f4"), ("quality", "<f8")])
    vert = np.zeros(len(v), dtype=vdt)
    for k, name in enumerate("xyz"):
        vert[name] = v[:, k]
    vert["flags"] = rng.integers(0, 256, len(v))
    vert["quality"] = rng.normal(size=len(v))
    face = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face["n"], face["i"] = 3, f
    head = (
        "ply\nformat binary_little_endian 1.0\nobj_info scanner 7\n"
        f"element vertex {len(v)}\nproperty float x\nproperty uchar flags\n"
        "property float y\nproperty float z\nproperty double quality\n"
        f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    path = tmp_path / "scan.ply"
    path.write_bytes(head.encode() + vert.tobytes() + face.tobytes())
    (mesh,) = check(path, monkeypatch, native=True)
    assert np.array_equal(mesh.vertices, v.astype(np.float32).astype(np.float64))


def _ply_text(
    body: str, head_extra: str = "", nv: int = 3, nf: int = 1, vertex_extra: str = ""
) -> bytes:
    return (
        "ply\nformat ascii 1.0\n"
        f"element vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n"
        f"{vertex_extra}{head_extra}element face {nf}\n"
        "property list uchar int vertex_indices\nend_header\n" + body
    ).encode()


SCAN = "property float confidence\nproperty float intensity\n"


TRI = "0 0 0\n1 0 0\n0 1 0\n"
PLY_TEXTS = {
    # name: (bytes, native takes it)
    # the Stanford repository's bun_zipper.ply header, trailing blanks on its face lines
    "scanner-properties": (
        _ply_text("0 0 0 1 .5\n1 0 0 .8 .25\n0 1 0 1e3 -7\n3 0 1 2 \n", vertex_extra=SCAN),
        True,
    ),
    "texcoord-uv": (
        _ply_text(
            "0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n",
            vertex_extra="property float u\nproperty float v\n",
        ),
        False,
    ),
    "vertex-list-property": (
        _ply_text(
            "0 0 0 1 7\n1 0 0 1 7\n0 1 0 1 7\n3 0 1 2\n", vertex_extra="property list uchar int n\n"
        ),
        False,
    ),
    "exponents-tabs": (_ply_text("0 0 0\n1e0\t0 -0.0\n0 1.5E-1 +2\n3 0 1 2\n"), True),
    "blank-lines-after": (_ply_text(TRI + "3 0 1 2\n\n\n"), True),
    "quads": (_ply_text("0 0 0\n1 0 0\n0 1 0\n1 1 0\n4 0 1 2 3\n4 3 2 1 0\n", nv=4, nf=2), True),
    "mixed": (_ply_text("0 0 0\n1 0 0\n0 1 0\n1 1 0\n4 0 1 2 3\n3 3 2 1\n", nv=4, nf=2), False),
    "quad-count-says-3": (_ply_text("0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2 3\n", nv=4), False),
    "blank-line-inside": (_ply_text("0 0 0\n\n1 0 0\n0 1 0\n3 0 1 2\n"), False),
    "two-rows-on-a-line": (_ply_text("0 0 0 1 0 0\n0 1 0\n3 0 1 2\n"), False),
    "junk-after": (_ply_text(TRI + "3 0 1 2\n7\n"), False),
    "texture-file": (_ply_text(TRI + "3 0 1 2\n", "comment TextureFile t.png\n"), False),
    "extra-element": (
        _ply_text(TRI + "3 0 1 2\n1\n", "element flags 1\nproperty uchar f\n"),
        False,
    ),
    "float-index": (_ply_text(TRI + "3 0 1 2.5\n"), False),
    "index-out-of-range": (_ply_text(TRI + "3 0 1 3\n"), False),
    "nan": (_ply_text("0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"), False),
}


@pytest.mark.parametrize("name", PLY_TEXTS)
def test_ply_texts(tmp_path, monkeypatch, name):
    data, native = PLY_TEXTS[name]
    path = tmp_path / "t.ply"
    path.write_bytes(data)
    try:
        _native_takes(path)
    except MeshError:
        pass
    else:
        assert _native_takes(path) is native
    _same_outcome(path, monkeypatch)


def _same_outcome(path: Path, monkeypatch) -> None:
    """Both readers give equal meshes, or the same error message."""
    got = []
    for reader in ("trimesh", "auto"):
        monkeypatch.setenv(READER_ENV, reader)
        try:
            got.append(("ok", load_meshes(path)))
        except MeshError as exc:
            got.append(("error", str(exc)))
    (ka, a), (kb, b) = got
    assert ka == kb, got
    if ka == "ok":
        _assert_same(a, b)
    else:
        assert a == b


def test_binary_ply_declines_what_trimesh_must_judge(tmp_path, monkeypatch):
    v, f = _bunny_arrays()
    good = write_ply(tmp_path / "good.ply", v, f).read_bytes()
    cases = {
        "truncated": good[:-5],
        "trailing": good + b"\0\0",
        "index-out-of-range": good[:-4] + np.array([len(v)], "<i4").tobytes(),
    }
    for name, data in cases.items():
        path = tmp_path / f"{name}.ply"
        path.write_bytes(data)
        assert not _native_takes(path), name
        _same_outcome(path, monkeypatch)
    quad = write_ply(tmp_path / "q.ply", v, f)
    raw = bytearray(quad.read_bytes())
    raw[-13] = 4  # the last face's count: a list of 4 in a list of triangles
    quad.write_bytes(bytes(raw))
    assert not _native_takes(quad)


def test_nan_coordinates_same_message(tmp_path, monkeypatch):
    v, f = _bunny_arrays()
    v = v.copy()
    v[7, 1] = np.nan
    path = write_ply(tmp_path / "nan.ply", v, f)
    with pytest.raises(MeshError, match="vertex 7 is not finite"):
        _native_takes(path)  # read natively: the Mesh check names the vertex
    _same_outcome(path, monkeypatch)
    with pytest.raises(MeshError, match=r"nan\.ply: nan: vertex 7 is not finite"):
        load_meshes(path)


# --- OBJ ----------------------------------------------------------------------------------

OBJ_TEXTS = {
    "crlf": (b"v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n", True),
    "tabs-and-trailing-blanks": (b"v 0\t0  0 \nv 1 0 0\t\nv 0 1 0\nf 1\t2  3 \n", True),
    "exponents": (b"v 1e-3 -2.5E+2 0\nv 1 0 0\nv 0 1.0e1 0\nf 1 2 3\n", True),
    "comments-s-blank": (b"# hi\n\nv 0 0 0\ns 1\nv 1 0 0\n#x\nv 0 1 0\ns off\nf 1 2 3\n", True),
    "unused-vertices": (b"v 9 9 9\nv 0 0 0\nv 5 5 5\nv 1 0 0\nv 0 1 0\nf 2 4 5\nf 5 4 2\n", True),
    "relative": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n", True),
    "no-final-newline": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3", True),
    "faces-before-vertices-end": (b"v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\nf 3 2 1\n", True),
    "trailing-comment": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 # c\n", False),
    "quads": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\nf 4 3 2 1\n", True),
    "mixed-polygons": (
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 0\nv 3 1 0\n"
        b"f 1 2 4 3\nf 1 2 3\nf 1 2 4 6 5 3\nf 2 4 6 5\nf 6 5 4 2 1\n",
        True,
    ),
    "pentagons": (b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 2 0\nf 1 2 3 4 5\n", False),
    "two-corner-face": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n", False),
    "texcoords": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n", True),
    "normals": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n", True),
    "seam": (
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt .5 .5\n"
        b"vn 0 0 1\nvn 0 0 -1\nf 1/1/1 2/2/1 3/3/1\nf 2/4/2 4/1/2 3/3/1\nf 3/3/1 1/1/1 4/2/2\n",
        True,
    ),
    "uvw-quads": (
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0 0\nvt 1 0 0\nvt 1 1 0\n"
        b"f 1/1 2/2 3/3 4/1\nf 4/3 3/2 2/1 1/1\n",
        True,
    ),
    "mixed-sizes-normals": (
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 2 0\nvn 0 0 1\nvn 1 0 0\n"
        b"f 1//1 2//2 3//1 4//2\nf 1//2 2//1 5//2\nf 5//1 4//2 3//1 2//2 1//1\n",
        True,
    ),
    "unreferenced-vt-vn": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1 2 3\n", True),
    "mixed-forms": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1 2//1 3/1\n", False),
    "no-vt-lines": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", False),
    "vt-out-of-range": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", False),
    "vn-zero": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//0 2//1 3//1\n", False),
    "trailing-slash": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/ 2/ 3/\n", False),
    "vt-widths-differ": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 0 0 0\nf 1/1 2/2 3/1\n", False),
    "nan-texcoord": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt nan 0\nf 1/1 2/1 3/1\n", None),
    "w": (b"v 0 0 0 1\nv 1 0 0 1\nv 0 1 0 1\nf 1 2 3\n", False),
    "colours": (b"v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n", False),
    "object": (b"o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", True),
    "group": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\ng a\nf 1 2 3\n", True),
    "objects-and-groups": (
        b"o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\ng x y\nf 1 2 3\n"
        b"o b\nv 5 0 0\nv 6 0 0\nv 5 1 0\ng z\nf 4 5 6\nf 1 5 6\n",
        True,
    ),
    "points-and-lines": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\np 3\nf 1 2 3\n", False),
    "usemtl-in-comment": (b"# usemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", False),
    "continuation": (b"v 0 0 0\nv 1 0 \\\n0\nv 0 1 0\nf 1 2 3\n", False),
    "leading-blank": (b"v 0 0 0\nv 1 0 0\n  v 0 1 0\nf 1 2 3\n", False),
    "latin-1-comment": ("# caf\xe9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".encode("latin-1"), False),
    "minus-e": (b"v 1.-e5 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", False),
    "nan": (b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", True),
}


@pytest.mark.parametrize("name", OBJ_TEXTS)
def test_obj_texts(tmp_path, monkeypatch, name):
    data, native = OBJ_TEXTS[name]
    path = tmp_path / "t.obj"
    path.write_bytes(data)
    if name == "nan":
        with pytest.raises(MeshError, match=r"t\.obj: t: vertex 1 is not finite"):
            _native_takes(path)  # read natively; the Mesh check names the vertex
    elif native is None:
        with pytest.raises(MeshError, match=r"t\.obj: t: uvs of vertex \d is not finite"):
            _native_takes(path)
    else:
        assert _native_takes(path) is native
    _same_outcome(path, monkeypatch)


def test_unused_vertices_dropped_as_trimesh_does(tmp_path, monkeypatch):
    data = OBJ_TEXTS["unused-vertices"][0]
    path = tmp_path / "u.obj"
    path.write_bytes(data)
    (mesh,) = check(path, monkeypatch, native=True)
    assert mesh.vertices.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert mesh.faces.tolist() == [[0, 1, 2], [2, 1, 0]]


# --- random files -------------------------------------------------------------------------

_numbers = st.floats(-1e6, 1e6, allow_nan=False, width=64) | st.integers(-1000, 1000)


@st.composite
def obj_files(draw) -> bytes:
    n = draw(st.integers(3, 12))
    sep = st.sampled_from([" ", "  ", "\t", " \t"])
    style = st.sampled_from(["repr", "e", "E", "fixed"])

    def num(x) -> str:
        how = draw(style)
        if isinstance(x, int) or how == "repr":
            return repr(x)
        return f"{x:.6e}" if how == "e" else f"{x:.5E}" if how == "E" else f"{x:.6f}"

    lines = []
    for _ in range(n):
        xyz = [num(draw(_numbers)) for _ in range(3)]
        lines.append("v " + draw(sep).join(xyz) + draw(st.sampled_from(["", " ", "\t"])))
        if draw(st.integers(0, 5)) == 0:
            lines.append(draw(st.sampled_from(["# note", "", "s 1", "s off"])))
    form = draw(st.sampled_from(["a", "a/b", "a//c", "a/b/c"]))
    n_vt = draw(st.integers(1, 6)) if "/b" in form else draw(st.integers(0, 2))
    n_vn = draw(st.integers(1, 6)) if "c" in form else draw(st.integers(0, 2))
    vt_width = draw(st.sampled_from([2, 3]))
    for _ in range(n_vt):
        lines.append("vt " + " ".join(num(draw(_numbers)) for _ in range(vt_width)))
    for _ in range(n_vn):
        lines.append("vn " + " ".join(num(draw(_numbers)) for _ in range(3)))
    m = draw(st.integers(1, 40))
    sizes = draw(st.sampled_from([[3], [4], [3, 4], [3, 4, 5, 7]]))
    drawn = [draw(st.sampled_from(sizes)) for _ in range(m)]
    if min(drawn) > 4:
        drawn.append(3)  # faces all of one size above four are left to trimesh

    def corner() -> str:
        a = draw(st.integers(1, n))
        b = draw(st.integers(1, max(n_vt, 1)))
        c = draw(st.integers(1, max(n_vn, 1)))
        return {"a": f"{a}", "a/b": f"{a}/{b}", "a//c": f"{a}//{c}", "a/b/c": f"{a}/{b}/{c}"}[form]

    for size in drawn:
        corners = [corner() for _ in range(size)]
        lines.append("f " + "".join(c + draw(sep) for c in corners[:-1]) + corners[-1])
    newline = draw(st.sampled_from(["\n", "\r\n"]))
    return (newline.join(lines) + draw(st.sampled_from(["", newline]))).encode()


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=obj_files())
def test_random_obj_equal(tmp_path, monkeypatch, data):
    path = tmp_path / "r.obj"
    path.write_bytes(data)
    check(path, monkeypatch, native=True)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    n=st.integers(3, 30),
    m=st.integers(1, 20),
    seed=st.integers(0, 2**32 - 1),
    fmt=st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian"]),
    coord=st.sampled_from(["float", "double"]),
    count=st.sampled_from(["uchar", "int", "ushort"]),
    index=st.sampled_from(["int", "uint"]),
    extras=st.sampled_from(["", "n", "c3", "c4", "nc4"]),
    corners=st.sampled_from([3, 4]),
    newline=st.sampled_from(["\n", "\r\n"]),
)
def test_random_ply_equal(
    tmp_path, monkeypatch, n, m, seed, fmt, coord, count, index, extras, corners, newline
):
    rng = np.random.default_rng(seed)
    v = rng.normal(scale=10.0 ** rng.integers(-3, 6), size=(n, 3))
    f = rng.integers(0, n, (m, corners))
    normals = rng.normal(size=(n, 3)) if "n" in extras else None
    width = 4 if "c4" in extras else 3
    rgba = rng.integers(0, 256, (n, width), dtype=np.uint8) if "c" in extras else None
    path = write_ply(
        tmp_path / "r.ply", v, f, fmt, coord, count, index, normals, rgba, newline=newline
    )
    check(path, monkeypatch, native=True)


# --- STL ----------------------------------------------------------------------------------


def _stl(triangles: np.ndarray, header: bytes = b"binary stl", attributes: int = 0) -> bytes:
    n = len(triangles)
    rec = np.zeros(n, dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = triangles
    rec["n"] = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    rec["a"] = attributes
    return header.ljust(80, b"\0") + np.array([n], "<u4").tobytes() + rec.tobytes()


def test_stl_exported_by_trimesh(tmp_path, monkeypatch):
    import trimesh

    tm = trimesh.load(BUNNY, force="mesh", process=False)
    path = tmp_path / "bunny.stl"
    path.write_bytes(trimesh.exchange.stl.export_stl(tm))
    (mesh,) = check(path, monkeypatch, native=True)
    assert mesh.faces.tolist() == np.arange(3 * 3674).reshape(-1, 3).tolist()


STL_CASES = {
    # name: (bytes, native takes it)
    "solid-header-binary": (_stl(np.eye(3)[None] * [[[1], [2], [3]]], b"solid x", 7), True),
    "two": (_stl(np.random.default_rng(2).normal(size=(2, 3, 3))), True),
    "ascii": (
        b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
        b"vertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
        False,
    ),
    "truncated": (_stl(np.random.default_rng(2).normal(size=(2, 3, 3)))[:-10], False),
    "no-triangles": (_stl(np.zeros((0, 3, 3))), False),
    "nan": (_stl(np.full((1, 3, 3), np.nan)), None),
}


@pytest.mark.parametrize("name", STL_CASES)
def test_stl_cases(tmp_path, monkeypatch, name):
    data, native = STL_CASES[name]
    path = tmp_path / "t.stl"
    path.write_bytes(data)
    if native is None:
        with pytest.raises(MeshError, match=r"t\.stl: t: vertex 0 is not finite"):
            _native_takes(path)
    else:
        assert _native_takes(path) is native
    _same_outcome(path, monkeypatch)
