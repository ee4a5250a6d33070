"""The generated GLSL interface (glshade/gpu/layout.py), the template loops of the
preprocessor, and the frozen GL limits: as plain strings first, then compiled."""

import dataclasses
import re

import pytest

from glshade.gpu.layout import Interface
from glshade.gpu.limits import GLLimits
from glshade.gpu.preprocess import (
    ShaderSourceError,
    expand_template,
    resolve_includes,
    stage_source,
    template_names,
)
from glshade.gpu.shaders import program_sources

WALIA = {"METHOD_WALIA": True, "WALIA_STRIDE": 12, "SPECULAR": True, "FINITE_VIEWER": True}


# -- template loops ------------------------------------------------------------------------


def test_a_loop_repeats_its_lines_with_each_value_and_their_source_line_numbers():
    text = "a\n$$ for i in range(N)\nx{{ i }} = {{ 2 * i + 1 }};\n$$ endfor\nb\n"
    got = expand_template(text, {"N": 3})
    assert got == [(1, "a"), (3, "x0 = 1;"), (3, "x1 = 3;"), (3, "x2 = 5;"), (5, "b")]
    assert expand_template(text, {"N": 0}) == [(1, "a"), (5, "b")]


def test_loops_nest_take_two_bounds_and_see_the_outer_variable():
    text = "$$ for i in range(1, 3)\n$$ for j in range(i)\n{{ i }}{{ j }}\n$$ endfor\n$$ endfor\n"
    assert [line for _, line in expand_template(text, {})] == ["10", "20", "21"]


def test_arithmetic_follows_precedence_and_parentheses():
    text = "{{ 2 + 3 * 4 }} {{ (2 + 3) * 4 }} {{ 17 // 5 }} {{ 17 % 5 }} {{ -N + 10 }}"
    assert expand_template(text, {"N": 4}) == [(1, "14 20 3 2 6")]


@pytest.mark.parametrize(
    "text, match",
    [
        ("$$ for i in range(3)\nx\n", "for without a \\$\\$ endfor"),
        ("x\n$$ endfor\n", "endfor without"),
        ("$$ if N\nx\n", "unknown template statement 'if N'"),
        ("{{ M }}\n", "'M' is not defined"),
        ("{{ 1 + }}\n", "ends early"),
        ("$$ for i in range(1, 2, 3)\n$$ endfor\n", "one or two bounds"),
    ],
)
def test_template_mistakes_name_the_file_and_line(text, match):
    with pytest.raises(ShaderSourceError, match=match) as info:
        expand_template(text, {"N": 2}, "m.glsl")
    assert "m.glsl:" in str(info.value)


def test_text_without_template_lines_comes_back_unchanged():
    text = "#version 330 core\nvoid main() { int a[2]; }\n"
    assert "\n".join(line for _, line in expand_template(text, {})) == text.rstrip("\n")


def test_a_loop_in_an_included_file_keeps_the_line_mapping():
    files = {
        "main.glsl": '#version 330 core\n#include "m.glsl"\nvoid main() {}\n',
        "m.glsl": "// m\n$$ for i in range(N_LIGHTS)\nlight({{ i }});\n$$ endfor\nend();\n",
    }
    names = template_names({"N_DIR": 1, "N_POINT": 1})
    lines = resolve_includes("main.glsl", files.__getitem__, names=names).splitlines()
    # m.glsl is source string 1: its line 3 twice (each time announced), then its line 5
    assert lines[1:9] == [
        "#line 1 1",
        "// m",
        "#line 3 1",
        "light(0);",
        "#line 3 1",
        "light(1);",
        "#line 5 1",
        "end();",
    ]
    assert lines[9:] == ["#line 3 0", "void main() {}"]


def test_template_names_are_the_integer_defines_and_the_light_count():
    names = template_names({"N_DIR": 2, "N_POINT": 3, "SPECULAR": True, "OFF": False, "X": 1.5})
    assert names == {
        "N_DIR": 2, "N_POINT": 3, "N_SPOT": 0, "N_SHADOW": 0, "N_LIGHTS": 5, "SPECULAR": 1
    }  # fmt: skip
    files = {"s.glsl": "#version 330\n$$ for i in range(N_LIGHTS)\n{{ i }}\n$$ endfor\n"}
    src = stage_source("s.glsl", "VERTEX_SHADER", {"N_DIR": 2}, files.__getitem__)
    assert [ln for ln in src.splitlines() if not ln.startswith("#")] == ["0", "1"]


# -- the interface: one way of passing the per-triangle data -------------------------------


@pytest.mark.parametrize(
    "extra, passing",
    [
        ({}, "attributes"),
        ({"TRI_TEXTURE": True, "TRI_VERTEX_FETCH": True, "TRI_TEX_WIDTH": 64}, "texture-vertex"),
        ({"TRI_TEXTURE": True, "TRI_TEX_WIDTH": 64}, "texture-pixel"),
        ({"GPU_CONTROLS": True, "SRC_VEC4S": 7}, "gpu-vertex"),
        ({"GPU_CONTROLS": True, "SRC_VEC4S": 7, "SRC_PER_PIXEL": True}, "gpu-pixel"),
    ],
)
def test_each_way_declares_only_its_own_inputs(extra, passing):
    defines = {**WALIA, "N_DIR": 2, "HIGHLIGHT_CULL": True, "TRI_VEC4S": 6, **extra}
    if extra.get("SRC_PER_PIXEL"):
        del defines["TRI_VEC4S"]  # the variant forms no v_tri then
    face = Interface.of(defines)
    assert face.passing == passing
    vert, frag = face.glsl("VERTEX_SHADER"), face.glsl("FRAGMENT_SHADER")
    declared = {
        "in_tri": "in vec4 in_tri[6];" in vert,
        "in_src": "in vec4 in_src[7];" in vert,
        "u_tri": "uniform sampler2D u_tri;" in vert + frag,
        "v_src": "flat in vec4 v_src[7];" in frag,
        "v_tri": "flat in vec4 v_tri[6];" in frag,
    }
    want = {
        "attributes": {"in_tri", "v_tri"},
        "texture-vertex": {"u_tri", "v_tri"},
        "texture-pixel": {"u_tri"},
        "gpu-vertex": {"in_src", "v_tri"},
        "gpu-pixel": {"in_src", "v_src"},
    }[passing]
    assert {k for k, v in declared.items() if v} == want
    # one set of accessors whatever the way (none for the values formed per pixel)
    assert frag.count("vec3 tri_vec3(int k)") == (passing != "gpu-pixel")
    assert ("uint tri_flags()" in frag) == (passing != "gpu-pixel")  # culling flags
    assert "#if" not in vert + frag  # every path decided in Python


def test_the_texture_fetch_uses_the_texture_width_and_the_chunk_base():
    texture = {"TRI_TEXTURE": True, "TRI_VERTEX_FETCH": True, "TRI_TEX_WIDTH": 64}
    face = Interface.of({**WALIA, "N_POINT": 1, "TRI_VEC4S": 3, "DIFFUSE_CULL": True, **texture})
    vert = face.glsl("VERTEX_SHADER")
    assert "int tri = gl_VertexID / 3 - u_tri_base;" in vert
    assert "ivec2((tri * 3 + k) % 64, (tri * 3 + k) / 64)" in vert
    assert "v_flags = texelFetch(u_flags, ivec2((tri) % 64, (tri) / 64), 0).r;" in vert


def _declarations(defines, name):
    """How often each stage of the whole program declares the uniform ``name``."""
    pattern = re.compile(rf"^\s*uniform\s+\w+\s+{name}\b", re.M)
    return [len(pattern.findall(src)) for src in program_sources("shade.glsl", defines).values()]


@pytest.mark.parametrize(
    "defines, light_dir, eye",
    [
        (
            {
                "METHOD_PHONG": True,
                "SHADE_NORMAL": True,
                "N_DIR": 2,
                "SPECULAR": True,
                "FINITE_VIEWER": True,
                "VERTEX_NORMAL": True,
            },
            1,
            1,
        ),  # fmt: skip
        ({"METHOD_PHONG": True, "SHADE_NORMAL": True, "N_DIR": 2, "VERTEX_NORMAL": True}, 1, 0),
        ({**WALIA, "N_DIR": 2, "TRI_VEC4S": 6}, 0, 0),  # L and H in the control values
        ({**WALIA, "N_DIR": 2, "TRI_VEC4S": 6, "GPU_CONTROLS": True, "SRC_VEC4S": 7}, 1, 1),
    ],
)
def test_light_and_eye_uniforms_are_declared_once_where_used(defines, light_dir, eye):
    assert _declarations(defines, "u_light_dir") == [light_dir, light_dir]
    assert _declarations(defines, "u_eye") == [eye, eye]
    assert _declarations(defines, "u_light_radiance") == [1, 1]


def test_walia_singh_unrolls_its_lights_with_constant_indices():
    defines = {**WALIA, "N_DIR": 3, "N_POINT": 2, "TRI_VEC4S": 15}
    frag = program_sources("shade.glsl", defines)["fragment_shader"]
    calls = re.findall(r"walia_light\((\d+), flags", frag)
    assert calls == ["0", "1", "2", "3", "4"]


# -- the GL limits -------------------------------------------------------------------------


def test_gl_limits_are_frozen_and_default_to_llvmpipe():
    limits = GLLimits()
    assert (limits.max_vertex_attribs, limits.max_fragment_input_components) == (16, 128)
    with pytest.raises(dataclasses.FrozenInstanceError):
        limits.max_texture_size = 16  # type: ignore[misc]
    assert limits.as_dict()["max_texture_size"] == 16384 and limits.gl_name == "this GL"
