"""render/batch --outputs: each output's file and encoding, the .npz, and every refusal
before anything is written."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from glshade.imaging.image import to_uint8
from glshade.tools.cli import main

ARGS = ["render", "--builtin", "sphere", "--size", "40x30", "--samples", "0", "--eye", "0,1,4"]


def _api(glshade_gl, outputs):
    """The same render's arrays, through the API the CLI calls."""
    from glshade.tools.cli import build_parser, build_scene

    args = build_parser().parse_args([*ARGS, "-o", "x.png"])
    res = glshade_gl.render(build_scene(args), outputs=outputs)
    return res


def test_png_files_of_every_output(glshade_gl, tmp_path):
    out = tmp_path / "a.png"
    assert main([*ARGS, "--outputs", "color,depth,normal,id,triangle,mask", "-o", str(out)]) == 0
    res = _api(glshade_gl, "color,depth,normal,id,triangle,mask")
    o = res.outputs
    np.testing.assert_array_equal(np.asarray(Image.open(out)), to_uint8(res.color))
    depth = np.asarray(Image.open(tmp_path / "a_depth.png"))
    assert depth.dtype == np.uint16 or depth.dtype == np.int32
    want = np.where(o["mask"], np.rint(o["depth"].astype(np.float64) * 1000), 0)
    np.testing.assert_array_equal(depth, want)
    ids = np.asarray(Image.open(tmp_path / "a_id.png"))
    np.testing.assert_array_equal(ids, o["id"] + 1)
    tri = np.asarray(Image.open(tmp_path / "a_triangle.png"))
    np.testing.assert_array_equal(tri, o["triangle"] + 1)
    normal = np.asarray(Image.open(tmp_path / "a_normal.png")).astype(np.float64)
    back = normal / 127.5 - 1.0
    np.testing.assert_allclose(back[o["mask"]], o["normal"][o["mask"]], atol=0.5 / 127.5 + 1e-6)
    assert np.all(normal[~o["mask"]] == 0)
    mask = np.asarray(Image.open(tmp_path / "a_mask.png"))
    np.testing.assert_array_equal(mask, np.where(o["mask"], 255, 0))


def test_npz_holds_every_output_under_its_name(glshade_gl, tmp_path):
    out = tmp_path / "a.npz"
    assert main([*ARGS, "--outputs", "color,depth,id,mask", "-o", str(out)]) == 0
    z = np.load(out)
    assert sorted(z.files) == ["color", "depth", "id", "mask"]
    res = _api(glshade_gl, "color,depth,id,mask")
    np.testing.assert_array_equal(z["color"], res.color)
    for k in ("depth", "id", "mask"):
        np.testing.assert_array_equal(z[k], res.outputs[k])


def test_npy_files(glshade_gl, tmp_path):
    assert main([*ARGS, "--outputs", "color,depth,normal", "-o", str(tmp_path / "a.npy")]) == 0
    res = _api(glshade_gl, "color,depth,normal")
    np.testing.assert_array_equal(np.load(tmp_path / "a_depth.npy"), res.outputs["depth"])
    np.testing.assert_array_equal(np.load(tmp_path / "a_normal.npy"), res.outputs["normal"])
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), res.color)


@pytest.mark.parametrize(
    ("outputs", "extra", "message"),
    [
        ("color,dpeth", [], "'dpeth' is not an output"),
        ("color,depth:png8", [], "an 8-bit PNG cannot hold distances"),
        ("normal:png16", [], "16-bit PNGs here are grey only"),
        ("depth:tiff", [], "use one of the formats"),
        ("color,depth", ["--depth-scale", "100000"], "past a 16-bit PNG's 65535"),
        (
            "color,triangle:png8",
            ["--param", "segments=64", "--param", "rings=32", "--builtin", "sphere"],
            "does not fit an 8-bit PNG",
        ),
    ],
)
@pytest.mark.gl
def test_refusals_write_nothing(tmp_path, capsys, outputs, extra, message):
    argv = [*ARGS, *extra, "--outputs", outputs, "-o", str(tmp_path / "a.png")]
    if "--builtin" in extra:  # the builtin given twice: keep the last
        argv = argv[3:]
        argv = ["render", *argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("glshade: error: ") and message in err
    assert list(tmp_path.iterdir()) == []


def test_batch_outputs_and_their_paths_in_transforms(glshade_gl, tmp_path):
    out = tmp_path / "b"
    argv = ["batch", "builtin:sphere", "-o", str(out), "--views", "2", "--size", "24x24"]
    argv += ["--workers", "1", "-q", "--outputs", "color,depth:npy,id"]
    assert main(argv) == 0
    doc = json.loads((out / "transforms.json").read_text())
    for frame in doc["frames"]:
        assert (out / frame["file_path"]).is_file()
        depth = np.load(out / frame["depth_file_path"])
        ids = np.asarray(Image.open(out / frame["id_file_path"]))
        assert depth.dtype == np.float32 and np.isinf(depth[ids == 0]).all()
        assert np.isfinite(depth[ids == 1]).all() and (ids == 1).sum() > 50
    assert main([*argv[:3], str(tmp_path / "c"), *argv[4:8], "--outputs", "depth:png8"]) == 2
