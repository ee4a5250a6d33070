"""The generated GLSL interface compiled: the context's GL limits, and a method's own
template loop rendered and its errors mapped to the method's file and line."""

from __future__ import annotations

import numpy as np
import pytest

from glshade import Light, Material, RenderSettings, Scene, SceneMesh, builtin
from glshade.errors import RenderError
from glshade.gpu.limits import GLLimits


def test_a_context_reports_its_limits_as_gl_limits(glshade_gl):
    limits = glshade_gl.limits
    assert isinstance(limits, GLLimits) and limits.renderer
    assert limits.max_size == min(
        limits.max_texture_size,
        limits.max_renderbuffer_size,
        *map(int, limits.max_viewport.split("x")),
    )


# -- compiled: a method's own template loop ------------------------------------------------

LOOPED = """\
// a phong whose lights are summed by a template loop (matte: shade_normal's operations)
smooth VARYING vec3 v_n;
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_n = in_normal * W; }
#elif defined FRAGMENT_SHADER
vec3 method_shade(vec3 b, vec3 p, float inv_w) {
    vec3 N = normalize(v_n);
    vec3 I = material_color() * u_ambient;
$$ for i in range(N_LIGHTS)
    float d{{ i }} = diffuse_term(clamp(dot(N, to_light({{ i }}, p)), 0.0, 1.0));
    I += u_light_radiance[{{ i }}] * (u_diffuse * d{{ i }} * material_color());
$$ endfor
    return I;
}
#endif
"""


def _lit_scene(method):
    lights = (
        Light(direction=(-1.0, -1.0, -1.0), intensity=0.5),
        Light(direction=(1.0, -0.2, -1.0), intensity=0.3),
        Light("point", position=(0.5, 2.0, 2.0), intensity=0.4),
    )
    mesh = SceneMesh(builtin("sphere", segments=24, rings=12), material=Material(specular=0.0))
    return Scene((mesh,), lights, render=RenderSettings(method=method, size=(40, 40), samples=0))


def test_a_method_s_template_loop_renders_as_the_shared_loop(glshade_gl, scratch_method, tmp_path):
    scratch_method("looped-sum", LOOPED, evaluate=False, tmp_path=tmp_path)
    got = glshade_gl.render(_lit_scene("looped-sum"))
    want = glshade_gl.render(_lit_scene("phong"))
    assert want.mask.mean() > 0.3
    np.testing.assert_array_equal(got.color, want.color)


def test_an_error_in_a_loop_body_names_the_line_of_the_method_s_file(
    glshade_gl, scratch_method, tmp_path
):
    bad = LOOPED.replace("* material_color());", "* material_colour());")
    m = scratch_method("looped-bad", bad, evaluate=False, tmp_path=tmp_path)
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_lit_scene("looped-bad"))
    line = next(i for i, t in enumerate(bad.splitlines(), 1) if "material_colour" in t)
    assert f"{m.package}/looped-bad.glsl:{line}(" in str(info.value)
