"""The render's extra outputs against the numpy oracle at pixel centres: depth against the
ray-cast distance (analytic sphere, and the mesh itself), mesh ids and triangle indices
exactly away from edges, normals within 1e-4."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from glshade import Camera, Light, Mesh, RenderSettings, Scene, SceneMesh, builtin, cpu
from glshade.errors import RenderError, SceneError
from glshade.gpu.outputs import parse_outputs
from glshade.scene import camera as cam_mod

SIZE = (64, 48)
PERSP = Camera(eye=(0.4, 0.9, 5.0), target=(0.0, 0.0, 0.0), fov=35.0)
ORTHO = Camera("orthographic", eye=(0.5, 1.0, 5.0), height=3.2)


def _two_spheres(method="phong", camera=PERSP, segments=24, rings=12, samples=0):
    a = builtin("sphere", segments=segments, rings=rings)
    b = Mesh(a.vertices * 0.6 + [1.1, 0.3, 0.8], a.faces, name="small")
    return Scene(
        (SceneMesh(a), SceneMesh(b)),
        (Light(direction=(-1.0, -1.0, -1.0)),),
        camera=camera,
        render=RenderSettings(method=method, size=SIZE, samples=samples),
    )


def _oracle(scene):
    frame = cam_mod.resolve(scene.camera, scene.bounds, SIZE, scene.points)
    tris = [m.mesh.vertices[m.mesh.faces] for m in scene.meshes]
    # "away from edges": pixel centres at least 0.05 px from every triangle edge
    tri, bary, amb = cpu.rasterize(np.concatenate(tris), frame, SIZE, False, edge_tol=0.05)
    return frame, tris, tri, bary, amb


def _pixel_rays(frame):
    """World ray origins and unit directions through every pixel centre (h, w, 3)."""
    w, h = SIZE
    ys, xs = np.mgrid[0:h, 0:w]
    ndc_x = (xs + 0.5) / w * 2 - 1
    ndc_y = 1 - (ys + 0.5) / h * 2
    inv = np.linalg.inv(frame.view_projection)

    def at(z):
        p = np.stack([ndc_x, ndc_y, np.full_like(ndc_x, z), np.ones_like(ndc_x)], -1) @ inv.T
        return p[..., :3] / p[..., 3:]

    near, far = at(-1.0), at(1.0)
    d = far - near
    return near, d / np.linalg.norm(d, axis=-1, keepdims=True)


@pytest.mark.parametrize("camera", [PERSP, ORTHO], ids=["perspective", "orthographic"])
def test_distance_is_the_ray_cast_distance_and_depth_its_z(glshade_gl, camera):
    scene = _two_spheres(camera=camera, segments=192, rings=96)
    res = glshade_gl.render(scene, outputs="color,depth,distance,mask")
    depth, mask = res.outputs["distance"], res.outputs["mask"]
    zdepth = res.outputs["depth"]
    assert depth.dtype == np.float32 and np.all(np.isinf(depth[~mask]))
    assert zdepth.dtype == np.float32 and np.all(np.isinf(zdepth[~mask]))
    frame = res.frame
    origin, d = _pixel_rays(frame)
    # the analytic unit sphere at the origin (id 0): nearest root of |o + t d|^2 = 1
    eye = frame.eye
    if camera.orthographic:
        # orthographic depth is along the view axis from the eye's plane
        start = origin - np.einsum("hwc,c->hw", origin - eye, frame.forward)[..., None] * d
    else:
        start = np.broadcast_to(eye, origin.shape)
    bq = np.einsum("hwc,hwc->hw", start, d)
    disc = bq**2 - (np.einsum("hwc,hwc->hw", start, start) - 1.0)
    t = -bq - np.sqrt(np.maximum(disc, 0.0))
    hit = start + t[..., None] * d
    facing = -np.einsum("hwc,hwc->hw", hit, d)  # cos between normal and ray
    # not behind the small sphere (centre c, radius 0.6), analytically too
    c = np.array([1.1, 0.3, 0.8])
    bc = np.einsum("hwc,hwc->hw", start - c, d)
    disc_c = bc**2 - (np.einsum("hwc,hwc->hw", start - c, start - c) - 0.36)
    tc = -bc - np.sqrt(np.maximum(disc_c, 0.0))
    clear = (disc_c < -0.05) | (tc > t + 0.05)
    sel = (disc > 0.05) & clear & (facing > 0.5) & mask
    assert sel.sum() > 300
    # the 192 x 96 mesh lies inside the sphere by at most its sagitta, 1 - cos(pi / 96)
    err = depth[sel] - t[sel]
    sagitta = 1 - np.cos(np.pi / 96)
    assert np.all(err > -1e-5) and np.all(err < 1.01 * sagitta / 0.5)
    assert err.max() > 0.2 * sagitta  # the facets are seen
    # z-depth: the same surface point's distance along the optical axis
    cos = np.einsum("hwc,c->hw", d, frame.forward)
    np.testing.assert_allclose(zdepth[sel], depth[sel] * cos[sel], rtol=3e-6)
    if not camera.orthographic:
        assert (depth[sel] - zdepth[sel]).max() > 1e-3  # off-axis rays: the two differ


@pytest.mark.parametrize("camera", [PERSP, ORTHO], ids=["perspective", "orthographic"])
def test_depth_ids_and_triangles_at_pixel_centres(glshade_gl, camera):
    scene = _two_spheres(camera=camera)
    res = glshade_gl.render(scene, outputs="depth,id,triangle,mask")
    out = res.outputs
    frame, tris, tri, bary, amb = _oracle(scene)
    first = len(tris[0])
    covered = tri >= 0
    np.testing.assert_array_equal(out["mask"][~amb], covered[~amb])
    ok = covered & ~amb
    assert ok.sum() > 500
    want_id = np.where(tri >= first, 1, 0)
    want_tri = np.where(tri >= first, tri - first, tri)
    np.testing.assert_array_equal(out["id"][ok], want_id[ok])
    np.testing.assert_array_equal(out["triangle"][ok], want_tri[ok])
    assert np.all(out["id"][~covered & ~amb] == -1)
    assert np.all(out["triangle"][~covered & ~amb] == -1)
    # depth of the mesh itself: the surface point of the pixel's barycentrics
    all_tri = np.concatenate(tris)
    p = np.einsum("hwk,hwkc->hwc", bary, all_tri[np.maximum(tri, 0)])
    want = np.einsum("hwc,c->hw", p - frame.eye, frame.forward)  # z-depth, both cameras
    np.testing.assert_allclose(out["depth"][ok], want[ok], rtol=2e-6)


def _normals_oracle(scene, method_normal):
    _, tris, tri, bary, amb = _oracle(scene)
    want = np.zeros(tri.shape + (3,))
    first = 0
    for item, t in zip(scene.meshes, tris, strict=True):
        sel = (tri >= first) & (tri < first + len(t))
        px = cpu.Pixels(
            item, t, tri[sel] - first, bary[sel], (), np.zeros(3), np.zeros(3), True, None
        )
        want[sel] = method_normal(px)
        first += len(t)
    return want, (tri >= 0) & ~amb


@pytest.mark.parametrize("space", ["world", "camera"])
@pytest.mark.parametrize(
    ("method", "normal", "tol"),
    [
        ("phong", lambda px: px.phong_normals(), 1e-4),
        ("flat", lambda px: px.face_normals[px.idx], 1e-4),
        # no per-pixel normal of their own: the normalized interpolation of the vertex
        # normals they are built on (walia-singh's corner keypoints), as phong's
        ("walia-singh", lambda px: px.phong_normals(), 1e-4),
        ("gouraud", lambda px: px.phong_normals(), 1e-4),
    ],
)
def test_normals_at_pixel_centres(glshade_gl, method, normal, tol, space):
    scene = _two_spheres(method=method)
    res = glshade_gl.render(scene, outputs="normal", normal_space=space)
    got = res.outputs["normal"]
    want, ok = _normals_oracle(scene, normal)
    if space == "camera":
        want = want @ res.frame.view[:3, :3].T
    assert got.shape == SIZE[::-1] + (3,) and ok.sum() > 500
    err = np.linalg.norm(got[ok] - want[ok], axis=-1)
    assert err.max() < tol


@pytest.mark.parametrize("method", ["walia-singh", "phong"])
def test_outputs_with_msaa_are_those_of_the_pixel_centres(glshade_gl, method):
    """With MSAA every output but colour is the pixel centre's value, bit for bit what a
    render without MSAA gives (no sample of a neighbour, no blend with the background),
    while the colour is anti-aliased."""
    names = "color,depth,distance,normal,id,triangle,mask"
    aa = glshade_gl.render(_two_spheres(method=method, samples=4), outputs=names)
    centre = glshade_gl.render(_two_spheres(method=method, samples=0), outputs=names)
    for name in names.split(",")[1:]:
        assert aa.outputs[name].tobytes() == centre.outputs[name].tobytes(), name
    np.testing.assert_array_equal(aa.mask, centre.outputs["mask"])
    # the colour is not: edge pixels carry partial coverage in alpha
    alpha = aa.color[..., 3]
    assert np.count_nonzero((alpha > 0.05) & (alpha < 0.95)) > 50
    n = aa.outputs["normal"][aa.outputs["mask"]]
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-5)


def test_set_camera_moves_the_outputs_too(glshade_gl):
    scene = _two_spheres()
    other = Camera(eye=(-3.0, 1.0, 3.5), fov=35.0)
    with glshade_gl.prepare(scene, outputs="depth,normal,id") as p:
        glshade_gl.set_camera(p, other)
        glshade_gl.draw(p)
        moved = glshade_gl.read(p)
    fresh = glshade_gl.render(
        Scene(scene.meshes, scene.lights, other, scene.render), outputs="depth,normal,id"
    )
    for name in ("depth", "normal", "id"):
        assert moved.outputs[name].tobytes() == fresh.outputs[name].tobytes()
    assert moved.color.tobytes() == fresh.color.tobytes()


def test_colour_is_unchanged_by_the_outputs(glshade_gl):
    scene = _two_spheres(method="walia-singh")
    plain = glshade_gl.render(scene)
    full = glshade_gl.render(scene, outputs="color,depth,normal,id,triangle,mask")
    assert plain.color.tobytes() == full.color.tobytes()
    assert plain.outputs == {}
    with pytest.raises(RenderError, match="'depth' was not rendered"):
        plain.output("depth")
    assert full.output("color") is full.color


@pytest.mark.parametrize(
    ("text", "message"),
    [("color,dpeth", "'dpeth' is not an output"), (",", "--outputs is empty")],
)
def test_unknown_output_names(text, message):
    with pytest.raises(SceneError, match=message):
        parse_outputs(text)


def test_outputs_are_in_canonical_order():
    assert parse_outputs("mask,depth,color") == ("color", "depth", "mask")
    assert parse_outputs(None) == ("color",)


def test_triangle_indices_survive_a_chunked_draw(glshade_gl):
    """A per-triangle texture past GL_MAX_TEXTURE_SIZE draws in several calls, each with
    gl_PrimitiveID from 0: the triangle output adds the chunk's first triangle."""
    scene = Scene(
        (SceneMesh(builtin("sphere")),),
        tuple(Light("point", position=(1.0, 2.0 - 0.1 * i, 3.0)) for i in range(16)),
        render=RenderSettings(method="walia-singh", size=SIZE, samples=0),
    )
    overrides = {"texture": True, "vertex_fetch": False}
    whole = glshade_gl.render(scene, variant_overrides=overrides, outputs="triangle,id")
    before = glshade_gl.limits
    try:
        glshade_gl.limits = replace(before, max_texture_size=16)
        with glshade_gl.prepare(scene, variant_overrides=overrides, outputs="triangle,id") as p:
            assert len(p.draws[0].chunks) > 5
            glshade_gl.draw(p)
            split = glshade_gl.read(p)
    finally:
        glshade_gl.limits = before
    assert whole.outputs["triangle"].max() > 100
    np.testing.assert_array_equal(split.outputs["triangle"], whole.outputs["triangle"])
    np.testing.assert_array_equal(split.color, whole.color)
