"""A method's needs and its own lighting model, rendered: what it declares reaches every
variant, its errors are measured against its own model on the exact normals, and its GLSL
mistakes are reported at its own file and line with what glshade expects."""

from dataclasses import replace

import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin, cpu
from glshade.errors import RenderError
from glshade.tools.cli import main
from glshade.tools.compare import compare

ORTHO = Camera("orthographic", eye=(0.4, 0.3, 4.0), height=2.4)
PERSP = Camera("perspective", eye=(0.4, 0.3, 4.0), fov=38)
DIRECTIONAL = (Light(direction=(-1, -0.8, -2)),)
POINT = (Light("point", position=(2, 2, 3), intensity=0.9),)
MATTE = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.8, specular=0.0)
SHINY = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.7, specular=0.5, shininess=16)


def _scene(method, material=SHINY, camera=PERSP, lights=DIRECTIONAL, level=2, size=64):
    mesh = builtin("icosphere", level=level)
    settings = RenderSettings(method=method, size=(size, size), samples=0)
    return Scene((SceneMesh(mesh, material=material),), lights, camera, settings)


def _oracle_error(r, scene) -> tuple[float, int]:
    gpu, ref = r.render(scene), cpu.render(scene)
    both = gpu.mask & ref.covered & ~ref.ambiguous
    return float(np.abs(gpu.color[both, :3] - ref.color[both, :3]).max()), int(both.sum())


# -- needs ------------------------------------------------------------------------------

# Lambert (with SPEC §3's highlight) times N.V: a view-dependent diffuse lit with the stock
# model, reading to_eye(p) itself
VIEW_GLSL = """
smooth VARYING vec3 v_n;
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_n = in_normal * W; }
#elif defined FRAGMENT_SHADER
vec3 method_shade(vec3 b, vec3 p, float inv_w) {
    vec3 N = normalize(v_n);
    return shade_normal(N, p) * clamp(dot(N, to_eye(p)), 0.0, 1.0);
}
#endif
"""


def _view_evaluate(self, px):
    N = px.phong_normals()
    nv = np.clip(np.einsum("nk,nk->n", N, px.to_eye(px.positions)), 0, 1)
    return px.lighting(N, px.positions) * nv[:, None]


@pytest.mark.parametrize("material", [MATTE, SHINY], ids=["matte", "shiny"])
@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
@pytest.mark.parametrize("lights", [DIRECTIONAL, POINT], ids=["dir", "point"])
def test_a_method_that_needs_the_eye_gets_it_in_every_variant(
    glshade_gl, scratch_method, tmp_path, material, camera, lights
):
    m = scratch_method("view", VIEW_GLSL, evaluate=False, tmp_path=tmp_path,
                       needs=frozenset({"eye", "normal"}))  # fmt: skip
    type(m).evaluate = _view_evaluate
    err, pixels = _oracle_error(glshade_gl, _scene("view", material, camera, lights))
    assert pixels > 1000 and err < 1e-4


def test_without_the_need_the_error_says_which_to_declare(glshade_gl, scratch_method, tmp_path):
    m = scratch_method("blind", VIEW_GLSL, tmp_path=tmp_path)
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene("blind", MATTE, ORTHO))
    head = str(info.value).splitlines()[0]
    line = next(i for i, t in enumerate(VIEW_GLSL.splitlines(), 1) if "to_eye" in t)
    assert head.startswith(f"method 'blind' (register_method): GLSL compile failed: "
                           f"{m.package}/blind.glsl:{line}: to_eye(p) is not declared")  # fmt: skip
    assert head.endswith("declare needs = frozenset({'eye'}) on the method: glshade then "
                         "declares it in every variant")  # fmt: skip


# -- errors at the method's own file ------------------------------------------------------

PHONGISH = """smooth VARYING vec3 v_n;
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_n = in_normal * W; }
#elif defined FRAGMENT_SHADER
vec3 method_shade(vec3 b, vec3 p, float inv_w) {
    return shade_normal(normalize(v_n), p);
}
#endif
"""


def test_a_wrong_hook_signature_is_reported_at_the_methods_file(
    glshade_gl, scratch_method, tmp_path
):
    wrong = PHONGISH.replace("vec3 p, float inv_w)", "vec3 p)")
    m = scratch_method("sig", wrong, tmp_path=tmp_path)
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene("sig"))
    head, *rest = str(info.value).splitlines()
    assert head == (
        f"method 'sig' (register_method): GLSL compile failed: {m.package}/sig.glsl:5: "
        "vec3 method_shade(vec3 b, vec3 p) is not what glshade calls; define "
        "vec3 method_shade(vec3 b, vec3 p, float inv_w)"
    )
    # the compiler's own messages follow, one a line, each placed in its file
    assert rest[0] == "  compiler log:" and "  fragment_shader" in rest
    assert any(ln.startswith("  shaders/shade.glsl:") and "method_shade" in ln for ln in rest)


def test_a_missing_vertex_normal_names_the_need(glshade_gl, scratch_method, tmp_path):
    m = scratch_method("nonormal", PHONGISH, tmp_path=tmp_path, vertex_normal=False)
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene("nonormal"))
    head, *rest = str(info.value).splitlines()
    assert head == (
        f"method 'nonormal' (register_method): GLSL compile failed: {m.package}/nonormal."
        "glsl:3: the vertex normal in_normal is not declared for this method; declare needs = "
        "frozenset({'normal'}) on the method: glshade then declares it in every variant"
    )
    assert f"  {m.package}/nonormal.glsl:3(52): error: `in_normal' undeclared" in rest


def test_the_cli_prints_the_problem_first_and_the_compiler_lines_below(
    scratch_method, tmp_path, capsys
):
    scratch_method("cliwrong", PHONGISH, tmp_path=tmp_path, vertex_normal=False)
    argv = ["render", "--builtin", "sphere", "--method", "cliwrong", "--size", "16x16"]
    assert main([*argv, "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("glshade: error: method 'cliwrong' (register_method): GLSL ")
    assert "in_normal is not declared" in err[0]
    assert err[1] == "  compiler log:" and err[2] == "  vertex_shader"


# -- a lighting model of the method's own --------------------------------------------------

K = 1.5  # Minnaert's exponent: limb darkening, (N.L)^k (N.V)^(k - 1)

MINNAERT_GLSL = """// Minnaert's diffuse, SPEC 3's specular
vec3 lighting_model(vec3 N, vec3 L, vec3 V, int light, Material m) {
    float nl = clamp(dot(N, L), 0.0, 1.0);
    float nv = clamp(dot(N, V), 0.0, 1.0);
    Material s = m;
    s.diffuse = 0.0;
    return m.diffuse * pow(nl, MINNAERT_K) * pow(nv, MINNAERT_K - 1.0) * m.color
        + blinn_phong(N, L, V, light, s);
}
"""


def _minnaert(N, L, V, light, m):
    from glshade.methods import BLINN_PHONG

    nl = np.clip(np.einsum("...k,...k->...", N, L), 0, 1)
    nv = np.clip(np.einsum("...k,...k->...", N, V), 0, 1)
    spec = BLINN_PHONG.evaluate(N, L, V, light, replace(m, diffuse=0.0))
    return m.diffuse * (nl**K * nv ** (K - 1))[..., None] * m.color + spec


def _minnaert_method(scratch_method, tmp_path, name="minn"):
    from glshade.methods import LightingModel  # (imported here: the needs tests above ran
    # without it before there were lighting models)

    model = LightingModel(name="minnaert-test", glsl="minnaert_model.glsl", evaluate=_minnaert,
                          defines={"MINNAERT_K": K})  # fmt: skip
    m = scratch_method(name, PHONGISH, tmp_path=tmp_path, lighting_model=model, normal=True)
    (tmp_path / m.package / "minnaert_model.glsl").write_text(MINNAERT_GLSL)
    return m


@pytest.fixture
def minnaert(scratch_method, tmp_path):
    return _minnaert_method(scratch_method, tmp_path)


@pytest.mark.parametrize("material", [MATTE, SHINY], ids=["matte", "shiny"])
@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
@pytest.mark.parametrize("lights", [DIRECTIONAL, POINT], ids=["dir", "point"])
def test_a_method_and_its_reference_light_with_its_model_as_the_oracle(
    glshade_gl, minnaert, material, camera, lights
):
    for method in ("minn", "reference-minnaert-test"):
        err, pixels = _oracle_error(glshade_gl, _scene(method, material, camera, lights))
        assert pixels > 1000 and err < 1e-4, method


def test_its_errors_are_against_its_own_model_on_exact_normals(glshade_gl, minnaert):
    scene = _scene("phong", SHINY, PERSP, DIRECTIONAL, level=3, size=96)
    res = compare(scene, ["phong", "minn"], against="reference", renderer=glshade_gl)
    assert res.references == {"phong": "reference", "minn": "reference-minnaert-test"}
    own, phong = res.stats["minn"], res.stats["phong"]
    # its own reference: the same interpolated-normal error as phong's (a few steps) ...
    assert 0 < own["max"] < 6 / 255 and np.isfinite(own["rmse"])
    assert own["rmse"] < 2 * phong["rmse"]
    # ... where the stock reference would see the whole difference of the two models
    minn, stock = res.images["minn"], glshade_gl.render(scene.with_render(method="reference"))
    both = minn.mask & stock.mask
    assert np.abs(minn.color[both, :3] - stock.color[both, :3]).max() > 40 / 255
    shared = compare(scene, ["phong", "minn"], against="reference", renderer=glshade_gl,
                     scale="shared")  # fmt: skip
    assert shared.vmax == pytest.approx(max(own["max"], phong["max"]))  # a sane shared scale


# -- texture coordinates ------------------------------------------------------------------

UV_GLSL = """
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) {}
#elif defined FRAGMENT_SHADER
vec3 method_shade(vec3 b, vec3 p, float inv_w) { return vec3(surface_uv(), 0.25); }
#endif
"""


def _uv_evaluate(self, px):
    uv = px.texcoords()
    return np.concatenate([uv, np.full((len(uv), 1), 0.25)], axis=1)


def _with_uvs(mesh, texture=False):
    v = mesh.vertices
    uvs = np.stack([0.5 + 0.4 * v[:, 0], 0.5 + 0.3 * v[:, 1] + 0.1 * v[:, 2]], axis=1)
    image = np.full((4, 4, 3), 0.5) if texture else None
    return replace(mesh, uvs=uvs, texture=image)


@pytest.mark.parametrize("texture", [False, True], ids=["uvs", "uvs+texture"])
@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
def test_a_method_that_needs_texture_coordinates_gets_the_meshs(
    glshade_gl, scratch_method, tmp_path, texture, camera
):
    m = scratch_method("uvs", UV_GLSL, evaluate=False, tmp_path=tmp_path,
                       vertex_normal=False, needs=frozenset({"uv"}))  # fmt: skip
    type(m).evaluate = _uv_evaluate
    mesh = _with_uvs(builtin("icosphere", level=2), texture)
    settings = RenderSettings(method="uvs", size=(64, 64), samples=0)
    scene = Scene((SceneMesh(mesh, material=MATTE),), DIRECTIONAL, camera, settings)
    err, pixels = _oracle_error(glshade_gl, scene)
    assert pixels > 1000 and err < 1e-4  # float32 interpolation of the corners' values
    image = glshade_gl.render(scene)
    assert np.ptp(image.color[..., 0][image.mask]) > 0.3  # the coordinates vary: it can fail


def test_a_mesh_without_texture_coordinates_is_refused_for_it(glshade_gl, scratch_method, tmp_path):
    scratch_method("uvless", UV_GLSL, tmp_path=tmp_path, needs=frozenset({"uv"}))
    with pytest.raises(RenderError, match="'uvless' needs texture coordinates .* has none"):
        glshade_gl.render(_scene("uvless"))


def test_a_mistake_in_the_lighting_models_file_is_placed_there(
    glshade_gl, scratch_method, tmp_path
):
    # a name of its own: the renderer's program cache (by method and defines) holds the
    # good program of the other tests' "minn"
    minnaert = _minnaert_method(scratch_method, tmp_path, name="minnbad")
    model = tmp_path / minnaert.package / "minnaert_model.glsl"
    model.write_text(MINNAERT_GLSL.replace("int light, Material m", "Material m"))
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene("minnbad"))
    head = str(info.value).splitlines()[0]
    where = f"{minnaert.package}/minnaert_model.glsl:2"
    assert head.startswith(
        f"method 'minnbad' (register_method): GLSL compile failed: {where}: vec3 lighting_model("
    )
    assert head.endswith(
        "define vec3 lighting_model(vec3 N, vec3 L, vec3 V, int light, Material m)"
    )
    model.write_text(MINNAERT_GLSL.replace("float nv =", "float nv = undefined_thing +"))
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene("minnbad", MATTE))
    text = str(info.value)
    assert f"{minnaert.package}/minnaert_model.glsl:4(" in text and "undefined_thing" in text


def test_a_template_mistake_names_the_method_and_its_file(glshade_gl, scratch_method, tmp_path):
    bad = PHONGISH.replace("vec3 method_shade", "$$ if N_LIGHTS\nvec3 method_shade")
    m = scratch_method("tpl", bad, tmp_path=tmp_path)
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene("tpl"))
    assert str(info.value).startswith(
        f"method 'tpl' (register_method): {m.package}/tpl.glsl:5: unknown template statement"
    )


def test_a_lighting_model_of_its_own_takes_each_lights_shadow(glshade_gl, minnaert):
    light = Light(direction=(0.6, -1.0, 0.3), shadows=True)
    meshes = (  # a small ball over a big one, so the big one shows the small one's shadow
        SceneMesh(builtin("icosphere", level=3), material=SHINY, translate=(0, -2, 0), scale=2.0),
        SceneMesh(builtin("icosphere", level=1), material=SHINY, translate=(0, 0.9, 0), scale=0.6),
    )
    cam = Camera("perspective", eye=(0.5, 5.0, 4.0), target=(0.3, 0, 0), fov=45)
    s = Scene(meshes, (light,), cam, RenderSettings(method="minn", size=(72, 72), samples=0))
    gpu, oracle = glshade_gl.render(s), cpu.render(s)
    lit = cpu.render(replace(s, lights=(replace(light, shadows=False),)))
    both = gpu.mask & oracle.covered & ~oracle.ambiguous
    # where the oracle's ray cast puts the shadow, the model's light is gone on the GPU too
    shade = both & (lit.color[..., 0] - oracle.color[..., 0] > 0.05)
    assert shade.sum() > 20
    err = np.abs(gpu.color[..., :3] - oracle.color[..., :3])
    assert float(np.median(err[shade])) < 2e-3
    assert float(np.median(err[both])) < 1e-4
