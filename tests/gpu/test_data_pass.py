"""The data outputs' pass under MSAA draws with the program less its colour shading: the
lighting is compiled out of it, and what it writes is the whole program's, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin
from glshade.gpu import outputs as outputs_mod
from glshade.gpu.bind import PROGRAM


def _scene(method, samples=4):
    return Scene(
        (SceneMesh(builtin("torus", segments=24, rings=12), material=Material(shininess=30)),),
        (Light(direction=(-1.0, -0.8, -1.2)),),
        Camera(eye=(0.4, 1.8, 2.6), fov=40.0),
        RenderSettings(method=method, size=(64, 48), samples=samples),
    )


@pytest.mark.parametrize("method", ["gouraud", "phong", "lee-jen", "walia-singh"])
def test_data_pass_program_has_no_lighting(glshade_gl, method):
    outs = "color,depth,normal,id,triangle"
    with glshade_gl.prepare(_scene(method), outputs=outs) as p:
        d = p.draws[0]
        lean = glshade_gl.programs.get(PROGRAM, outputs_mod.data_pass_defines(d.defines))
        assert lean is not d.prog
        # the light uniforms feed only the colour: the compiler dropped them
        assert "u_light_radiance" in d.prog
        assert "u_light_radiance" not in lean
        assert "u_out_eye" in lean and "u_out_id" in lean


@pytest.mark.parametrize("method", ["gouraud", "walia-singh"])
def test_data_pass_writes_what_the_whole_program_writes(glshade_gl, method, monkeypatch):
    outs = "color,depth,distance,normal,id,triangle,mask"
    lean = glshade_gl.render(_scene(method), outputs=outs)
    monkeypatch.setattr(outputs_mod, "data_pass_defines", dict)  # the whole program
    whole = glshade_gl.render(_scene(method), outputs=outs)
    for name in outs.split(",")[1:]:
        assert lean.outputs[name].tobytes() == whole.outputs[name].tobytes(), name
    assert lean.color.tobytes() == whole.color.tobytes()
    assert np.count_nonzero(lean.outputs["mask"]) > 300
