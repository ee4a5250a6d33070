"""A draw split into calls that each finish before the next (what a software rasterizer
gets, so that it holds one call's binned triangles at a time) gives the pictures of one
call bit for bit, the triangle output included (its ids count on across the calls)."""

from __future__ import annotations

import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin
from glshade.gpu import upload
from glshade.gpu.limits import GLLimits

OUTS = "depth,normal,triangle"
PATHS = {
    "attributes": {"texture": False},
    "texture-vertex": {"texture": True, "vertex_fetch": True},
    "texture-pixel": {"texture": True, "vertex_fetch": False},
}


def _scene(method: str, samples: int) -> Scene:
    mesh = SceneMesh(builtin("torus", segments=40, rings=20), material=Material(shininess=40))
    return Scene(
        (mesh,),
        (Light(direction=(-1.0, -0.8, -1.2)),),
        Camera(eye=(0.4, 1.8, 2.6), fov=40.0),
        RenderSettings(method=method, size=(64, 48), samples=samples),
    )


def _frames(r, scene, overrides, step, monkeypatch):
    """The colour and outputs of one call, then of calls of ``step`` triangles, from one
    prepared scene; the calls of that last frame, the triangles, and the calls a frame
    that :meth:`Prepared.stats` tells."""
    calls = []
    real = upload.VertexArray.render

    def render(self, prog, first=0, vertices=-1, index=None):
        calls.append((first, vertices))
        return real(self, prog, first, vertices, index)

    monkeypatch.setattr(upload.VertexArray, "render", render)
    got = []
    with r.prepare(scene, variant_overrides=overrides, outputs=OUTS) as p:
        (d,) = p.draws
        for n in (0, step):
            d.buffers.call_triangles = n
            calls.clear()
            r.draw(p)
            res = r.read(p)
            got.append((res.color.tobytes(), {k: v.tobytes() for k, v in res.outputs.items()}))
        return got, list(calls), d.geom.count, p.stats().draws[0].draw_calls


@pytest.mark.parametrize("samples", [0, 4])
@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("walia-singh", "attributes"),
        ("walia-singh", "texture-vertex"),
        ("walia-singh", "texture-pixel"),
        ("phong", "attributes"),
    ],
)
def test_calls_give_the_pictures_of_one_call(glshade_gl, monkeypatch, method, path, samples):
    scene = _scene(method, samples)
    (one, split), calls, m, told = _frames(glshade_gl, scene, PATHS[path], 333, monkeypatch)
    assert split[0] == one[0]
    assert split[1].keys() == one[1].keys() == set(OUTS.split(","))
    for name in one[1]:
        assert split[1][name] == one[1][name], name
    passes = 2 if samples else 1  # the data pass draws again under MSAA
    assert told * passes == len(calls)
    if path == "texture-pixel":  # gl_PrimitiveID counts per call: one call a texture chunk
        assert len(calls) == passes
    else:
        per_pass = -(-m // 333)
        assert per_pass > 4 and len(calls) == passes * per_pass
        assert calls[:per_pass] == [(3 * a, 3 * min(333, m - a)) for a in range(0, m, 333)]


@pytest.mark.parametrize(
    ("renderer", "expected"),
    [
        ("llvmpipe (LLVM 15.0.6, 256 bits)", upload.SOFTWARE_CALL_TRIANGLES),
        ("softpipe", upload.SOFTWARE_CALL_TRIANGLES),
        ("NVIDIA GeForce RTX 3080/PCIe/SSE2", 0),
        ("", 0),
    ],
)
def test_software_rasterizers_draw_in_calls(renderer, expected):
    assert upload.call_triangles(GLLimits(renderer=renderer)) == expected
