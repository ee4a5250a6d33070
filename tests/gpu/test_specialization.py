"""Issue: simulate only the effects a scene calls for (shader variants, setup, culling)."""

import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin
from glshade.geometry import setup
from glshade.gpu.preprocess import specialize
from glshade.gpu.renderer import PROGRAM
from glshade.gpu.shaders import program_sources
from glshade.methods import variant as variant_mod

ORTHO = Camera("orthographic", eye=(0, 0, 4), target=(0, 0, 0), up=(0, 1, 0), height=2.5)
SPECULAR_WORDS = ("u_specular", "u_shininess", "spec_pow", "u_lut", "SPECULAR_LUT")


ONE_LIGHT = (Light(),)


def _scene(material, method="walia-singh", camera=ORTHO, lights=ONE_LIGHT, **render):
    return Scene(
        (SceneMesh(builtin("sphere"), material=material),),
        lights,
        camera,
        RenderSettings(method=method, size=(64, 64), samples=0, **render),
    )


MATTE = Material(specular=0.0)
SHINY = Material(specular=0.6, shininess=30)


@pytest.mark.parametrize("method", ["flat", "gouraud", "phong", "lee-jen", "walia-singh"])
def test_matte_scene_compiles_no_specular_path(glshade_gl, method):
    res = glshade_gl.render(_scene(MATTE, method))
    defines = res.info["draws"][0]["defines"]
    assert "SPECULAR" not in defines and "HIGHLIGHT_CULL" not in defines
    for stage, text in program_sources(PROGRAM, defines).items():
        active = "\n".join(ln.split("//")[0] for ln in specialize(text).splitlines())
        for word in SPECULAR_WORDS:
            assert word not in active, f"{word} in the {stage} of a matte {method} scene"
    prog = glshade_gl.programs.get(PROGRAM, defines)
    members = list(prog)
    assert not any("specular" in m or "shininess" in m or "lut" in m for m in members)
    assert "u_color" in members
    # and the shiny variant does carry them, so the assertion above can fail
    shiny = glshade_gl.render(_scene(SHINY, method)).info["draws"][0]["defines"]
    assert "u_specular" in list(glshade_gl.programs.get(PROGRAM, shiny))


def test_matte_walia_singh_stores_and_uploads_no_specular_controls(glshade_gl):
    matte = glshade_gl.render(_scene(MATTE)).info["draws"][0]
    shiny = glshade_gl.render(_scene(SHINY)).info["draws"][0]
    assert matte["defines"]["WALIA_STRIDE"] == 6 and shiny["defines"]["WALIA_STRIDE"] == 12
    # one record per triangle, rounded up to 3 words: 6 floats -> 2 vec4 + flags = 9 words
    # = 36 B; 12 floats -> 3 vec4 + flags = 13 words -> 15 words = 60 B
    assert matte["bytes_per_triangle"]["shading"] == 36
    assert shiny["bytes_per_triangle"]["shading"] == 60


def test_matte_setup_computes_no_specular_samples():
    from glshade.scene.camera import resolve

    scene = _scene(MATTE)
    frame = resolve(ORTHO, scene.bounds, (64, 64))
    item = scene.meshes[0]
    var = variant_mod.choose_variant(scene.render, scene.lights, item.material, frame)
    assert not var.specular and var.tri_floats == 6
    geom = setup.geometry(item, np.zeros(3), True)
    shade = setup.shading(var, geom, scene.lights, item.material, frame, np.zeros(3))
    assert shade.tri.shape == (len(geom.triangles), 6)
    assert "highlight_culled" not in shade.stats


def test_directional_light_and_orthographic_camera_compute_no_per_keypoint_l_or_v(monkeypatch):
    from glshade.geometry import keypoints
    from glshade.scene.camera import resolve

    calls = []
    real = keypoints.keypoint_positions
    monkeypatch.setattr(keypoints, "keypoint_positions", lambda t: calls.append(1) or real(t))
    from glshade.methods import walia_singh

    real_eye = walia_singh.eye_blocks  # a perspective eye's V, per keypoint, once per eye
    monkeypatch.setattr(walia_singh, "eye_blocks", lambda *a: calls.append(1) or real_eye(*a))
    for camera, lights, expect in (
        (ORTHO, (Light(),), 0),
        (Camera(eye=(0, 0, 4)), (Light(),), 1),  # perspective: V per keypoint
        (ORTHO, (Light("point", position=(1, 2, 3)),), 1),
    ):  # point: L per keypoint
        scene = _scene(SHINY, camera=camera, lights=lights)
        frame = resolve(camera, scene.bounds, (64, 64))
        item = scene.meshes[0]
        var = variant_mod.choose_variant(scene.render, lights, item.material, frame)
        geom = setup.geometry(item, np.zeros(3), True)
        calls.clear()
        setup.shading(var, geom, lights, item.material, frame, np.zeros(3))
        assert len(calls) == expect


def test_orthographic_variant_has_no_eye_uniform(glshade_gl):
    ortho = glshade_gl.render(_scene(SHINY, "phong")).info["draws"][0]["defines"]
    persp = glshade_gl.render(_scene(SHINY, "phong", camera=Camera(eye=(0, 0, 4)))).info["draws"][
        0
    ]["defines"]
    assert "FINITE_VIEWER" not in ortho and "FINITE_VIEWER" in persp
    assert "u_eye" not in list(glshade_gl.programs.get(PROGRAM, ortho))
    assert "u_eye" in list(glshade_gl.programs.get(PROGRAM, persp))


@pytest.mark.parametrize("method", ["flat", "gouraud", "phong", "lee-jen", "walia-singh"])
def test_ks_zero_renders_identical_to_specular_compiled_in_with_ks_zero(glshade_gl, method):
    scene = _scene(MATTE, method)
    plain = glshade_gl.render(scene)
    forced = glshade_gl.render(scene, variant_overrides={"specular": True})
    assert "SPECULAR" in forced.info["draws"][0]["defines"]
    assert "SPECULAR" not in plain.info["draws"][0]["defines"]
    assert np.array_equal(plain.color, forced.color)


def test_diffuse_culling_is_exact(glshade_gl):
    lights = (Light(direction=(-1, -1, -1)), Light(direction=(1, 0.3, -0.2), intensity=0.5))
    scene = _scene(SHINY, lights=lights)
    culled = glshade_gl.render(scene, explain=True)
    plain = glshade_gl.render(scene.with_render(diffuse_culling=False))
    assert max(culled.info["pixels"]["diffuse_culled"]) > 0.05
    assert np.array_equal(culled.color, plain.color)


def test_programs_are_cached_by_their_defines(glshade_gl):
    cache = glshade_gl.programs
    scene = _scene(SHINY, lights=(Light(direction=(0.3, -1, -1)),))
    glshade_gl.render(scene)
    n = len(cache)
    glshade_gl.render(scene)
    glshade_gl.render(_scene(Material(specular=0.9, shininess=5), lights=scene.lights))
    assert len(cache) == n  # same defines: uniforms differ, the program does not
    glshade_gl.render(scene.with_render(barycentrics="screen"))
    assert len(cache) == n + 1


def test_explain_reports_effects_layout_and_culled_shares(glshade_gl):
    res = glshade_gl.render(
        _scene(SHINY, lights=(Light(), Light("point", position=(2, 2, 2)))), explain=True
    )
    text = res.explain()
    assert "highlight culling" in text and "1 directional + 1 point" in text
    assert "B per triangle" in text and "pixels culled (highlight): light 0" in text
    px = res.info["pixels"]
    assert px["covered"] == int(res.mask.sum())
    assert all(0.0 <= s <= 1.0 for s in px["highlight_culled"])
