"""What a method declares it needs and which lighting model it lights with, as plain
strings and numpy (no GL): the variant's defines, the generated interface, the reference
of a model, and the compile-error diagnosis of glshade/gpu/glsl_errors.py."""

from dataclasses import replace

import numpy as np
import pytest

import glshade
from glshade import Camera, Light, Material, RenderSettings, cpu
from glshade.errors import RenderError
from glshade.gpu import glsl_errors
from glshade.gpu.layout import Interface
from glshade.methods import BLINN_PHONG, LightingModel, ModelMaterial, registry
from glshade.methods.base import check_method, own_defines
from glshade.methods.variant import choose_variant
from glshade.scene.camera import resolve

MATTE = Material(color=(0.8, 0.5, 0.3), specular=0.0)
SHINY = Material(color=(0.8, 0.5, 0.3), specular=0.5, shininess=12)
ORTHO = Camera("orthographic", eye=(0.4, 0.3, 4.0), height=2.4)
PERSP = Camera("perspective", eye=(0.4, 0.3, 4.0), fov=38)
DIRECTIONAL = (Light(direction=(-1, -0.8, -2)),)
POINT = (Light("point", position=(2, 2, 3)),)


class ViewDiffuse(glshade.Method):
    """Lambert times N.V: reads to_eye(p) in every variant."""

    name = "view-diffuse"
    glsl = "view.glsl"
    needs = frozenset({"eye", "normal"})


def _variant(method, material, camera, lights):
    frame = resolve(camera, np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]]), (64, 64))
    return choose_variant(RenderSettings(), lights, material, frame, method=method)


@pytest.mark.parametrize("material", [MATTE, SHINY], ids=["matte", "shiny"])
@pytest.mark.parametrize("camera", [ORTHO, PERSP], ids=["ortho", "persp"])
@pytest.mark.parametrize("lights", [DIRECTIONAL, POINT], ids=["dir", "point"])
def test_a_declared_need_reaches_every_variant(material, camera, lights):
    m = check_method(ViewDiffuse())
    variant = _variant(m, material, camera, lights)
    d = variant.defines
    assert d["VERTEX_NORMAL"] and d["VIEW_VECTOR"]
    for stage in ("VERTEX_SHADER", "FRAGMENT_SHADER"):
        text = Interface.of(d).glsl(stage)
        assert "#define NEEDS_EYE" in text  # to_eye(p) is compiled in (lighting.glsl)
        eye = "uniform vec3 u_eye;" if camera is PERSP else "uniform vec3 u_view_dir;"
        assert eye in text
        assert ("in vec3 in_normal;" in text) == (stage == "VERTEX_SHADER")
    # V varies over the surface with a perspective eye: p reaches the fragment stage
    assert variant.needs_position == (camera is PERSP or lights is POINT)


def test_without_the_need_a_matte_variant_has_no_eye():
    class Plain(ViewDiffuse):
        name = "plain"
        needs = frozenset()

    d = _variant(check_method(Plain()), MATTE, ORTHO, DIRECTIONAL).defines
    assert "NEEDS_EYE" not in Interface.of(d).glsl("FRAGMENT_SHADER")


def test_texture_coordinates_are_declared_once_whoever_needs_them():
    class Uv(ViewDiffuse):
        name = "uv"
        needs = frozenset({"uv"})

    m = check_method(Uv())
    frame = resolve(ORTHO, np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]]), (64, 64))
    for texture in (False, True):
        v = choose_variant(RenderSettings(), DIRECTIONAL, MATTE, frame, method=m, uvs=True,
                           surface=(False, texture, False))  # fmt: skip
        assert v.texcoords and v.defines["TEXCOORDS"]  # uploaded, surface_uv() compiled in
        vertex = Interface.of(v.defines).glsl("VERTEX_SHADER")
        # with a base-colour texture shaders/material.glsl declares them
        assert ("in vec2 in_uv;" in vertex) == (not texture)
        assert ("v_uv = in_uv * SCREEN_W(gl_Position.w);" in vertex) == (not texture)
    with pytest.raises(RenderError, match="'uv' needs texture coordinates"):
        choose_variant(RenderSettings(), DIRECTIONAL, MATTE, frame, method=m, uvs=False)


def test_a_position_need_is_position_always():
    class Positioned(ViewDiffuse):
        name = "positioned"
        needs = frozenset({"position"})
        position = "never"

    assert _variant(check_method(Positioned()), MATTE, ORTHO, DIRECTIONAL).needs_position


def test_the_eye_define_trick_is_refused_with_what_to_declare():
    m = check_method(ViewDiffuse())
    m.origin = "register_method"
    with pytest.raises(RenderError, match=r"'NEEDS_EYE' belongs to glshade; declare needs = "):
        own_defines(m, {}, {"NEEDS_EYE": True})


@pytest.mark.parametrize(
    "attrs, match",
    [
        ({"needs": "eye"}, "needs = 'eye'; use a set of"),
        ({"needs": frozenset({"eyes"})}, r"needs \['eyes'\]; allowed: \('eye'"),
        ({"lighting_model": "minnaert"}, "use a glshade.LightingModel"),
        ({"lighting_model": LightingModel(name="Bad Name")}, "lighting model name 'Bad Name'"),
    ],
)
def test_malformed_needs_and_models_are_refused(attrs, match):
    m = ViewDiffuse()
    for k, v in attrs.items():
        setattr(m, k, v)
    with pytest.raises(ValueError, match=match):
        check_method(m)


# -- lighting models ------------------------------------------------------------------------


def _lambert_nv(N, L, V, light, m):
    nl = np.clip(np.einsum("...k,...k->...", N, L), 0, 1)
    nv = np.clip(np.einsum("...k,...k->...", N, V), 0, 1)
    return m.diffuse * (nl * nv)[..., None] * m.color


LAMBERT_NV = LightingModel(name="lambert-nv", glsl="lambert_nv.glsl", evaluate=_lambert_nv)


class OwnModel(glshade.Method):
    name = "own-model"
    glsl = "own.glsl"
    vertex_normal = True
    lighting_model = LAMBERT_NV


def test_the_stock_model_numpy_is_spec3s_per_light_term():
    rng = np.random.default_rng(3)
    N = rng.normal(size=(500, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    p = rng.normal(size=(500, 3))
    eye = np.array([0.4, 0.3, 4.0])
    light = POINT[0]
    got = SHINY.ambient * np.asarray(SHINY.color) + light.radiance * BLINN_PHONG.evaluate(
        N,
        cpu.to_light(light, p),
        (eye - p) / np.linalg.norm(eye - p, axis=1, keepdims=True),
        light,
        ModelMaterial.of(SHINY),
    )
    want = cpu.lighting(N, p, POINT, SHINY, eye, None, True)
    assert np.allclose(got, want, rtol=0, atol=1e-12)
    assert np.ptp(want) > 0.3  # lit and unlit points, a highlight: it can fail


def test_a_model_of_its_own_is_compiled_in_and_its_reference_is_that_model():
    m = glshade.register_method(OwnModel())
    try:
        assert m.lighting_model.package == m._package()  # beside the method's own file
        v = _variant(m, MATTE, ORTHO, DIRECTIONAL)
        assert v.defines["LIGHTING_MODEL"] and v.defines["VIEW_VECTOR"]  # the model reads V
        assert not _variant(m, SHINY, ORTHO, DIRECTIONAL).lut  # no x^n to tabulate
        name = registry.reference_for("own-model")
        assert name == "reference-lambert-nv" and registry.reference_for("phong") == "reference"
        ref = registry.get_method(name)
        assert ref.lighting_model is m.lighting_model
        assert ref.select_define not in ("METHOD_REFERENCE", m.select_define)
        assert registry.get_method("reference").lighting_model is BLINN_PHONG
        assert name not in glshade.ALL_METHODS  # made for the errors, not listed
        assert RenderSettings(method=name).method == name  # but a scene may name it
    finally:
        registry.unregister_method("own-model")


def test_the_oracle_lights_with_the_methods_model():
    rng = np.random.default_rng(5)
    N = rng.normal(size=(200, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    p = rng.normal(size=(200, 3))
    vdir = np.array([0.0, 0.0, 1.0])
    got = cpu.lighting(N, p, DIRECTIONAL, MATTE, None, vdir, False, model=LAMBERT_NV)
    L = DIRECTIONAL[0].to_light
    nl, nv = np.clip(N @ L, 0, 1), np.clip(N @ vdir, 0, 1)
    cm = np.asarray(MATTE.color)
    want = cm * MATTE.ambient + DIRECTIONAL[0].radiance * MATTE.diffuse * (nl * nv)[:, None] * cm
    assert np.allclose(got, want, atol=1e-12)
    stock = cpu.lighting(N, p, DIRECTIONAL, MATTE, None, vdir, False)
    assert np.abs(got - stock).max() > 0.1


def test_a_model_whose_reference_name_is_taken_is_refused():
    class Clash(OwnModel):
        name = "reference-lambert-nv"
        lighting_model = BLINN_PHONG

    glshade.register_method(Clash())
    glshade.register_method(OwnModel())
    try:
        with pytest.raises(registry.MethodError, match="rename the lighting model"):
            registry.reference_for("own-model")
    finally:
        registry.unregister_method("own-model")
        registry.unregister_method("reference-lambert-nv")


# -- compile errors ------------------------------------------------------------------------

WRONG = """smooth VARYING vec3 v_n;
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_n = in_normal * W; }
#elif defined FRAGMENT_SHADER
vec3 method_shade(vec3 b, vec3 p) {
    return shade_normal(normalize(v_n), p);
}
#endif
"""


def test_a_hook_with_the_wrong_signature_is_placed_at_its_definition():
    (problem,) = glsl_errors.hook_mismatches(WRONG, "pkg/x.glsl")
    assert problem.where == "pkg/x.glsl:5"
    assert "vec3 method_shade(vec3 b, vec3 p) is not what glshade calls" in problem.text
    assert problem.text.endswith("define vec3 method_shade(vec3 b, vec3 p, float inv_w)")
    right = WRONG.replace("vec3 p)", "vec3 p, in float inv_w)")
    assert glsl_errors.hook_mismatches(right, "pkg/x.glsl") == []
    model = "vec3 lighting_model(vec3 N, vec3 L, vec3 V, Material m) { return N; }"
    (bad,) = glsl_errors.hook_mismatches(model, "pkg/m.glsl")
    assert "int light, Material m)" in bad.text


def test_an_undeclared_input_names_the_need_to_declare():
    log = [
        "vertex_shader",
        "pkg/x.glsl:3(52): error: `in_normal' undeclared",
        "pkg/x.glsl:3(52): error: operands to arithmetic operators must be numeric",
    ]
    head, lines = glsl_errors.diagnose("method 'x'", log, {}, "declare {need}")
    assert head == (
        "method 'x': GLSL compile failed: pkg/x.glsl:3: the vertex normal in_normal is not "
        "declared for this method; declare normal"
    )
    assert lines == ["compiler log:", *log]  # the compiler's lines, one each


def test_the_compiler_log_keeps_its_lines_without_the_banner():
    raw = "GLSL Compiler failed\n\nvertex_shader\n=============\n0:2(33): error: `x' undeclared\n"
    assert glsl_errors.log_lines(raw) == ["vertex_shader", "0:2(33): error: `x' undeclared"]
    head, _ = glsl_errors.diagnose("m", glsl_errors.log_lines(raw), {}, "")
    assert head == "m: GLSL compile failed: 0:2(33): error: `x' undeclared"


def test_placing_maps_encoded_lines_to_files():
    stride = glsl_errors.LINE_STRIDE
    log = f"0:{7 * stride + 12}(3): error: x\n0:{2 * stride + 4}(1): error: y"
    got = glsl_errors.located(log, {7: "pkg/m.glsl", 2: "shaders/lighting.glsl"})
    assert got == "pkg/m.glsl:12(3): error: x\nshaders/lighting.glsl:4(1): error: y"


def test_replace_keeps_a_models_fields():
    assert replace(LAMBERT_NV, package="p").glsl_name == "p/lambert_nv.glsl"
    assert BLINN_PHONG.stock and not LAMBERT_NV.stock
