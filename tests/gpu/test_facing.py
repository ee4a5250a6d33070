"""Back faces left out on the host (:mod:`glshade.gpu.facing`): the winding determinant
from the minors equals the clip-space one, only triangles wound clockwise on the screen are
left out, and the prepared views draw the same pictures bit for bit with and without it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin
from glshade.geometry import normals
from glshade.geometry.setup import Geometry
from glshade.gpu import facing
from glshade.scene.camera import resolve
from tests.helpers import EXAMPLES

BOUNDS = np.array([[-2.0, -2.0, -2.0], [2.0, 2.0, 2.0]])
LIGHTS = (Light(direction=(-1.0, -0.7, -0.5)), Light("point", position=(1.5, 2.0, 2.5)))


def _geometry(triangles: np.ndarray) -> Geometry:
    return Geometry(normals.CornerRows.of(triangles), np.empty((0, 3)))


def _clip_det(triangles: np.ndarray, mvp: np.ndarray) -> np.ndarray:
    """det of each triangle's clip-space (x, y, w) rows, in float64."""
    h = np.concatenate([triangles, np.ones((*triangles.shape[:2], 1))], axis=2)
    clip = h @ mvp.T  # (m, 3, 4)
    return np.linalg.det(clip[:, :, [0, 1, 3]])


def _cameras():
    out = [
        Camera(eye=(0.3, 0.5, 3.0), fov=40.0),
        Camera(eye=(-2.0, -0.4, 0.6), target=(0.1, 0.0, -0.2), fov=70.0),
        Camera("orthographic", eye=(0.5, 2.5, 1.0), height=2.5),
        Camera(eye=(0.0, 0.0, 0.2), fov=90.0, near=0.05),  # among the triangles
    ]
    return out


@pytest.mark.parametrize("cam", range(4))
def test_the_minors_give_the_clip_space_winding(cam):
    rng = np.random.default_rng(cam)
    tris = rng.normal(size=(4000, 3, 3))
    tris[:, 1:] = tris[:, :1] + 0.05 * rng.normal(size=(4000, 2, 3))  # small ones too
    frame = resolve(_cameras()[cam], BOUNDS, (100, 100))
    mvp = frame.view_projection
    want = _clip_det(tris, mvp)
    m = facing.minors(_geometry(tris))
    got = m.astype(np.float64).T @ facing.view_minors(mvp)
    np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-6 * np.abs(want).max())


@pytest.mark.parametrize("cam", range(4))
def test_only_triangles_wound_clockwise_are_left_out(cam):
    rng = np.random.default_rng(10 + cam)
    tris = rng.normal(size=(5000, 3, 3))
    # nearly edge-on ones: a third corner just off the line of sight's plane
    tris[:200, 2] = tris[:200, 0] + 1e-4 * rng.normal(size=(200, 3))
    mvp = resolve(_cameras()[cam], BOUNDS, (100, 100)).view_projection
    m = facing.minors(_geometry(tris))
    keep = facing.front_or_near(m, np.abs(m), mvp)
    det = _clip_det(tris, mvp)
    left_out = np.setdiff1d(np.arange(len(tris)), keep)
    assert np.all(det[left_out] < 0), "a triangle that may face the eye was left out"
    assert np.all(det[det > 0] > 0) and np.isin(np.flatnonzero(det > 0), keep).all()
    # and about half are left out: the filter does its job
    assert 0.3 * len(tris) < len(left_out) < 0.7 * len(tris)
    # the tolerance keeps those within a hair of edge-on, whichever way they face
    scale = np.abs(m.astype(np.float64)).T @ np.abs(facing.view_minors(mvp))
    near = np.abs(det) < 0.5 * facing.TOLERANCE * scale
    assert np.isin(np.flatnonzero(near), keep).all()


def _scene(mesh, camera, controls, samples, method="walia-singh"):
    mat = Material(color=(0.8, 0.6, 0.4), specular=0.5, shininess=24.0)
    return Scene(
        (SceneMesh(mesh, material=mat),),
        LIGHTS,
        camera,
        RenderSettings(
            method=method, size=(96, 80), samples=samples, controls=controls, cull="auto"
        ),
    )


def _orbit(mesh, n, orthographic=False):
    c = mesh.bounds.mean(axis=0)
    r = float(np.linalg.norm(mesh.bounds[1] - mesh.bounds[0]))
    for a in np.linspace(0.0, 2 * np.pi, n, endpoint=False):
        d = np.array([np.cos(a), 0.6 * np.sin(2 * a), np.sin(a)])
        eye = tuple(c + 1.6 * r * d / np.linalg.norm(d))
        if orthographic:
            yield Camera("orthographic", eye=eye, target=tuple(c), height=r)
        else:
            yield Camera(eye=eye, target=tuple(c), fov=40.0)


def _views(r, scene, mesh, outputs, monkeypatch):
    """The views of a perspective and an orthographic orbit, each drawn with and without
    the host's facing test: pairs of results, and the triangle counts the index buffer
    held."""
    got, counts = [], []
    for ortho in (False, True):
        cams = list(_orbit(mesh, 5, ortho))
        with r.prepare(replace(scene, camera=cams[0]), outputs=outputs) as p:
            for cam in cams:
                r.set_camera(p, cam)
                pair = []
                for enabled in (True, False):
                    monkeypatch.setattr(facing, "ENABLED", enabled)
                    r.draw(p)
                    pair.append(r.read(p))
                fs = p.draws[0].buffers.facing
                counts.append(None if fs is None else fs.count)
                got.append(pair)
    return got, counts


@pytest.mark.parametrize("samples", [0, 4])
@pytest.mark.parametrize("controls", ["gpu", "cpu"])
@pytest.mark.parametrize("method", ["walia-singh", "phong"])
def test_prepared_views_are_the_same_with_back_faces_left_out(
    glshade_gl, monkeypatch, method, controls, samples
):
    mesh = builtin("icosphere", level=4)
    scene = _scene(mesh, None, controls, samples, method)
    got, counts = _views(glshade_gl, scene, mesh, "color,depth,normal,id,mask", monkeypatch)
    m = len(mesh.faces)
    assert all(c is not None and 0.3 * m < c < 0.7 * m for c in counts), counts
    for on, off in got:
        assert np.array_equal(on.color, off.color)
        assert np.array_equal(on.depth, off.depth)  # the window depth
        for name in ("depth", "normal", "id", "mask"):
            assert np.array_equal(on.output(name), off.output(name)), name


def test_the_subdivided_bunny_is_the_same_in_8_bit_colour(glshade_gl, monkeypatch):
    import trimesh

    tm = trimesh.load(EXAMPLES / "bunny.obj", force="mesh", process=False).subdivide()
    from glshade import Mesh

    mesh = Mesh(np.asarray(tm.vertices), np.asarray(tm.faces))
    scene = _scene(mesh, None, "gpu", 4)
    scene = replace(scene, render=replace(scene.render, size=(256, 256)))
    cams = list(_orbit(mesh, 8))
    with glshade_gl.prepare(replace(scene, camera=cams[0]), outputs="color,depth") as p:
        for cam in cams:
            glshade_gl.set_camera(p, cam)
            pair = []
            for enabled in (True, False):
                monkeypatch.setattr(facing, "ENABLED", enabled)
                glshade_gl.draw(p, resolve=False)
                pair.append(glshade_gl.read(p, color="srgb8"))
            assert np.array_equal(pair[0].color8, pair[1].color8)
            assert np.array_equal(pair[0].depth, pair[1].depth)
        assert p.draws[0].buffers.facing is not None


def test_the_eye_inside_a_culled_sphere_draws_nothing(glshade_gl, monkeypatch):
    mesh = builtin("icosphere", level=4)
    inside = Camera(eye=(0.0, 0.0, 0.1), target=(0.0, 0.0, -1.0), fov=60.0, near=0.01)
    scene = _scene(mesh, inside, "gpu", 0)
    scene = replace(scene, render=replace(scene.render, cull="back"))
    with glshade_gl.prepare(scene, outputs="color,mask") as p:
        glshade_gl.draw(p)
        res = glshade_gl.read(p)
        assert p.draws[0].buffers.facing.count == 0
        assert not res.mask.any()
        monkeypatch.setattr(facing, "ENABLED", False)
        glshade_gl.draw(p)
        assert not glshade_gl.read(p).mask.any()  # the GL culls every face too


def test_where_the_host_leaves_no_faces_out(glshade_gl):
    mesh = builtin("icosphere", level=4)
    scene = _scene(mesh, None, "gpu", 0)
    # the triangle output counts triangles by gl_PrimitiveID: every face goes to the GL
    with glshade_gl.prepare(scene, outputs="color,triangle") as p:
        glshade_gl.draw(p)
        assert p.draws[0].buffers.facing is None
        assert not p.draws[0].faces_on_host
    # a mesh too small to pay
    small = builtin("icosphere", level=2)
    with glshade_gl.prepare(_scene(small, None, "gpu", 0)) as p:
        glshade_gl.draw(p)
        assert p.draws[0].buffers.facing is None
    # without culling the GL gets every face
    with glshade_gl.prepare(
        replace(scene, render=replace(scene.render, cull="none")), outputs="color"
    ) as p:
        glshade_gl.draw(p)
        assert p.draws[0].buffers.facing is None


def test_a_split_draw_of_the_faces_left_is_the_same(glshade_gl, monkeypatch):
    """On a software rasterizer the calls hold ``call_triangles`` each: the index buffer's
    triangles go in calls of that many too, each finished before the next."""
    from glshade.gpu import vertex_array

    calls = []
    real = vertex_array.VertexArray.render

    def render(self, prog, first=0, vertices=-1, index=None):
        calls.append((first, vertices, index is not None))
        return real(self, prog, first, vertices, index)

    monkeypatch.setattr(vertex_array.VertexArray, "render", render)
    mesh = builtin("icosphere", level=4)
    scene = _scene(mesh, None, "gpu", 4)
    got = []
    with glshade_gl.prepare(scene, outputs="color,depth") as p:
        (d,) = p.draws
        for step in (0, 700):
            d.buffers.call_triangles = step
            calls.clear()
            glshade_gl.draw(p)
            got.append(glshade_gl.read(p))
        n = d.buffers.facing.count
    assert np.array_equal(got[0].color, got[1].color)
    assert np.array_equal(got[0].output("depth"), got[1].output("depth"))
    # the last frame: both passes (colour, data) in calls of 700 triangles through the index
    per_pass = -(-n // 700)
    assert len(calls) == 2 * per_pass and all(indexed for _, _, indexed in calls)
    firsts = [first for first, _, _ in calls[:per_pass]]
    assert firsts == [3 * 700 * k for k in range(per_pass)]
    assert sum(v for _, v, _ in calls[:per_pass]) == 3 * n
