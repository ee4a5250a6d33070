"""Renderer.set_camera: a camera move on a prepared scene renders what a fresh render of
the moved scene renders, bit for bit, for every method."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin
from glshade.errors import RenderError
from glshade.scene.model import METHODS

LIGHTS = (Light(direction=(-1.0, -0.6, -1.0)), Light("point", position=(2.0, 3.0, 4.0)))
PERSP = [Camera(eye=(0.3, 0.5, 4.0)), Camera(eye=(3.0, 1.5, -2.0), up=(0, 1, 0.1), fov=30.0)]
ORTHO = [
    Camera("orthographic", eye=(0.0, 0.0, 5.0), height=3.0),
    Camera("orthographic", eye=(-3.0, 2.0, 2.0), height=2.6),
]


def _scene(method, camera, samples=0, specular=0.5):
    mesh = SceneMesh(builtin("torus"), material=Material(specular=specular, shininess=30.0))
    return Scene(
        (mesh,),
        LIGHTS,
        camera=camera,
        render=RenderSettings(method=method, size=(48, 40), samples=samples),
    )


@pytest.mark.parametrize("cameras", [PERSP, ORTHO], ids=["perspective", "orthographic"])
@pytest.mark.parametrize("method", METHODS)
def test_set_camera_equals_a_fresh_render(glshade_gl, method, cameras):
    r = glshade_gl
    first, second = cameras
    with r.prepare(_scene(method, first)) as prepared:
        r.set_camera(prepared, second)
        r.draw(prepared)
        moved = r.read(prepared)
        r.set_camera(prepared, first)  # and back
        r.draw(prepared)
        back = r.read(prepared)
    fresh = r.render(_scene(method, second))
    assert moved.color.tobytes() == fresh.color.tobytes()
    assert moved.depth.tobytes() == fresh.depth.tobytes()
    assert back.color.tobytes() == r.render(_scene(method, first)).color.tobytes()
    assert moved.frame.camera == second
    # the move is visible: it is not the first view again
    assert not np.array_equal(moved.color, back.color)


def test_set_camera_with_msaa_and_a_matte_walia_singh(glshade_gl):
    r = glshade_gl
    for spec in (0.0, 0.5):
        with r.prepare(_scene("walia-singh", PERSP[0], samples=4, specular=spec)) as p:
            r.set_camera(p, PERSP[1])
            r.draw(p)
            got = r.read(p).color
        want = r.render(_scene("walia-singh", PERSP[1], samples=4, specular=spec)).color
        assert got.tobytes() == want.tobytes()


def test_set_camera_keeps_the_projection(glshade_gl):
    with glshade_gl.prepare(_scene("phong", PERSP[0])) as p:
        with pytest.raises(RenderError, match="keeps the projection"):
            glshade_gl.set_camera(p, ORTHO[0])
        assert p.frame.camera == PERSP[0]  # unchanged after the refusal


def test_set_camera_then_relight(glshade_gl):
    r = glshade_gl
    new_lights = (replace(LIGHTS[0], direction=(0.5, -1.0, -0.2)), LIGHTS[1])
    with r.prepare(_scene("walia-singh", PERSP[0])) as p:
        r.set_camera(p, PERSP[1])
        r.relight(p, new_lights)
        r.draw(p)
        got = r.read(p).color
    want = r.render(replace(_scene("walia-singh", PERSP[1]), lights=new_lights)).color
    assert got.tobytes() == want.tobytes()


def test_a_camera_move_recomputes_only_walia_singhs_specular_values(glshade_gl, monkeypatch):
    """Per light 12 values: 6 diffuse (untouched by the move) and 6 specular (recomputed);
    the flags and culling shares end as a fresh setup's."""
    from glshade.geometry import controls
    from glshade.methods.walia_singh import WaliaSingh

    r = glshade_gl
    formed: list[int] = []  # rows of each Equation-1 pass of the directional light
    real = controls.equation_1_rows

    def spy(rows):
        formed.append(rows.shape[0])
        return real(rows)

    with r.prepare(_scene("walia-singh", PERSP[0])) as p:
        tri, flags = p.draws[0].staging.views
        before = tri.copy()
        monkeypatch.setattr(controls, "equation_1_rows", spy)
        r.set_camera(p, PERSP[1])
        moved = len(formed)
        r.relight(p, LIGHTS)  # a full pass, for the count
        monkeypatch.undo()
        # the directional light formed its specular rows only: half a full pass's
        assert moved > 0 and len(formed) - moved == 2 * moved
        with r.prepare(_scene("walia-singh", PERSP[1])) as fresh:
            want_tri, want_flags = fresh.draws[0].staging.views
            r.set_camera(p, PERSP[0])
            r.set_camera(p, PERSP[1])  # eye-only again, after the relight
            for i in range(2):  # the diffuse values were not touched by the moves
                diffuse = slice(12 * i, 12 * i + 6)
                assert np.array_equal(tri[:, diffuse], before[:, diffuse])
            assert not np.array_equal(tri, before)
            assert np.array_equal(tri, want_tri)
            assert np.array_equal(flags, want_flags)
            assert p.draws[0].shade.stats == fresh.draws[0].shade.stats
            assert max(p.draws[0].shade.stats["highlight_culled"]) > 0  # culling in play
    # a matte walia-singh has nothing that follows the eye: no setup at all
    with r.prepare(_scene("walia-singh", PERSP[0], specular=0.0)) as matte:
        monkeypatch.setattr(WaliaSingh, "setup", _refuse)
        r.set_camera(matte, PERSP[1])


def _refuse(self, args):
    raise AssertionError("the numpy setup ran for a move nothing depends on")
