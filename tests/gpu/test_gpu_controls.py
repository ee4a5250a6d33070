"""``render.controls = "gpu"``: walia-singh's control values formed in the shader from the
six keypoint normals, against the numpy path and the float64 oracle; a relight or camera
move is uniforms only; only what the scene needs is compiled in."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import cli

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin, cpu
from glshade.errors import SceneError
from glshade.methods.walia_singh import WaliaSingh
from glshade.scene.loader import parse_scene

PERSP = Camera(eye=(0.4, 0.3, 4.0), fov=38.0)
ORTHO = Camera("orthographic", eye=(0.4, 0.3, 4.0), height=2.4)
DIR = Light(direction=(-1.0, -0.8, -2.0))
POINT = Light("point", position=(2.0, 2.0, 3.0), color=(0.6, 0.5, 0.4), intensity=0.9)
MANY = tuple(
    Light(direction=(np.cos(a), np.sin(a), -1.5), intensity=0.3) for a in np.linspace(0, 5, 12)
)
CASES = {
    "directional-perspective": ((DIR,), PERSP),
    "directional-orthographic": ((DIR,), ORTHO),
    "point": ((POINT,), PERSP),
    "mixed": ((DIR, POINT, replace(DIR, direction=(1.0, 0.2, -1.0))), PERSP),
    "12-lights": (MANY, PERSP),  # 144 values a triangle: formed per pixel
    # 120 values with point lights: per pixel, with the corners for L and V
    "10-mixed": (
        MANY[:5]
        + tuple(
            replace(POINT, position=(2.0 * np.cos(a), 2.0, 2.0 + np.sin(a)), intensity=0.2)
            for a in np.linspace(0, 3, 5)
        ),
        PERSP,
    ),
}


def _scene(lights, camera, controls="gpu", specular=0.5, size=(64, 64), samples=0, **render):
    mat = Material(color=(0.8, 0.5, 0.3), ambient=0.1, specular=specular, shininess=16.0)
    return Scene(
        (SceneMesh(builtin("icosphere", level=2), material=mat),),
        lights,
        camera,
        RenderSettings(size=size, samples=samples, controls=controls, **render),
    )


def _max_error(gpu, oracle, min_pixels: int = 500) -> float:
    ok = ~oracle.ambiguous
    assert np.array_equal(gpu.mask[ok], oracle.covered[ok]), "coverage differs"
    both = gpu.mask & oracle.covered & ok
    assert both.sum() > min_pixels
    return float(np.abs(gpu.color[..., :3] - oracle.color[..., :3])[both].max())


@pytest.mark.parametrize("specular", [0.5, 0.0], ids=["specular", "matte"])
@pytest.mark.parametrize("case", list(CASES))
def test_gpu_controls_equal_the_numpy_path_and_the_oracle(glshade_gl, case, specular):
    lights, camera = CASES[case]
    scene = _scene(lights, camera, specular=specular)
    gpu = glshade_gl.render(scene)
    numpy_path = glshade_gl.render(replace(scene, render=replace(scene.render, controls="cpu")))
    # float32 cosines in the shader against float64 ones cast to float32: rounding only
    assert np.abs(gpu.color - numpy_path.color).max() < 1e-4
    assert _max_error(gpu, cpu.render(scene)) < 1e-4
    effects = " ".join(gpu.info["draws"][0]["effects"])
    per_pixel = case in ("12-lights", "10-mixed") and specular
    where = "per pixel" if per_pixel else "in the vertex stage"
    assert f"control values formed {where}" in effects


@pytest.mark.parametrize("case", ["mixed", "10-mixed"])
def test_gpu_controls_with_msaa_equal_the_numpy_path(glshade_gl, case):
    lights, camera = CASES[case]
    scene = _scene(lights, camera, samples=4)
    gpu = glshade_gl.render(scene)
    numpy_path = glshade_gl.render(replace(scene, render=replace(scene.render, controls="cpu")))
    assert np.abs(gpu.color - numpy_path.color).max() < 1e-4
    assert np.array_equal(gpu.mask, numpy_path.mask)


def test_values_are_formed_per_pixel_where_corners_outnumber_pixels(glshade_gl):
    """PER_PIXEL_RULE: with two lights or more on a mesh with more corners (3 x 320) than
    the image has pixels, the fragment stage forms the values; the image is the same."""
    from glshade.methods.variant import PER_PIXEL_RULE

    assert PER_PIXEL_RULE == (2, 1.0)
    two = (DIR, replace(DIR, direction=(1.0, 0.2, -1.0)))
    for lights, size, per_pixel in (
        (two, (30, 30), True),  # 960 corners > 900 pixels
        (two, (32, 32), False),  # 960 < 1024
        (two[:1], (30, 30), False),  # one light: at the corners
    ):
        scene = _scene(lights, PERSP, size=size)
        res = glshade_gl.render(scene)
        assert bool(res.info["draws"][0]["defines"].get("SRC_PER_PIXEL")) == per_pixel
        other = glshade_gl.render(scene, variant_overrides={"per_pixel": not per_pixel})
        assert np.abs(res.color - other.color).max() < 1e-5
        assert _max_error(res, cpu.render(scene), min_pixels=300) < 1e-4


def test_only_what_the_scene_needs_goes_up_and_is_compiled(glshade_gl):
    def draw(lights, camera, specular=0.5):
        res = glshade_gl.render(_scene(lights, camera, specular=specular))
        return res.info["draws"][0]

    # directional light, orthographic eye: the six normals only (18 floats -> 5 vec4s)
    d = draw((DIR,), ORTHO)
    assert d["defines"]["SRC_VEC4S"] == 5 and "WALIA_POSITIONS" not in d["defines"]
    assert d["bytes_per_triangle"]["shading"] == 84  # 20 floats in a 21-word record
    # a perspective eye with a highlight needs the keypoint positions: the corners come
    # from the position buffer (SRC_CORNERS), so the records stay the six normals
    d = draw((DIR,), PERSP)
    assert d["defines"]["SRC_VEC4S"] == 5 and d["defines"]["WALIA_POSITIONS"]
    assert d["defines"]["SRC_CORNERS"] and d["bytes_per_triangle"]["shading"] == 84
    assert d["bytes_per_triangle"]["geometry"] == 36  # three 12-byte positions, as before
    # ... a matte one does not, and compiles no specular path
    d = draw((DIR,), PERSP, specular=0.0)
    assert "WALIA_POSITIONS" not in d["defines"] and "SPECULAR" not in d["defines"]
    assert d["defines"]["WALIA_STRIDE"] == 6
    # no flags are uploaded: the vertex stage forms them; and no texture path
    assert "texture" not in d["bytes_per_triangle"] and "TRI_TEXTURE" not in d["defines"]


def test_a_relight_and_a_camera_move_are_uniforms_only(glshade_gl, monkeypatch):
    r = glshade_gl
    scene = _scene((DIR, POINT), PERSP)
    moved_lights = (replace(DIR, direction=(1.0, -0.5, -1.0)), replace(POINT, intensity=0.5))
    moved_camera = Camera(eye=(3.0, 1.5, -2.0), up=(0, 1, 0.1), fov=30.0)
    with r.prepare(scene) as p:
        records = p.draws[0].staging.records.copy()

        def refuse(self, args):
            raise AssertionError("the numpy setup ran on a relight or camera move")

        monkeypatch.setattr(WaliaSingh, "setup", refuse)
        r.relight(p, moved_lights)
        r.set_camera(p, moved_camera)
        r.draw(p)
        got = r.read(p).color
        assert np.array_equal(p.draws[0].staging.records, records)  # nothing rewritten
        monkeypatch.undo()
    fresh = r.render(replace(scene, lights=moved_lights, camera=moved_camera)).color
    assert got.tobytes() == fresh.tobytes()
    assert not np.array_equal(got, r.render(scene).color)


@pytest.mark.parametrize("case", ["mixed", "12-lights", "10-mixed"])
def test_the_explain_pass_reports_the_culling_the_shader_formed(glshade_gl, case):
    lights, camera = CASES[case]
    scene = _scene(lights, camera, size=(96, 96))
    gpu = glshade_gl.render(scene, explain=True).info["pixels"]
    numpy_path = glshade_gl.render(
        replace(scene, render=replace(scene.render, controls="cpu")), explain=True
    ).info["pixels"]
    assert gpu["covered"] == numpy_path["covered"]
    for key in ("diffuse_culled", "highlight_culled"):
        assert len(gpu[key]) == len(lights)
        # the same bits but at float32 ties (a Bernstein point on the bound itself)
        assert np.allclose(gpu[key], numpy_path[key], atol=2e-3), key
    assert min(numpy_path["highlight_culled"]) > 0.2  # the test culls something


def test_other_methods_render_the_same_with_either_setting(glshade_gl):
    for method in ("phong", "lee-jen", "gouraud"):
        scene = _scene((DIR, POINT), PERSP, method=method)
        a = glshade_gl.render(scene).color
        b = glshade_gl.render(replace(scene, render=replace(scene.render, controls="cpu"))).color
        assert a.tobytes() == b.tobytes(), method


def test_the_setting_in_a_scene_file_and_its_errors():
    data = {"render": {"controls": "gpu"}, "meshes": [{"builtin": "sphere"}]}
    assert parse_scene(data).render.controls == "gpu"
    assert RenderSettings().controls == "cpu"  # numpy stays the default (and the oracle)
    with pytest.raises(SceneError, match=r"\[render\] controls = 'vulkan' is not allowed"):
        parse_scene({**data, "render": {"controls": "vulkan"}})
    with pytest.raises(SceneError, match="render.controls"):
        RenderSettings(controls="shader")


@pytest.mark.subprocess
@pytest.mark.slow
def test_the_command_line_option(tmp_path):
    out = tmp_path / "gpu.png"
    p = cli(
        "render",
        "--builtin",
        "torus",
        "--controls",
        "gpu",
        "--size",
        "48x48",
        "--explain",
        "-o",
        out,
    )
    assert p.returncode == 0, p.stderr
    assert "control values formed in the vertex stage" in p.stdout and out.stat().st_size > 0
    p = cli("render", "--builtin", "torus", "--controls", "shader", "-o", tmp_path / "x.png")
    assert p.returncode == 2 and "--controls" in p.stderr and not (tmp_path / "x.png").exists()
