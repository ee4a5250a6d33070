"""Shading methods as objects: the registry, hybrid and schlick (SPEC §6), and the clear
errors of a method that is wrong (name clash, bad GLSL, no numpy evaluation)."""

import json

import numpy as np
import pytest
from helpers import LIGHTS, ORTHO, PERSP, PHONG_GLSL, SHINY, vertex_coloured_ball

import glshade
from glshade import Material, RenderSettings, Scene, SceneMesh, builtin, cpu
from glshade.errors import RenderError
from glshade.methods import get_method
from glshade.tools.cli import main


def _scene(method, material=SHINY, camera=PERSP, mesh=None, **render):
    mesh = mesh if mesh is not None else builtin("icosphere", level=1)
    settings = RenderSettings(method=method, size=(64, 64), samples=0, **render)
    return Scene((SceneMesh(mesh, material=material),), LIGHTS, camera, settings)


def test_a_registered_method_is_accepted_everywhere_and_renders_as_phong(
    glshade_gl, scratch_method, tmp_path
):
    scratch_method("scratch", PHONG_GLSL, tmp_path=tmp_path)
    assert "scratch" in glshade.ALL_METHODS and "scratch" in glshade.METHODS
    a = glshade_gl.render(_scene("scratch")).color
    b = glshade_gl.render(_scene("phong")).color
    assert np.array_equal(a, b)  # the same GLSL operations as phong's
    toml = tmp_path / "scene.toml"
    toml.write_text('[render]\nmethod = "scratch"\n[[meshes]]\nbuiltin = "sphere"\n')
    assert glshade.load_scene(toml).render.method == "scratch"


# -- errors of a method's own making ------------------------------------------------------


def test_a_glsl_error_names_the_method_and_the_line_of_its_own_file(
    glshade_gl, scratch_method, tmp_path
):
    bad = PHONG_GLSL.replace("normalize(v_n), p)", "normalize(v_n), p) + undefined_thing")
    m = scratch_method("typo", bad, tmp_path=tmp_path)
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene("typo"))
    msg = str(info.value)
    assert msg.startswith("method 'typo' (register_method): GLSL compile failed")
    line = next(i for i, t in enumerate(bad.splitlines(), 1) if "undefined" in t)
    assert f"{m.package}/typo.glsl:{line}(" in msg and "undefined_thing" in msg
    assert "shaders/shade.glsl" not in msg  # every message placed in the right file


def test_a_method_without_numpy_evaluation_renders_and_compares_but_not_in_the_oracle(
    glshade_gl, scratch_method, tmp_path
):
    scratch_method("nonumpy", PHONG_GLSL, evaluate=False, tmp_path=tmp_path)
    with pytest.raises(RenderError, match="'nonumpy' .* has no numpy evaluation"):
        cpu.render(_scene("nonumpy"))
    from glshade.tools.compare import compare

    res = compare(_scene("phong"), ["phong", "nonumpy"], against="phong", renderer=glshade_gl)
    assert res.stats["nonumpy"]["max"] == 0.0  # phong's operations: no difference
    from glshade.tools.methods_info import methods_info

    assert methods_info()["nonumpy"]["numpy_evaluation"] is False


# -- hybrid and schlick (SPEC §6) ---------------------------------------------------------


@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
def test_hybrid_with_ks_zero_is_gouraud_bit_for_bit(glshade_gl, camera):
    matte = Material(color=(0.8, 0.5, 0.3), specular=0.0)
    hybrid = glshade_gl.render(_scene("hybrid", matte, camera)).color
    gouraud = glshade_gl.render(_scene("gouraud", matte, camera)).color
    assert np.array_equal(hybrid, gouraud)


@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
def test_hybrid_is_gouraud_without_ks_plus_phong_without_ka_kd(glshade_gl, camera):
    from dataclasses import replace

    hybrid = glshade_gl.render(_scene("hybrid", SHINY, camera))
    diffuse = glshade_gl.render(_scene("gouraud", replace(SHINY, specular=0.0), camera))
    spec = glshade_gl.render(_scene("phong", replace(SHINY, ambient=0.0, diffuse=0.0), camera))
    both = hybrid.mask
    total = diffuse.color[..., :3] + spec.color[..., :3]
    assert np.array_equal(hybrid.color[both, :3], total[both])  # float32 sums, pixel for pixel
    assert spec.color[both, :3].max() > 0.1  # a highlight to add: the test can fail


def test_schlick_is_phong_without_a_specular_term_and_differs_with_one(glshade_gl):
    matte = Material(specular=0.0)
    assert np.array_equal(
        glshade_gl.render(_scene("schlick", matte)).color,
        glshade_gl.render(_scene("phong", matte)).color,
    )
    a = glshade_gl.render(_scene("schlick")).color
    b = glshade_gl.render(_scene("phong")).color
    assert np.abs(a - b).max() > 0.05  # a broader highlight


def test_schlick_compiles_no_pow_and_no_lookup_table(glshade_gl):
    from glshade.gpu.preprocess import specialize
    from glshade.gpu.shaders import program_sources

    res = glshade_gl.render(_scene("schlick", specular_lut=True))
    defines = res.info["draws"][0]["defines"]
    assert "SPECULAR_LUT" not in defines and defines["METHOD_SPECULAR"]
    frag = specialize(program_sources("shade.glsl", defines)["fragment_shader"])
    assert "pow(" not in frag and "u_shininess * x + x" in frag


# -- the command line ----------------------------------------------------------------------


def test_cli_takes_registered_methods_and_info_lists_them(tmp_path, capsys):
    grid = tmp_path / "grid.png"
    argv = ["compare", "--builtin", "sphere", "--size", "48x48", "--samples", "0"]
    argv += ["--methods", "phong,hybrid,schlick,walia-singh", "--against", "reference"]
    assert main([*argv, "-o", str(grid)]) == 0
    out = capsys.readouterr().out
    assert "hybrid       vs reference" in out and "schlick      vs reference" in out
    assert grid.stat().st_size > 1000
    assert main(["render", "--builtin", "sphere", "--method", "hybrid", "--size", "32x32",
                 "-o", str(tmp_path / "h.png"), "--explain"]) == 0  # fmt: skip
    assert "method hybrid" in capsys.readouterr().out
    assert main(["render", "--builtin", "sphere", "--method", "cubic", "-o", "x.png"]) == 2
    assert "--method = 'cubic' is not allowed; use one of: flat" in capsys.readouterr().err
    assert main(["info", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)["methods"]
    assert info["schlick"]["origin"].startswith("entry point")
    assert info["walia-singh"] == {
        "description": get_method("walia-singh").description,
        "origin": "builtin",
        "glsl": "glshade.methods/walia_singh.glsl",
        "numpy_evaluation": True,
        "lighting_model": "blinn-phong",
        "needs": [],
    }
    assert info["phong"]["needs"] == ["normal"] and info["reference"]["needs"] == ["position"]


def test_dump_shaders_of_a_registered_method_holds_its_glsl(tmp_path, capsys):
    folder = tmp_path / "glsl"
    argv = ["render", "--builtin", "sphere", "--method", "schlick", "--size", "32x32"]
    assert main([*argv, "-o", str(tmp_path / "s.png"), "--dump-shaders", str(folder)]) == 0
    frag = (folder / "draw0-fragment.glsl").read_text()
    assert "float method_specular(float x)" in frag


@pytest.mark.parametrize("method", ["hybrid", "schlick"])
def test_related_methods_take_the_per_pixel_colour_like_the_builtins(glshade_gl, tmp_path, method):
    from glshade.meshes import load_meshes

    path, _ = vertex_coloured_ball(tmp_path)
    (part,) = load_meshes(path)
    scene = Scene((SceneMesh(part, material=SHINY),), LIGHTS, None,
                  RenderSettings(method=method, size=(64, 64), samples=0))  # fmt: skip
    got = glshade_gl.render(scene)
    oracle = cpu.render(scene)
    both = got.mask & oracle.covered & ~oracle.ambiguous
    assert both.sum() > 300
    assert np.abs(got.color[..., :3] - oracle.color[..., :3])[both].max() < 1e-4
    rgb_px = got.color[got.mask][:, :3]
    assert np.ptp(rgb_px[:, 0] - rgb_px[:, 2]) > 0.2  # coloured, not grey
