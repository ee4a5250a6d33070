"""Per-triangle data fetched per pixel at gl_PrimitiveID (the draw of a large mesh) give
the pictures of the flat attributes bit for bit: the same float32 values reach the same
expressions, only by another road."""

from __future__ import annotations

import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin

PIXEL = {"texture": True, "vertex_fetch": False}
ATTRIBUTES = {"texture": False}
OUTS = "color,depth,normal,triangle,mask"


def _scene(method, samples, lights=1):
    light = (
        Light(direction=(-1.0, -0.8, -1.2)),
        Light("point", position=(1.5, 2.0, 2.5), intensity=0.5),
    )
    return Scene(
        (SceneMesh(builtin("torus", segments=40, rings=20), material=Material(shininess=40)),),
        light[:lights],
        Camera(eye=(0.4, 1.8, 2.6), fov=40.0),
        RenderSettings(method=method, size=(64, 48), samples=samples),
    )


@pytest.mark.parametrize("samples", [0, 4])
@pytest.mark.parametrize(
    ("method", "lights"),
    [("walia-singh", 1), ("walia-singh", 2), ("lee-jen", 1), ("flat", 1), ("pn-triangles", 1)],
)
def test_pixel_fetch_equals_the_attributes(glshade_gl, method, lights, samples):
    scene = _scene(method, samples, lights)
    a = glshade_gl.render(scene, variant_overrides=ATTRIBUTES, outputs=OUTS)
    b = glshade_gl.render(scene, variant_overrides=PIXEL, outputs=OUTS)
    assert not a.info["draws"][0]["defines"].get("TRI_TEXTURE")
    defines = b.info["draws"][0]["defines"]
    assert defines["TRI_TEXTURE"] and not defines.get("TRI_VERTEX_FETCH")
    assert a.color.tobytes() == b.color.tobytes()
    for name in OUTS.split(",")[1:]:
        assert a.outputs[name].tobytes() == b.outputs[name].tobytes(), name
