"""Meshes as files hold them: file normals, creases, welding, winding, placement, scene
graphs and file materials (SPEC §7), against the numpy oracle and analytic expectations.

Every asset is generated here with trimesh and pillow; nothing is downloaded.
"""

from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

from glshade.errors import MeshError
from glshade.meshes import load_meshes
from glshade.tools.cli import main


def _split_box() -> trimesh.Trimesh:
    """A 2-unit cube stored like an exporter writes it: four private vertices per face
    (so the file's normals can be the face normals), with texture coordinates."""
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    v = box.vertices[box.faces].reshape(-1, 3)
    f = np.arange(len(v)).reshape(-1, 3)
    out = trimesh.Trimesh(v, f, process=False)
    out.vertex_normals = np.repeat(box.face_normals, 3, axis=0)  # the file's normals
    return out


@pytest.mark.gl
def test_explain_lists_what_the_file_held(tmp_path, capsys):
    img = Image.fromarray(np.full((4, 4, 3), 200, dtype=np.uint8))
    box = _split_box()
    box.visual = trimesh.visual.TextureVisuals(
        uv=np.tile([[0, 0], [1, 0], [1, 1]], (12, 1)).astype(float),
        material=trimesh.visual.material.PBRMaterial(
            baseColorTexture=img, metallicFactor=0.5, roughnessFactor=0.3
        ),
    )
    box.export(tmp_path / "box.glb")
    code = main(
        [
            "render",
            "--mesh",
            str(tmp_path / "box.glb"),
            "--size",
            "32x32",
            "--explain",
            "-o",
            str(tmp_path / "o.png"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "normals: file (auto)" in out
    assert "metallicFactor" in out and "roughnessFactor" in out


# --- bad input ------------------------------------------------------------------------------


def _textured_obj(tmp_path: Path, image: str = "tex.png", uv: str = "0 0") -> Path:
    (tmp_path / "m.mtl").write_text(f"newmtl m\nKd 1 1 1\nmap_Kd {image}\n")
    path = tmp_path / "m.obj"
    path.write_text(
        "mtllib m.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
        f"vt {uv}\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    )
    return path


@pytest.mark.parametrize(
    "make, named",
    [
        (lambda t: _textured_obj(t, image="gone.png"), "map_Kd gone.png: no such file"),
        (lambda t: _textured_obj(t), "map_Kd tex.png: cannot decode"),
        (lambda t: _textured_obj(t, uv="nan 0"), "not finite"),
    ],
)
def test_bad_textures_are_one_clear_error_and_nothing_is_written(tmp_path, capsys, make, named):
    # strict: a texture that cannot be used is an error (lenient loading: test_model_files)
    (tmp_path / "tex.png").write_bytes(b"not a png")
    path = make(tmp_path)
    if "decode" not in named:
        Image.fromarray(np.zeros((2, 2, 3), dtype=np.uint8)).save(tmp_path / "tex.png")
    with pytest.raises(MeshError) as info:
        load_meshes(path, strict=True)
    assert named in str(info.value) and "\n" not in str(info.value)
    out = tmp_path / "o.png"
    assert main(["render", "--strict", "--mesh", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("glshade: error: ") and named in err
    assert not out.exists()


@pytest.mark.gl
def test_cli_places_each_mesh_and_refuses_bad_placement(tmp_path, capsys):
    path = tmp_path / "tri.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    out = tmp_path / "o.png"
    args = [
        "render",
        "--mesh",
        str(path),
        "--translate=-2,0,0",
        "--mesh",
        str(path),
        "--rotate",
        "0,0,1,90",
        "--scale",
        "2",
        "-o",
        str(out),
        "--size",
        "32x32",
    ]
    assert main(args) == 0 and out.exists()
    out.unlink()
    assert main(["render", "--mesh", str(path), "--scale", "0", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--scale = 0.0 must be > 0" in err and not out.exists()
    with pytest.raises(SystemExit):
        main(["render", "--translate", "1,0,0", "--mesh", str(path), "-o", str(out)])
