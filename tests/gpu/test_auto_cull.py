"""``cull = "auto"``: back faces culled only where that cannot change a pixel.

On closed, outward-wound meshes seen from outside, a render with ``auto`` equals the one
with ``none`` but at rare silhouette pixels: where the rasterizer's coverage of a thin
front face at the contour leaves the pixel centre (or sample) to a back face behind it,
culling shows the next front face instead, a neighbour on the same surface. The tests
check that explanation pixel by pixel. Where culling would show — a hole, the eye inside,
the near plane cutting the mesh, a mesh inside out, a translucent one — ``auto`` draws
every face, as the same scene with ``back`` proves by differing.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from glshade import (
    Camera,
    Light,
    Material,
    Mesh,
    RenderSettings,
    Scene,
    SceneMesh,
    builtin,
    load_mesh,
)
from tests.helpers import EXAMPLES

OUTPUTS = ("color", "depth", "id", "triangle", "normal")
LIGHT = (Light(direction=(-1.0, -0.7, -0.5)),)


def _cameras(mesh):
    c = mesh.bounds.mean(axis=0)
    r = float(np.linalg.norm(mesh.bounds[1] - mesh.bounds[0]))
    eyes = [c + r * np.array([np.sin(a), 0.5 * np.cos(3 * a), np.cos(a)]) for a in (0.3, 2.0, 4.1)]
    cams = [Camera(eye=tuple(e), target=tuple(c), fov=38.0) for e in eyes]
    cams.append(
        Camera(
            "orthographic", eye=tuple(c + (0.0, 0.4 * r, 2.0 * r)), target=tuple(c), height=1.2 * r
        )
    )
    return cams


def _scene(mesh, camera, method, samples, cull, **material):
    return Scene(
        (SceneMesh(mesh, material=Material(specular=0.5, shininess=20.0, **material)),),
        LIGHT,
        camera=camera,
        render=RenderSettings(method=method, size=(96, 80), samples=samples, cull=cull),
    )


def _views(r, scene):
    got = {}
    for cull in ("none", "auto", "back"):
        with r.prepare(
            replace(scene, render=replace(scene.render, cull=cull)), outputs=",".join(OUTPUTS)
        ) as p:
            r.draw(p)
            v = r.read(p)
            got[cull] = (
                {o: np.array(v.output(o)) for o in OUTPUTS},
                v.info["draws"][0]["faces"][0],
            )
    return got


def _same(a, b):
    return all(np.array_equal(a[o], b[o], equal_nan=a[o].dtype.kind == "f") for o in OUTPUTS)


CLOSED = {"bunny": lambda: load_mesh(EXAMPLES / "bunny.obj"), "torus": lambda: builtin("torus")}


def _near(mask):
    """Pixels within one pixel of ``mask``."""
    out = np.zeros_like(mask)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            out |= np.roll(np.roll(mask, dy, axis=0), dx, axis=1)
    return out


def _back_facing(mesh, camera, forward):
    """(m,) bool: the faces turned away from the eye (orthographic: from -forward)."""
    t = mesh.vertices[mesh.faces]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    to_eye = np.asarray(camera.eye) - t.mean(axis=1) if not camera.orthographic else -forward
    return np.einsum("ij,ij->i", n, np.broadcast_to(to_eye, n.shape)) < 0


def _only_silhouette_changes(mesh, camera, forward, none, auto):
    """Every pixel where ``auto`` differs from ``none`` lies at the silhouette (within a
    pixel of one the mesh leaves partly or wholly uncovered); where its centre's triangle
    changed, ``none`` showed a back face there and ``auto`` a front face of about the same
    depth. Returns the number of changed pixels."""
    diff = np.zeros(none["id"].shape, dtype=bool)
    for o in OUTPUTS:
        d = ~((none[o] == auto[o]) | (np.isnan(none[o]) & np.isnan(auto[o])))
        diff |= d.any(axis=2) if d.ndim == 3 else d
    edge = _near(none["color"][..., 3] < 1.0)
    assert not (diff & ~edge).any(), np.argwhere(diff & ~edge)
    back = _back_facing(mesh, camera, forward)
    moved = diff & (none["triangle"] != auto["triangle"]) & (none["triangle"] >= 0)
    assert back[none["triangle"][moved]].all()
    shown = moved & (auto["triangle"] >= 0)
    assert not back[auto["triangle"][shown]].any()
    rel = np.abs(auto["depth"][shown] - none["depth"][shown]) / none["depth"][shown]
    assert (rel < 1e-3).all(), rel
    return int(diff.sum())


CLOSED = {"bunny": lambda: load_mesh(EXAMPLES / "bunny.obj"), "torus": lambda: builtin("torus")}


@pytest.mark.parametrize("samples", [0, 4])
@pytest.mark.parametrize("method", ["walia-singh", "phong", "gouraud", "lee-jen", "flat"])
@pytest.mark.parametrize("name", sorted(CLOSED))
def test_auto_culls_a_closed_mesh_and_changes_only_silhouette_pixels(
    glshade_gl, name, method, samples
):
    mesh = CLOSED[name]()
    changed = covered = 0
    for cam in _cameras(mesh):
        got = _views(glshade_gl, _scene(mesh, cam, method, samples, "none"))
        assert got["auto"][1] == "back" and got["none"][1] == "none"
        none, auto, back = got["none"][0], got["auto"][0], got["back"][0]
        assert _same(auto, back)  # auto is the culled draw
        forward = np.asarray(cam.target) - np.asarray(cam.eye)
        forward /= np.linalg.norm(forward)
        changed += _only_silhouette_changes(mesh, cam, forward, none, auto)
        covered += int((none["id"] == 0).sum())
        # a changed colour sample is one of the samples of a pixel: at most its share
        assert np.abs(auto["color"] - none["color"]).max() <= (1.0 if samples == 0 else 0.5)
    assert covered > 2000  # the mesh is in view
    assert changed <= 0.002 * covered


def _holed_sphere():
    s = builtin("sphere", segments=24, rings=13)
    t = s.vertices[s.faces].mean(axis=1)
    hole = t[:, 2] > 0.8 * np.abs(s.vertices[:, 2]).max()  # a cap facing +z removed
    return Mesh(s.vertices, s.faces[~hole], name="holed")


def _must_draw_all(r, mesh, cam, **material):
    got = _views(r, _scene(mesh, cam, "phong", 0, "none", **material))
    assert got["auto"][1] == "none"
    assert _same(got["auto"][0], got["none"][0])
    assert not _same(got["back"][0], got["none"][0])  # culling would have shown


def test_auto_draws_every_face_where_culling_would_show(glshade_gl):
    r = glshade_gl
    sphere = builtin("sphere", segments=24, rings=13)
    # a hole facing the camera: the inside shows through it
    _must_draw_all(r, _holed_sphere(), Camera(eye=(0.0, 0.3, 3.0), target=(0, 0, 0)))
    # the eye inside the sphere
    _must_draw_all(r, sphere, Camera(eye=(0.0, 0.1, 0.2), target=(0.0, 0.0, -1.0), fov=70.0))
    # the near plane cuts through the sphere's front
    _must_draw_all(r, sphere, Camera(eye=(0.0, 0.0, 2.0), target=(0, 0, 0), near=1.5, far=5.0))
    # the sphere inside out
    inverted = Mesh(sphere.vertices, sphere.faces[:, ::-1], name="inverted")
    _must_draw_all(r, inverted, Camera(eye=(0.0, 0.3, 3.0), target=(0, 0, 0)))


def test_auto_draws_every_face_of_a_translucent_mesh(glshade_gl):
    s = builtin("sphere", segments=24, rings=13)
    blended = Mesh(s.vertices, s.faces, name="glass", alpha_mode="BLEND", alpha=0.5)
    _must_draw_all(glshade_gl, blended, Camera(eye=(0.0, 0.3, 3.0), target=(0, 0, 0)))
