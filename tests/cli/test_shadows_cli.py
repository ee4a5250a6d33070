"""Shadows on the command line: ``--shadows --ground`` darkens the ground beside the model
and ``--explain`` says per light whether a map was made and why; a lone convex mesh makes
none; a bad ``--shadow-map-size`` is one line naming the key."""

from __future__ import annotations

import numpy as np
from helpers import cli, one_error_line
from PIL import Image

BASE = (
    "--builtin", "icosphere", "--size", "64x64", "--samples", "0",
    "--light", "directional:0.6,-1,0.2", "--eye", "0,4,3", "--target", "0,-0.5,0",
)  # fmt: skip


def test_shadows_on_a_ground_darken_it_and_explain_says_a_map_was_made(tmp_path):
    on, off = tmp_path / "on.png", tmp_path / "off.png"
    p = cli("render", *BASE, "--ground", "--shadows", "--explain", "-o", on)
    assert p.returncode == 0, p.stderr
    assert "light 0 (directional): shadow map made: orthographic map 2048²" in p.stdout
    assert "N_SHADOW=1" in p.stdout
    q = cli("render", *BASE, "--ground", "-o", off)
    assert q.returncode == 0, q.stderr
    a = np.asarray(Image.open(on))[..., :3].astype(int)
    b = np.asarray(Image.open(off))[..., :3].astype(int)
    assert (a <= b).all()  # a shadow only takes light away
    assert ((b - a).sum(axis=-1) > 60).sum() > 30  # the ball's shadow on the ground


def test_a_lone_convex_mesh_makes_no_map_and_explain_says_why(tmp_path):
    p = cli("render", *BASE, "--shadows", "--explain", "-o", tmp_path / "x.png")
    assert p.returncode == 0, p.stderr
    assert "light 0 (directional): no shadow map: the scene is one closed convex mesh" in p.stdout
    assert "N_SHADOW" not in p.stdout


def test_a_bad_shadow_map_size_is_one_line_naming_the_key(tmp_path):
    p = cli("render", *BASE, "--shadow-map-size", "9", "-o", tmp_path / "x.png")
    line = one_error_line(p, "render.shadow_map_size = 9")
    assert "16 to 8192" in line


def test_compare_takes_shadows_too(tmp_path):
    out = tmp_path / "grid.png"
    p = cli(
        "compare", "--builtin", "torus", "--size", "48x48", "--samples", "0",
        "--shadows", "--shadow-map-size", "512", "--methods", "phong,flat", "-o", out,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert out.exists()


def test_batch_renders_shadows_on_a_ground_and_records_them(tmp_path):
    import json

    scene = tmp_path / "ball.toml"
    scene.write_text(
        "[render]\nsize = [48, 48]\nsamples = 0\n[camera]\neye = [0, 4, 3]\n"
        "target = [0, -0.5, 0]\n[[lights]]\ndirection = [0.6, -1, 0.2]\n"
        '[[meshes]]\nbuiltin = "icosphere"\n'
    )
    for name, extra in (("on", ("--shadows", "--shadow-map-size", "1024")), ("off", ())):
        p = cli("batch", scene, "-o", tmp_path / name, "--ground", "-q", *extra)
        assert p.returncode == 0, p.stderr
    (rec,) = [json.loads(x) for x in (tmp_path / "on" / "manifest.jsonl").read_text().splitlines()]
    assert rec["params"]["shadows"] is True and rec["params"]["ground"] is True
    assert rec["params"]["shadow_map_size"] == 1024
    a = np.asarray(Image.open(tmp_path / "on" / "ball.png"))[..., :3].astype(int)
    b = np.asarray(Image.open(tmp_path / "off" / "ball.png"))[..., :3].astype(int)
    assert (a <= b).all() and ((b - a).sum(axis=-1) > 60).sum() > 20
