"""sRGB encoding, atomic image writes, heatmaps and grids (glshade.imaging.image)."""

from __future__ import annotations

import io
import os

import numpy as np
import pytest
from PIL import Image

from glshade.errors import GlshadeError, SceneError
from glshade.imaging import png
from glshade.imaging.image import (
    COLORMAPS,
    colorbar,
    grid,
    heatmap,
    linear_to_srgb,
    png_bytes,
    save_image,
    save_npy,
    save_png,
    srgb_to_linear,
    to_uint8,
)


def _random_rgba(h=7, w=5, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.1, 1.1, size=(h, w, 4)).astype(np.float32)


# --- the sRGB curve ---------------------------------------------------------------------


def test_srgb_known_points():
    assert linear_to_srgb(0.5) == pytest.approx(0.735357, abs=1e-6)
    assert linear_to_srgb(0.0031308) == pytest.approx(0.04045, abs=1e-6)
    assert srgb_to_linear(0.04045) == pytest.approx(0.0031308, abs=1e-7)
    assert srgb_to_linear(0.735357) == pytest.approx(0.5, abs=1e-6)
    assert linear_to_srgb(0.0) == 0.0 and linear_to_srgb(1.0) == pytest.approx(1.0, abs=1e-15)
    assert linear_to_srgb(0.001) == pytest.approx(0.01292, abs=1e-12)  # the linear segment
    assert linear_to_srgb(0.2) == pytest.approx(1.055 * 0.2 ** (1 / 2.4) - 0.055, abs=1e-15)


def test_srgb_is_continuous_at_the_boundary():
    below = np.nextafter(0.0031308, 0.0)
    above = np.nextafter(0.0031308, 1.0)
    assert abs(linear_to_srgb(above) - linear_to_srgb(below)) < 1e-7


def test_srgb_round_trip():
    x = np.linspace(0.0, 1.0, 10001)
    assert np.max(np.abs(srgb_to_linear(linear_to_srgb(x)) - x)) < 1e-6
    assert np.max(np.abs(linear_to_srgb(srgb_to_linear(x)) - x)) < 1e-6


def test_srgb_keeps_float32_and_shape():
    x = np.full((2, 3, 4), 0.5, dtype=np.float32)
    y = linear_to_srgb(x)
    assert y.dtype == np.float32 and y.shape == (2, 3, 4)
    assert srgb_to_linear(np.array([0, 1])).dtype == np.float64


# --- 8-bit ------------------------------------------------------------------------------


def test_to_uint8_linear_half_is_128():
    img = np.full((1, 1, 4), 0.5)
    assert to_uint8(img, "linear").tolist() == [[[128, 128, 128, 128]]]


def test_to_uint8_srgb_encodes_colour_not_alpha():
    img = np.full((1, 1, 4), 0.5)
    # floor(0.735357 * 255 + 0.5) = floor(188.02) = 188; alpha stays linear: 128.
    assert to_uint8(img).tolist() == [[[188, 188, 188, 128]]]


def test_to_uint8_rounds_half_up_and_clips():
    k = np.arange(255)
    row = np.stack([(k + 0.5) / 255] * 4, axis=-1)[None]
    assert np.array_equal(to_uint8(row, "linear")[0, :, 0], k + 1)
    img = np.array([[[-1.0, 2.0, np.nan, np.inf]]])
    assert to_uint8(img, "linear").tolist() == [[[0, 255, 0, 255]]]


def test_to_uint8_rejects_bad_input():
    with pytest.raises(SceneError, match="encoding = 'gamma'"):
        to_uint8(np.zeros((2, 2, 4)), "gamma")
    with pytest.raises(SceneError, match=r"shape \(h, w\)"):
        to_uint8(np.zeros((2, 2, 5)))
    with pytest.raises(SceneError, match="numeric"):
        to_uint8(np.array([["a"]]))


# --- writing ----------------------------------------------------------------------------


@pytest.mark.parametrize("encoding", ["srgb", "linear"])
def test_png_reads_back_as_to_uint8(tmp_path, encoding):
    img = _random_rgba()
    path = save_png(tmp_path / "a.png", img, encoding)
    with Image.open(path) as im:
        assert im.mode == "RGBA"
        back = np.asarray(im)
    assert back.shape == (7, 5, 4)
    assert np.array_equal(back, to_uint8(img, encoding))


def test_png_rgb_and_grey(tmp_path):
    rgb = _random_rgba()[..., :3]
    with Image.open(save_png(tmp_path / "rgb.png", rgb)) as im:
        assert im.mode == "RGB" and np.array_equal(np.asarray(im), to_uint8(rgb))
    grey = _random_rgba()[..., 0]
    with Image.open(save_png(tmp_path / "g.png", grey)) as im:
        assert im.mode == "L" and np.array_equal(np.asarray(im), to_uint8(grey)[..., 0])


def test_png_bytes_decode_to_to_uint8():
    img = _random_rgba(seed=3)
    data = png_bytes(img)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(io.BytesIO(data)) as im:
        assert np.array_equal(np.asarray(im), to_uint8(img))


def _zlib_level(path) -> int:
    """FLEVEL of a PNG's zlib stream (RFC 1950: 0 for zlib levels 0-1, 1 for 2-5, 2 for
    6, 3 for 7-9), from the header of its first IDAT chunk."""
    data = open(path, "rb").read()
    i = data.index(b"IDAT") + 4
    assert data[i] & 0x0F == 8  # deflate
    return data[i + 1] >> 6


def test_pngs_are_written_at_level_1_unless_told(tmp_path):
    from glshade.imaging.outputs_io import write_outputs
    from glshade.imaging.save import DEFAULT_COMPRESSION

    assert DEFAULT_COMPRESSION == 1
    img = _random_rgba(h=64, w=64)
    assert _zlib_level(save_png(tmp_path / "a.png", img)) == 0
    assert _zlib_level(save_png(tmp_path / "b.png", img, compression=9)) == 3
    assert _zlib_level(save_png(tmp_path / "c.png", img, compression=6)) == 2

    class Result:  # what write_outputs reads of a render
        color8 = None

        def output(self, name):
            return img if name == "color" else np.linspace(1.0, 2.0, 64 * 64).reshape(64, 64)

    specs = (("color", None), ("depth", None))
    for level, flevel in ((None, 0), (9, 3)):
        files = write_outputs(Result(), tmp_path / f"o{level}.png", specs, compression=level)
        assert [_zlib_level(files[n]) for n in ("color", "depth")] == [flevel, flevel]
        with Image.open(files["depth"]) as im:  # 16-bit depth, millimetres
            assert np.asarray(im)[0, 0] == 1000 and np.asarray(im)[-1, -1] == 2000


def test_save_image_by_extension(tmp_path):
    img = _random_rgba(seed=1)
    save_image(tmp_path / "a.npy", img)
    back = np.load(tmp_path / "a.npy")
    assert back.dtype == np.float32 and np.array_equal(back, img)
    save_image(tmp_path / "b.PNG", img, "linear")
    with Image.open(tmp_path / "b.PNG") as im:
        assert np.array_equal(np.asarray(im), to_uint8(img, "linear"))
    with pytest.raises(SceneError, match=r"extension '\.jpg'; use one of: \.png, \.npy"):
        save_image(tmp_path / "c.jpg", img)
    assert sorted(os.listdir(tmp_path)) == ["a.npy", "b.PNG"]


def test_save_creates_missing_parents(tmp_path):
    path = tmp_path / "x" / "y" / "a.png"
    save_png(path, _random_rgba())
    assert path.is_file()


def test_unwritable_destination_is_a_glshade_error(tmp_path):
    (tmp_path / "file").write_text("not a directory")
    with pytest.raises(GlshadeError, match="file") as info:
        save_png(tmp_path / "file" / "a.png", _random_rgba())
    assert str(tmp_path / "file") in str(info.value)
    (tmp_path / "dir.png").mkdir()
    with pytest.raises(GlshadeError, match="cannot write"):
        save_png(tmp_path / "dir.png", _random_rgba())
    assert sorted(os.listdir(tmp_path)) == ["dir.png", "file"]
    assert os.listdir(tmp_path / "dir.png") == []


def test_failed_write_leaves_nothing_and_keeps_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "a.png"
    target.write_bytes(b"old")

    def broken_encode(pixels, level):  # runs with the temporary file open
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(png, "encode", broken_encode)
    with pytest.raises(RuntimeError, match="disk on fire"):
        save_png(target, _random_rgba())
    with pytest.raises(RuntimeError, match="disk on fire"):
        save_png(tmp_path / "new.png", _random_rgba())
    assert os.listdir(tmp_path) == ["a.png"]
    assert target.read_bytes() == b"old"


def test_failed_replace_removes_the_temporary(tmp_path, monkeypatch):
    def broken_replace(src, dst):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(GlshadeError, match="cannot write .*a.npy: Permission denied"):
        save_npy(tmp_path / "a.npy", np.zeros(3))
    assert os.listdir(tmp_path) == []


def test_object_array_is_refused_before_writing(tmp_path):
    with pytest.raises(SceneError, match="dtype object"):
        save_npy(tmp_path / "a.npy", np.array([None, 1], dtype=object))
    assert os.listdir(tmp_path) == []


def test_written_file_is_not_private(tmp_path):
    path = save_npy(tmp_path / "a.npy", np.zeros(2))
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


# --- heatmaps ---------------------------------------------------------------------------


@pytest.mark.parametrize("cmap", sorted(COLORMAPS))
def test_heatmap_ends_are_the_first_and_last_colours(cmap):
    keys = COLORMAPS[cmap]
    zero = heatmap(np.zeros((2, 3)), vmax=2.0, cmap=cmap)
    top = heatmap(np.full((2, 3), 2.0), vmax=2.0, cmap=cmap)
    assert zero.dtype == np.float32 and zero.shape == (2, 3, 4)
    assert np.allclose(zero[..., :3], srgb_to_linear(keys[0]), atol=1e-7)
    assert np.allclose(top[..., :3], srgb_to_linear(keys[-1]), atol=1e-7)
    assert np.all(zero[..., 3] == 1.0)
    # Saved as sRGB, they are the colormap's published colours.
    assert np.array_equal(to_uint8(top)[0, 0, :3], np.floor(keys[-1] * 255 + 0.5))


def test_heatmap_uses_abs_clips_and_interpolates_keys():
    keys = COLORMAPS["inferno"]
    v = np.array([[-1.0, 5.0, 1.0 / 15.0, 0.5 / 15.0]])
    out = heatmap(v, vmax=1.0)
    assert np.allclose(out[0, 0, :3], srgb_to_linear(keys[-1]), atol=1e-7)
    assert np.allclose(out[0, 1, :3], srgb_to_linear(keys[-1]), atol=1e-7)
    assert np.allclose(out[0, 2, :3], srgb_to_linear(keys[1]), atol=1e-6)
    assert np.allclose(out[0, 3, :3], srgb_to_linear((keys[0] + keys[1]) / 2), atol=1e-6)


def test_heatmap_default_vmax_is_the_largest_valid_value():
    v = np.array([[0.0, 3.0, 100.0]])
    mask = np.array([[True, True, False]])
    out = heatmap(v, mask=mask)
    assert np.allclose(out[0, 1, :3], srgb_to_linear(COLORMAPS["inferno"][-1]), atol=1e-7)
    assert out[0, 2].tolist() == [0.0, 0.0, 0.0, 0.0]


def test_heatmap_background_for_nan_mask_and_masked_arrays():
    v = np.ma.masked_array([[1.0, np.nan, 0.5, 0.2]], mask=[[False, False, True, False]])
    grey = (0.2, 0.2, 0.2, 1.0)
    out = heatmap(v, vmax=1.0, mask=np.array([[True, True, True, False]]), background=grey)
    assert np.allclose(out[0, 1:], grey)
    assert out[0, 0, 3] == 1.0 and not np.allclose(out[0, 0], grey)
    assert np.all(np.isfinite(heatmap(np.full((2, 2), np.nan))))


def test_heatmap_rejects_bad_arguments():
    with pytest.raises(SceneError, match="vmax = 0"):
        heatmap(np.zeros((2, 2)), vmax=0)
    with pytest.raises(SceneError, match="cmap = 'jet'"):
        heatmap(np.zeros((2, 2)), cmap="jet")
    with pytest.raises(SceneError, match="mask has shape"):
        heatmap(np.zeros((2, 2)), mask=np.ones((3, 2), bool))


def test_colorbar_top_is_vmax():
    bar = colorbar(16, 4)
    assert bar.shape == (16, 4, 4) and bar.dtype == np.float32
    assert np.allclose(bar[0, :, :3], srgb_to_linear(COLORMAPS["inferno"][-1]), atol=1e-7)
    assert np.allclose(bar[-1, :, :3], srgb_to_linear(COLORMAPS["inferno"][0]), atol=1e-7)


# --- grids ------------------------------------------------------------------------------


def _tiles(n, h=10, w=12):
    return [
        np.concatenate([np.full((h, w, 3), (i + 1) / (n + 1)), np.ones((h, w, 1))], -1)
        for i in range(n)
    ]


def test_grid_layout_and_tile_placement():
    tiles = _tiles(5)
    out = grid(tiles, [f"t{i}" for i in range(5)], ncols=3, padding=4, label_height=18)
    # W = 4 + 3 * (12 + 4) = 52, H = 4 + 2 * (18 + 10 + 4) = 68
    assert out.shape == (68, 52, 4) and out.dtype == np.float32
    for i, tile in enumerate(tiles):
        r, c = divmod(i, 3)
        x0, y0 = 4 + c * 16, 4 + r * 32 + 18
        assert np.allclose(out[y0 : y0 + 10, x0 : x0 + 12], tile, atol=1e-6)
    # The empty sixth cell and the gaps are the background, exactly as it encodes.
    bg8 = to_uint8(np.array([[[0.12, 0.12, 0.12, 1.0]]]))[0, 0]
    enc = to_uint8(out)
    assert np.all(enc[4 + 32 + 18 :, 4 + 2 * 16 :] == bg8)
    assert np.all(enc[:4] == bg8) and np.all(enc[:, :4] == bg8)


def test_grid_without_labels_and_default_single_row():
    out = grid(_tiles(3), padding=2)
    assert out.shape == (2 + 10 + 2, 2 + 3 * (12 + 2), 4)


def test_labels_change_pixels_only_in_the_label_band():
    tiles = _tiles(2, w=60)
    blank = to_uint8(grid(tiles, ["", ""], ncols=2))
    named = to_uint8(grid(tiles, ["phong", "lee-jen"], ncols=2))
    diff = np.any(blank != named, axis=-1)
    band = np.zeros_like(diff)
    band[4 : 4 + 18] = True
    assert diff[band].sum() > 20
    assert not diff[~band].any()
    # The text is white: each band has pixels far brighter than the background (97).
    for x0 in (4, 4 + 64):
        assert named[4 : 4 + 18, x0 : x0 + 60, :3].min(axis=-1).max() >= 200


def test_grid_composites_alpha_over_the_background():
    tile = np.zeros((10, 12, 4))
    tile[:, :6] = (1.0, 0.0, 0.0, 0.0)  # transparent: background shows
    tile[:, 6:] = (1.0, 0.0, 0.0, 0.5)  # half: straight-alpha mix in linear light
    out = grid([tile], background=(0.2, 0.2, 0.2, 1.0), padding=4)
    bg = srgb_to_linear(to_uint8(np.array([[[0.2, 0.2, 0.2, 1.0]]]))[0, 0, :3] / 255.0)
    assert np.allclose(out[4:14, 4:10, :3], bg, atol=1e-6)
    assert np.allclose(out[4:14, 10:16, :3], 0.5 * np.array([1.0, 0, 0]) + 0.5 * bg, atol=1e-6)
    assert np.allclose(out[..., 3], 1.0)


def test_grid_row_titles_add_a_column():
    tiles = _tiles(4)
    plain = grid(tiles, ["a", "b", "c", "d"], ncols=2)
    titled = grid(tiles, ["a", "b", "c", "d"], ncols=2, row_titles=["flat", "walia-singh"])
    assert titled.shape[0] == plain.shape[0] and titled.shape[1] > plain.shape[1]
    extra = titled.shape[1] - plain.shape[1]
    assert np.array_equal(titled[:, extra:], plain)
    assert to_uint8(titled)[:, :extra, :3].min(axis=-1).max() >= 200


def test_grid_rejects_mismatched_input():
    with pytest.raises(SceneError, match="grid image 1 has shape"):
        grid([np.zeros((4, 4, 4)), np.zeros((5, 4, 4))])
    with pytest.raises(SceneError, match="2 images but 1 labels"):
        grid(_tiles(2), ["a"])
    with pytest.raises(SceneError, match="ncols = 0"):
        grid(_tiles(2), ncols=0)
    with pytest.raises(SceneError, match="at least one"):
        grid([])


def test_remove_temporaries_takes_only_the_outputs_own_leftovers(tmp_path):
    from glshade.files import _temp_name, remove_temporaries

    out = tmp_path / "sphere_v008.png"
    mine = [
        tmp_path / _temp_name("sphere_v008.png"),
        tmp_path / _temp_name("sphere_v008_depth.png"),
    ]
    long_out = tmp_path / ("x" * 250 + ".png")
    cut = tmp_path / _temp_name(long_out.name)  # the name was cut to fit 255 bytes
    others = [
        tmp_path / _temp_name("sphere_v009.png"),  # another job's write
        tmp_path / ".sphere_v008.png.notes.tmp",  # not an 8-hex tag
        tmp_path / "sphere_v008.png",  # the output itself
    ]
    for p in [*mine, cut, *others]:
        p.write_bytes(b"x")
    removed = remove_temporaries([out, long_out])
    assert sorted(removed) == sorted([*mine, cut])
    assert all(p.exists() for p in others) and not any(p.exists() for p in [*mine, cut])


@pytest.mark.parametrize("name", sorted(COLORMAPS))
def test_colormap_keys_are_matplotlibs_published_colours(name):
    # 16 keys evenly spaced over matplotlib's 256-entry list: entries 0, 17, ..., 255
    mpl = pytest.importorskip("matplotlib", reason="matplotlib (the bench extra) not installed")
    table = np.asarray(mpl.colormaps[name].colors, dtype=np.float64)
    assert table.shape == (256, 3)
    np.testing.assert_array_equal(COLORMAPS[name], table[17 * np.arange(16)])


@pytest.mark.subprocess
@pytest.mark.skipif(not hasattr(os, "O_TMPFILE"), reason="no unnamed files on this system")
def test_a_process_killed_while_writing_leaves_no_file(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    # the write puts its bytes in, says so, then waits to be killed (SIGKILL: no handler
    # can remove a named temporary; an unnamed file goes with the process)
    code = (
        "import sys, time, pathlib\n"
        "from glshade.files import atomic_write\n"
        "def write(f):\n"
        "    f.write(b'x' * 100000); f.flush()\n"
        "    pathlib.Path(sys.argv[2]).write_text('writing')\n"
        "    time.sleep(60)\n"
        "atomic_write(sys.argv[1], write)\n"
    )
    out, flag = tmp_path / "out" / "a.png", tmp_path / "flag"
    p = subprocess.Popen([sys.executable, "-c", code, str(out), str(flag)])
    try:
        deadline = time.monotonic() + 60
        while not flag.exists():
            assert p.poll() is None and time.monotonic() < deadline, "the writer never started"
            time.sleep(0.05)
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert os.listdir(tmp_path / "out") == []  # neither the output nor a temporary


def test_a_folder_removed_while_a_file_is_written_into_it_is_made_again(tmp_path):
    from glshade.files import atomic_write

    # an unnamed temporary leaves its folder empty while the bytes go in: another process
    # tidying empty folders (the test plugin's failure folder, under xdist) may remove it
    folder = tmp_path / "failures"

    def write(f):
        f.write(b"png bytes")
        if folder.is_dir() and not any(folder.iterdir()):
            folder.rmdir()  # as the other process would

    out = atomic_write(folder / "a.png", write)
    assert out.read_bytes() == b"png bytes" and os.listdir(folder) == ["a.png"]


def _png_rows(data: bytes) -> tuple[bytes, np.ndarray]:
    """The IHDR fields and the inflated rows (filter byte first) of a PNG."""
    import zlib

    chunks, i = {}, 8
    while i < len(data):
        n = int.from_bytes(data[i : i + 4], "big")
        kind, body = data[i + 4 : i + 8], data[i + 8 : i + 8 + n]
        crc = int.from_bytes(data[i + 8 + n : i + 12 + n], "big")
        assert crc == zlib.crc32(kind + body)
        chunks.setdefault(kind, []).append(body)
        i += 12 + n
    assert list(chunks) == [b"IHDR", b"IDAT", b"IEND"]
    h = int.from_bytes(chunks[b"IHDR"][0][4:8], "big")
    raw = np.frombuffer(zlib.decompress(b"".join(chunks[b"IDAT"])), np.uint8)
    return chunks[b"IHDR"][0], raw.reshape(h, -1)


@pytest.mark.parametrize(
    "shape, dtype, mode",
    [
        ((1, 1), np.uint8, "L"),
        ((7, 5, 1), np.uint8, "L"),
        ((6, 9, 2), np.uint8, "LA"),
        ((33, 17, 3), np.uint8, "RGB"),
        ((40, 11, 4), np.uint8, "RGBA"),
        ((13, 21), np.uint16, "I;16B"),
        ((5, 8), np.dtype(">u2"), "I;16B"),
    ],
)
@pytest.mark.parametrize("level", [0, 1, 9])
def test_png_encode_round_trips_through_pillow(shape, dtype, mode, level):
    rng = np.random.default_rng(level + len(shape))
    top = np.iinfo(dtype).max
    a = rng.integers(0, top + 1, size=shape, dtype=np.dtype(dtype).newbyteorder("=")).astype(dtype)
    a[0, 0] = top  # both ends of the range
    a[-1, -1] = 0
    data = png.encode(a, level)
    with Image.open(io.BytesIO(data)) as im:
        im.load()
        got = np.asarray(im)
        assert im.mode in (mode, "I;16")
    want = a[:, :, 0] if a.ndim == 3 and a.shape[2] == 1 else a
    assert got.shape == want.shape and np.array_equal(got.astype(np.int64), want)
    header, rows = _png_rows(data)
    assert header[8] == 8 * np.dtype(dtype).itemsize
    assert header[9] == {1: 0, 2: 4, 3: 2, 4: 6}[a.shape[2] if a.ndim == 3 else 1]
    assert (rows[:, 0] == 2).all()  # every row "Up": its bytes less the row above's
    flat = np.ascontiguousarray(want, dtype=np.dtype(dtype).newbyteorder(">"))
    flat = flat.view(np.uint8).reshape(shape[0], -1)
    above = np.vstack([np.zeros_like(flat[:1]), flat[:-1]])
    assert np.array_equal(rows[:, 1:], flat - above)  # uint8: modulo 256, as PNG says


@pytest.mark.parametrize("kind", ["rgb8", "grey16", "flipped view"])
def test_png_encode_in_blocks_is_the_same_image(monkeypatch, kind):
    rng = np.random.default_rng(5)
    if kind == "grey16":  # 2 bytes a sample, byte-swapped block by block
        a = rng.integers(0, 65536, size=(50, 20), dtype=np.uint16)
    else:
        a = rng.integers(0, 256, size=(50, 13, 3), dtype=np.uint8)
        if kind == "flipped view":  # not contiguous: each block copied on its own
            a = a[::-1, ::-1]
    whole = png.encode(np.ascontiguousarray(a), 1)
    monkeypatch.setattr(png, "BLOCK_BYTES", 100)  # 2 rows of 40 bytes a block: 25 blocks
    blocks = png.encode(a, 1)
    assert _png_rows(blocks)[1].tobytes() == _png_rows(whole)[1].tobytes()
    with Image.open(io.BytesIO(blocks)) as im:
        assert np.array_equal(np.asarray(im).astype(np.int64), a)


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((4, 4), np.float32),
        np.zeros((4, 4, 5), np.uint8),
        np.zeros((0, 4), np.uint8),
        np.zeros(4, np.uint8),
    ],
)
def test_png_encode_refuses_what_a_png_cannot_hold(bad):
    with pytest.raises(SceneError, match="PNG"):
        png.encode(bad, 1)
