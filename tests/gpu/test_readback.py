"""8-bit colour read-back (glshade.gpu.readback): the GPU's bytes against the CPU table,
the API, and the writers (render, batch) that pick it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import cli
from PIL import Image

import glshade
from glshade.errors import GlshadeError, RenderError
from glshade.gpu.readback import COLOR_READS
from glshade.gpu.renderer import Renderer
from glshade.imaging.encode import tables
from glshade.imaging.image import linear_to_srgb, save_png, to_uint8
from glshade.imaging.outputs_io import color_read, parse_specs, save_color, write_outputs
from glshade.scene.model import Light
from glshade.testing import GLObjectTracker, renderer_cache_sizes, renderer_cached_objects
from glshade.tools.cli import main

SPHERE = "builtin:sphere:segments=24,rings=8"


def _hard_values() -> np.ndarray:
    """Every float where an 8-bit value steps (both curves), the float just below each,
    the specials (NaN, +-inf, -0, below 0, above 1) and random values, as float32."""
    f32 = np.dtype(np.float32)
    thr = np.concatenate([tables(linear_to_srgb, f32)[0][:-1], tables(None, f32)[0][:-1]])
    below = np.nextafter(thr, np.float32(-np.inf))
    special = np.array([np.nan, np.inf, -np.inf, -0.0, 0.0, -1e-30, -3.0, 1.0, 1.0 + 1e-7, 7.0])
    bins = np.arange(4097, dtype=np.float32) / 4096  # bin edges, and the floats beside them
    rng = np.random.default_rng(7)
    randoms = rng.random(20000, dtype=np.float32) ** 2.2
    return np.concatenate(
        [thr, below, special, bins, np.nextafter(bins, np.float32(2)), randoms]
    ).astype(np.float32)


@pytest.mark.parametrize("color", ["srgb8", "linear8"])
def test_gpu_pass_equals_the_cpu_table_on_every_step_and_special_value(glshade_gl, color):
    r = glshade_gl
    values = _hard_values()
    w = 256
    n = -(-values.size // w) * w
    # each value once in every channel (rotated, so each channel sees each value)
    flat = np.resize(values, n)
    img = np.stack([np.roll(flat, k) for k in range(4)], axis=-1).reshape(n // w, w, 4)
    h = img.shape[0]
    tex = r.ctx.texture((w, h), 4, np.ascontiguousarray(img[::-1]).tobytes(), dtype="f4")
    try:
        got = r._readback.encode(tex, (w, h), color)
    finally:
        tex.release()
    want = to_uint8(img, "srgb" if color == "srgb8" else "linear")
    assert got.shape == (h, w, 4) and got.dtype == np.uint8 and got.flags.c_contiguous
    np.testing.assert_array_equal(got, want)  # exact: no pixel one step off
    # it did see both sides of steps and the specials
    assert np.isnan(img).any() and np.isinf(img).any()
    assert len(np.unique(want[..., 0])) == 256 and len(np.unique(want[..., 3])) == 256


def test_the_8bit_read_waits_through_the_gil_free_finish_first(glshade_gl, monkeypatch):
    # moderngl's read holds the GIL while it waits for the pass; the encoder waits through
    # GLContext.finish (glshade.gpu.nogil) between the pass and the read, so the read only
    # copies, and the bytes are the same as a read that waited itself
    r = glshade_gl
    assert r._readback._finish == r.gl.finish
    scene = glshade.from_mesh(glshade.builtin("torus"), size=(64, 48), samples=4)
    calls: list[str] = []
    fbo_read_into = type(r.ctx.detect_framebuffer()).read_into

    def read_into(self, *a, **k):
        calls.append("read")
        return fbo_read_into(self, *a, **k)

    with r.prepare(scene) as p:
        r.draw(p)
        waited = r.read(p, color="srgb8").color8
        monkeypatch.setattr(r._readback, "_finish", lambda: calls.append("finish"))
        monkeypatch.setattr(type(r.ctx.detect_framebuffer()), "read_into", read_into)
        r.draw(p)
        got = r.read(p, color="srgb8").color8
        monkeypatch.setattr(r._readback, "_finish", None)  # the read waits itself
        r.draw(p)
        itself = r.read(p, color="srgb8").color8
    assert calls[:2] == ["finish", "read"] and calls.count("finish") == 1
    np.testing.assert_array_equal(got, waited)
    np.testing.assert_array_equal(itself, waited)
    assert 0 < (waited[..., 3] == 255).mean() < 1


@pytest.mark.parametrize("samples", [0, 4])
@pytest.mark.parametrize(
    ("method", "background"),
    [("phong", (0.0, 0.0, 0.0, 0.0)), ("walia-singh", (0.3, 0.02, 0.9, 0.4))],
)
def test_8bit_read_equals_the_float_read_encoded(glshade_gl, samples, method, background):
    r = glshade_gl
    lights = (
        Light(direction=(-1, -0.4, -1), color=(3.0, 2.5, 2.0)),
        Light(type="point", position=(2.0, 3.0, 4.0), color=(0.5, 0.5, 0.6)),
    )
    scene = glshade.from_mesh(
        glshade.builtin("torus"), size=(101, 67), samples=samples, method=method
    )
    scene = scene.with_render(background=background)
    scene = glshade.Scene(scene.meshes, lights=lights, render=scene.render)
    with r.prepare(scene, outputs="color,depth,id") as p:
        r.draw(p)
        f = r.read(p)
        s8 = r.read(p, color="srgb8")
        l8 = r.read(p, color="linear8")
    assert f.info["readback"] == "float" and s8.info["readback"] == "srgb8"
    assert f.color8 is None and s8.color is None and l8.color is None
    assert s8.color8.shape == (67, 101, 4) and s8.color8.flags.c_contiguous
    np.testing.assert_array_equal(s8.color8, to_uint8(f.color))
    np.testing.assert_array_equal(l8.color8, to_uint8(f.color, "linear"))
    # the image has what could go wrong: clipped highlights, background, partial alpha
    assert (s8.color8[..., :3] == 255).any() and 0 < f.mask.mean() < 1
    is_bg = (f.color == np.float32(background)).all(axis=-1)  # MSAA edges are blends
    assert is_bg.mean() > 0.3 and is_bg[~f.mask].mean() > 0.95
    assert (s8.color8[is_bg] == to_uint8(np.array([[background]]))[0, 0]).all()
    if samples:
        assert np.unique(s8.color8[..., 3]).size > 2  # edges' alpha is averaged
    # everything besides the colour is the same
    np.testing.assert_array_equal(s8.depth, f.depth)
    np.testing.assert_array_equal(s8.outputs["id"], f.outputs["id"])
    np.testing.assert_array_equal(s8.output("depth"), f.output("depth"))
    assert repr(s8) == repr(f)


@pytest.mark.parametrize("method", ["phong", "walia-singh"])
@pytest.mark.parametrize("outputs", ["color,depth", "color,depth,id,normal"])
def test_the_8bit_pass_resolving_the_samples_equals_the_blit(glshade_gl, method, outputs):
    # draw(resolve=False) with MSAA and a data pass: the 8-bit pass averages the samples
    # itself on llvmpipe; the bytes are those of the blit's resolve, and a float read
    # after it still resolves first
    r = glshade_gl
    lights = (
        Light(direction=(-1, -0.4, -1), color=(3.0, 2.5, 2.0)),
        Light(type="point", position=(2.0, 3.0, 4.0), color=(0.5, 0.5, 0.6)),
    )
    base = glshade.from_mesh(glshade.builtin("torus"), size=(101, 67), samples=4, method=method)
    base = base.with_render(background=(0.3, 0.02, 0.9, 0.4))
    scene = glshade.Scene(base.meshes, lights=lights, render=base.render)
    with r.prepare(scene, outputs=outputs) as p:
        r.draw(p)
        f = r.read(p)
        blit = [r.read(p, color=c) for c in ("srgb8", "linear8")]
        r.draw(p, resolve=False)
        assert r._unresolved is not None  # software rasterizer: left to the 8-bit pass
        fused = [r.read(p, color=c) for c in ("srgb8", "linear8")]
        assert r._unresolved is not None  # 8-bit reads leave the samples as they are
        after = r.read(p)  # a float read resolves
        assert r._unresolved is None
        again = r.read(p, color="srgb8")
    for a, b in zip(blit, fused, strict=True):
        np.testing.assert_array_equal(b.color8, a.color8)
        np.testing.assert_array_equal(b.depth, a.depth)
        for name in a.outputs:
            np.testing.assert_array_equal(b.outputs[name], a.outputs[name])
    np.testing.assert_array_equal(fused[0].color8, to_uint8(f.color))
    np.testing.assert_array_equal(after.color, f.color)
    np.testing.assert_array_equal(again.color8, blit[0].color8)
    # edges were averaged: alpha between the background's and 1
    assert np.unique(fused[0].color8[..., 3]).size > 2


def test_draw_resolves_where_the_8bit_pass_cannot(glshade_gl):
    # colour alone under MSAA: the depth comes from the resolve target, so the blit runs
    r = glshade_gl
    scene = glshade.from_mesh(glshade.builtin("torus"), size=(48, 40), samples=4)
    with r.prepare(scene) as p:
        r.draw(p)
        want = r.read(p, color="srgb8")
        r.draw(p, resolve=False)
        assert r._unresolved is None
        got = r.read(p, color="srgb8")
    np.testing.assert_array_equal(got.color8, want.color8)
    np.testing.assert_array_equal(got.depth, want.depth)
    assert 0 < got.mask.mean() < 1


def test_8bit_result_refuses_the_float_colour_and_writes_its_bytes(glshade_gl, tmp_path):
    r = glshade_gl
    scene = glshade.from_mesh(glshade.builtin("sphere"), size=(40, 30), samples=4)
    f = r.render(scene)
    s8 = r.render(scene, color="srgb8")
    with pytest.raises(RenderError, match="read with color='float'") as e:
        s8.output("color")
    assert "\n" not in str(e.value)
    for bad in ("srgb", "float32", None):
        with pytest.raises(RenderError, match="use one of: float, srgb8, linear8"):
            r.render(scene, color=bad)
    assert COLOR_READS == ("float", "srgb8", "linear8")
    # result.save, save_color and _repr_png_ write the 8-bit bytes as they are
    s8.save(tmp_path / "a.png")
    save_color(tmp_path / "b.png", s8, compression=1)
    save_png(tmp_path / "c.png", f.color)
    want = np.asarray(Image.open(tmp_path / "c.png"))
    for name in ("a.png", "b.png"):
        np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / name)), want)
    assert s8._repr_png_() == f._repr_png_()
    # the float the 8 bits cannot give: npy, a linear PNG, npz -> one clear refusal
    for path, kw in (("d.npy", {}), ("e.png", {"encoding": "linear"})):
        with pytest.raises(GlshadeError, match="not read back"):
            save_color(tmp_path / path, s8, **kw)
    with pytest.raises(GlshadeError, match="not read back"):
        write_outputs(s8, tmp_path / "f.npz", parse_specs("color,depth"))
    assert not (tmp_path / "d.npy").exists() and not (tmp_path / "f.npz").exists()


@pytest.mark.parametrize(
    ("path", "specs", "encoding", "want"),
    [
        ("out.png", "color", "srgb", "srgb8"),
        ("out.png", "color", "linear", "linear8"),
        ("out.png", "color,depth,mask", "srgb", "srgb8"),  # the others have their own targets
        ("out.png", "color:npy", "srgb", "float"),
        ("out.png", "depth", "srgb", "float"),  # no colour file: nothing to gain
        ("out.npy", "color", "srgb", "float"),
        ("out.npz", "color", "srgb", "float"),
        ("out.tif", "color", "srgb", "float"),  # refused later, by the write
        ("out.png", "color", "gamma", "float"),
    ],
)
def test_color_read_picks_8_bits_only_for_an_8bit_png_colour(path, specs, encoding, want):
    assert color_read(path, parse_specs(specs), encoding) == want


def test_8bit_renders_leave_no_gl_objects(glshade_gl):
    r = glshade_gl
    scenes = [
        glshade.from_mesh(glshade.builtin("zigzag"), size=size, samples=samples)
        for size in ((32, 24), (48, 48))
        for samples in (0, 4)
    ]
    for s in scenes:  # warm-up: programs and tables made once (cached on purpose)
        r.render(s, color="srgb8")
        r.render(s, color="linear8")
    caches = renderer_cache_sizes(r)
    with GLObjectTracker(r.ctx) as tracker:
        for i in range(40):
            r.render(scenes[i % len(scenes)], color=("srgb8", "float", "linear8")[i % 3])
        live = tracker.live_objects()
    cached = {id(o) for o in renderer_cached_objects(r)}
    assert [type(o).__name__ for o in live if id(o) not in cached] == []
    assert renderer_cache_sizes(r) == caches
    # a program + VAO per sample count resolved (0: the resolved colour; an earlier test
    # may have made the multisampled one), a table per encoding, the target
    assert 0 in r._readback._progs
    assert caches["readback"] == 2 * len(r._readback._progs) + 2 + 2


def _png(path) -> np.ndarray:
    return np.asarray(Image.open(path))


@pytest.mark.parametrize("samples", ["0", "4"])
def test_batch_pngs_read_as_8_bits_equal_the_float_path(glshade_gl, tmp_path, samples, monkeypatch):
    """Batch views (set_camera between them) written as PNG (8-bit read-back) and as npy
    (float): each PNG is to_uint8 of its npy, byte for byte."""
    reads = []
    read = Renderer.read
    monkeypatch.setattr(
        Renderer, "read", lambda r, p, color="float": reads.append(color) or read(r, p, color)
    )
    png, npy = tmp_path / "png", tmp_path / "npy"
    common = ["--size", "40x30", "--samples", samples, "--workers", "1", "-q", "--views", "3"]
    assert main(["batch", SPHERE, "-o", str(png), *common]) == 0
    assert reads == ["srgb8"] * 3  # --workers 1 renders in this process
    assert main(["batch", SPHERE, "-o", str(npy), *common, "--format", "npy"]) == 0
    assert reads == ["srgb8"] * 3 + ["float"] * 3
    frames = json.loads((npy / "transforms.json").read_text())["frames"]
    assert len(frames) == 3
    for frame in frames:
        name = frame["file_path"]
        want = to_uint8(np.load(npy / name))
        np.testing.assert_array_equal(_png(png / name.replace(".npy", ".png")), want)


@pytest.mark.subprocess
@pytest.mark.slow
def test_render_cli_explains_its_readback_and_writes_the_same_png(glshade_gl, tmp_path):
    args = ["render", "--builtin", "torus", "--size", "48x32", "--explain"]
    p8 = cli(*args, "-o", tmp_path / "a.png")
    assert p8.returncode == 0, p8.stderr
    assert "read-back: colour as 8-bit sRGB RGBA (4 B/px), encoded on the GPU" in p8.stdout
    pf = cli(*args, "-o", tmp_path / "a.npy")
    assert pf.returncode == 0, pf.stderr
    assert "read-back: colour as float RGBA (16 B/px)" in pf.stdout
    np.testing.assert_array_equal(_png(tmp_path / "a.png"), to_uint8(np.load(tmp_path / "a.npy")))
    pl = cli(*args, "-o", tmp_path / "l.png", "--linear", "--outputs", "color,depth")
    assert pl.returncode == 0, pl.stderr
    assert "8-bit linear RGBA" in pl.stdout
    np.testing.assert_array_equal(
        _png(tmp_path / "l.png"), to_uint8(np.load(tmp_path / "a.npy"), "linear")
    )
    assert (tmp_path / "l_depth.png").is_file()
