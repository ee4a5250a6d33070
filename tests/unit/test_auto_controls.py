"""``controls = "auto"``: GPU control values where the rule says (a big mesh or many
lights) and the source fits the context, numpy elsewhere; never an error of its own."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from glshade.errors import RenderError
from glshade.gpu.limits import GLLimits
from glshade.methods import variant as variant_mod
from glshade.scene.camera import resolve
from glshade.scene.model import Camera, Light, Material, RenderSettings

CAMERA = Camera(eye=(0.0, 0.3, 3.2))
BOUNDS = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])


def _variant(controls, n_lights, triangles, method="walia-singh", limits=None, size=64):
    settings = RenderSettings(method=method, size=(size, size), controls=controls)
    lights = tuple(Light(direction=(-1.0, -0.2 * i, -1.0)) for i in range(n_lights))
    frame = resolve(CAMERA, BOUNDS, settings.size)
    return variant_mod.choose_variant(
        settings, lights, Material(), frame, limits, triangles=triangles
    )


@pytest.mark.parametrize(
    ("n_lights", "triangles", "gpu"),
    [
        (1, 3_000, False),  # small mesh, one light: numpy
        (1, variant_mod.AUTO_GPU_RULE[0] - 1, False),
        (1, variant_mod.AUTO_GPU_RULE[0], True),  # big mesh
        (variant_mod.AUTO_GPU_RULE[1] - 1, 1_000, False),
        (variant_mod.AUTO_GPU_RULE[1], 1_000, True),  # many lights
    ],
)
def test_auto_follows_the_rule(n_lights, triangles, gpu):
    v = _variant("auto", n_lights, triangles, size=1024)
    assert v.gpu_controls is gpu
    assert variant_mod.auto_gpu(triangles, n_lights) is gpu
    # and it is then the same variant as naming the choice
    named = _variant("gpu" if gpu else "cpu", n_lights, triangles, size=1024)
    assert replace(v, method=named.method) == named


@pytest.mark.parametrize(("side", "gpu"), [(256, True), (257, False), (64, True), (1024, False)])
def test_auto_takes_the_gpu_for_a_small_image(side, gpu):
    # a small mesh and one light: the GPU up to 256x256 pixels, numpy above
    assert variant_mod.AUTO_GPU_RULE[2] == 256 * 256
    v = _variant("auto", 1, 3_000, size=side)
    assert v.gpu_controls is gpu
    assert variant_mod.auto_gpu(3_000, 1, side * side) is gpu
    assert variant_mod.auto_gpu(3_000, 1) is False  # no size known: the mesh and lights


def test_auto_takes_numpy_where_the_gpu_would_form_the_values_per_pixel():
    # 4 lights on more corners than pixels: "gpu" forms them per pixel, "auto" takes numpy
    assert _variant("gpu", 4, 1_000_000, size=256).per_pixel
    v = _variant("auto", 4, 1_000_000, size=256)
    assert not v.gpu_controls and not v.per_pixel
    assert v == _variant("cpu", 4, 1_000_000, size=256)
    assert _variant("auto", 4, 1_000, size=256).gpu_controls  # at the corners: the GPU


def test_auto_takes_numpy_where_the_gpu_source_does_not_fit():
    tight = replace(GLLimits(), max_vertex_attribs=4)  # the 7-vec4 source cannot go up
    with pytest.raises(RenderError, match="use controls = cpu"):
        _variant("gpu", 1, 1_000_000, limits=tight)
    v = _variant("auto", 1, 1_000_000, limits=tight)
    assert not v.gpu_controls and v.src_floats == 0
    assert v == _variant("cpu", 1, 1_000_000, limits=tight)


def test_auto_on_a_method_without_gpu_controls_is_numpy():
    assert not _variant("auto", 8, 1_000_000, method="phong").gpu_controls
