"""The Khronos glTF sample models in tests/data (licences in tests/data/LICENSES.md)
rendered under every method with a numpy evaluation: the GPU against the oracle, no NaN,
and per model something the file decides that could come out wrong (coverage where the
triangles are, the side culled, a colour from the file's factors or vertex colours).
"""

from pathlib import Path

import numpy as np
import pytest

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, cpu
from glshade.meshes import load_meshes
from glshade.methods.registry import get_method, method_names

DATA = Path(__file__).resolve().parents[1] / "data"
SHADED = [name for name in method_names(reference=False) if get_method(name).evaluate is not None]
LIGHT = np.array([-0.3, -0.4, -1.0])  # travels towards -z: lights what faces +z
KA, KD = 0.1, 0.8


def _ortho(eye, height=2.4, target=(0.0, 0.0, 0.0)):
    return Camera("orthographic", eye=eye, target=target, up=(0, 1, 0), height=height)


def _render(glshade_gl, items, method, camera, size=(48, 48), light=LIGHT):
    scene = Scene(
        tuple(items),
        (Light(direction=tuple(light)),),
        camera,
        RenderSettings(method=method, size=size, samples=0),
    )
    got, oracle = glshade_gl.render(scene), cpu.render(scene)
    assert np.isfinite(got.color).all() and np.isfinite(oracle.color).all()
    ok = ~oracle.ambiguous
    assert np.array_equal(got.mask[ok], oracle.covered[ok]), "coverage differs"
    both = got.mask & oracle.covered & ok
    if both.any():
        err = np.abs(got.color[..., :3] - oracle.color[..., :3])[both].max()
        assert err < 2e-4, err
    return got, oracle


def _pixel_centres(camera, size, height):
    """(h, w, 2) the world x, y of each pixel centre of an orthographic camera on z."""
    w, h = size
    xs = (np.arange(w) + 0.5) / w * height - height / 2 + camera.target[0]
    ys = height / 2 - (np.arange(h) + 0.5) / h * height + camera.target[1]
    return np.stack(np.meshgrid(xs, ys), axis=-1)


@pytest.mark.parametrize("method", SHADED)
def test_triangle_covers_its_half_square_and_only_from_the_front(glshade_gl, method):
    # Triangle (CC0): (0,0,0), (1,0,0), (0,1,0), no normals, no material
    (part,) = load_meshes(DATA / "Triangle.gltf")
    assert part.normals is None and SceneMesh(part).material.color == (1.0, 1.0, 1.0)
    cam = _ortho((0.5, 0.5, 3.0), 1.2, (0.5, 0.5, 0.0))
    got, oracle = _render(glshade_gl, [SceneMesh(part)], method, cam)
    p = _pixel_centres(cam, (48, 48), 1.2)
    inside = (p[..., 0] > 0.02) & (p[..., 1] > 0.02) & (p[..., 0] + p[..., 1] < 0.98)
    outside = (p[..., 0] < -0.02) | (p[..., 1] < -0.02) | (p[..., 0] + p[..., 1] > 1.02)
    assert got.mask[inside].all() and not got.mask[outside].any()
    # the glTF default material is one-sided: from behind, nothing
    back = _ortho((0.5, 0.5, -3.0), 1.2, (0.5, 0.5, 0.0))
    hidden, _ = _render(glshade_gl, [SceneMesh(part)], method, back)
    assert not hidden.mask.any()


@pytest.mark.parametrize("method", SHADED)
def test_simple_meshes_draws_one_mesh_at_two_nodes(glshade_gl, method):
    # SimpleMeshes (CC0): the triangle twice, the second node translated by x + 1
    parts = load_meshes(DATA / "SimpleMeshes.gltf")
    assert len(parts) == 2
    assert np.allclose(parts[1].vertices - parts[0].vertices, (1.0, 0.0, 0.0))
    cam = _ortho((1.0, 0.5, 3.0), 2.2, (1.0, 0.5, 0.0))
    got, _ = _render(
        glshade_gl,
        [SceneMesh(q, material=Material(specular=0.0)) for q in parts],
        method,
        cam,
        size=(64, 64),
    )
    p = _pixel_centres(cam, (64, 64), 2.2)
    for dx in (0.0, 1.0):
        x = p[..., 0] - dx
        inside = (x > 0.03) & (p[..., 1] > 0.03) & (x + p[..., 1] < 0.97)
        assert got.mask[inside].all()
    # the file's normals (+z) light both alike: one colour over the covered pixels
    c = got.color[got.mask][:, :3]
    assert np.ptp(c, axis=0).max() < 1e-4


@pytest.mark.parametrize("method", SHADED)
def test_box_shows_its_red_factor_lit_by_the_face_normal(glshade_gl, method):
    # Box (CC-BY 4.0, Cesium): baseColorFactor (0.8, 0, 0), a node rotating -90 deg about x
    (part,) = load_meshes(DATA / "Box.gltf")
    color = SceneMesh(part).material.color
    assert color == pytest.approx((0.8, 0.0, 0.0))
    matte = Material(color=color, ambient=KA, diffuse=KD, specular=0.0)
    cam = _ortho((0.0, 0.0, 3.0), 1.6)
    got, _ = _render(glshade_gl, [SceneMesh(part, material=matte)], method, cam)
    # the face seen is z = +0.5, normal +z: I = Cm (ka + kd N.L)
    nl = -LIGHT[2] / np.linalg.norm(LIGHT)
    centre = got.color[20:28, 20:28, :3].reshape(-1, 3)
    assert np.allclose(centre, np.array(color) * (KA + KD * nl), atol=2e-4)
    # the box fills +-0.5 of the 1.6 wide view: 30 of the 48 pixels
    rows = np.flatnonzero(got.mask[24])
    assert (rows.min(), rows.max()) == (9, 38)


@pytest.mark.parametrize("method", SHADED)
def test_box_vertex_colors_reach_the_pixels(glshade_gl, method):
    # BoxVertexColors (CC0): the unit cube [0, 1]^3, each corner coloured, COLOR_0 float
    (part,) = load_meshes(DATA / "BoxVertexColors.gltf")
    assert part.colors is not None and len(np.unique(part.colors, axis=0)) > 4
    unlit = Material(color=(1.0, 1.0, 1.0), ambient=1.0, diffuse=0.0, specular=0.0)
    cam = _ortho((0.5, 0.5, 3.0), 1.2, (0.5, 0.5, 0.5))
    got, oracle = _render(glshade_gl, [SceneMesh(part, material=unlit)], method, cam)
    # unlit: the colour at a pixel is the vertex colours interpolated linearly over the
    # z = 1 face's triangle that holds the pixel centre
    tris = part.faces[(part.vertices[part.faces][:, :, 2] == 1.0).all(axis=1)]
    assert len(tris) == 2
    p = _pixel_centres(cam, (48, 48), 1.2)
    for row, col in ((10, 10), (10, 37), (37, 10), (37, 37), (20, 30)):
        x = p[row, col]
        for f in tris:
            a, b, c = part.vertices[f][:, :2]
            m = np.column_stack([b - a, c - a])
            l1, l2 = np.linalg.solve(m, x - a)
            if min(l1, l2, 1 - l1 - l2) >= 0:
                expect = (1 - l1 - l2) * part.colors[f[0]] + l1 * part.colors[f[1]]
                expect = expect + l2 * part.colors[f[2]]
        assert np.allclose(got.color[row, col, :3], expect, atol=1e-4), (row, col)
    assert np.ptp(got.color[got.mask][:, :3], axis=0).max() > 0.5


# --- BoxTextured minified: mipmaps and the level of detail -------------------------------------

BOX_VIEWS = [
    Camera("orthographic", eye=(1.5, 1.2, 2.0), target=(0, 0, 0), up=(0, 1, 0), height=2.0),
    Camera("perspective", eye=(2.5, 0.4, 1.0), target=(0, 0, 0), up=(0, 1, 0), fov=40.0),
]
#: the largest difference measured with the specification's exact log2 (Mesa llvmpipe,
#: whose level of detail is 0.5 * a piecewise-linear log2(rho^2)): 0.019 over the methods,
#: the *_MIPMAP_LINEAR filters, three views and three sizes (benchmarks/texture_lod.py)
SPEC_LOD_BOUND = 0.03
#: filters that take the nearest texel of a level: where a pixel centre's coordinate falls
#: on a texel boundary of that level (to float rounding), GPU and oracle may take
#: neighbouring texels; measured 1 to 18 of about 900 pixels in the orthographic view
NEAREST_TIES = 0.03


def _lod_errors(got, oracle, inner, nearest: bool, bound: float) -> None:
    err = np.abs(got.color[..., :3] - oracle.color[..., :3]).max(axis=-1)[inner]
    if nearest:
        assert (err > 1e-4).mean() < NEAREST_TIES, (err > 1e-4).mean()
    else:
        assert err.max() < bound, err.max()


@pytest.mark.parametrize("method", SHADED)
@pytest.mark.parametrize(
    "min_filter", ["LINEAR_MIPMAP_LINEAR", "LINEAR_MIPMAP_NEAREST", "NEAREST_MIPMAP_NEAREST"]
)
@pytest.mark.parametrize("view", [0, 1])
def test_box_textured_minified_matches_the_oracle_per_pixel(
    glshade_gl, monkeypatch, method, min_filter, view
):
    # BoxTextured (CC-BY 4.0, Cesium): a 256^2 texture on a box drawn 48 pixels wide, so
    # the texture is minified (lambda about 2) and read from its mipmaps
    from dataclasses import replace

    from scipy import ndimage

    from glshade.geometry import surface
    from glshade.meshes import texture as tex

    (part,) = load_meshes(DATA / "BoxTextured.gltf")
    mesh = replace(part, sampler=replace(part.sampler, min_filter=min_filter))
    scene = Scene(
        (SceneMesh(mesh),),
        (Light(direction=tuple(LIGHT)),),
        BOX_VIEWS[view],
        RenderSettings(method=method, size=(48, 48), samples=0),
    )
    got = glshade_gl.render(scene)
    oracle = cpu.render(scene)
    # away from the edges: one pixel in from the silhouette, off the triangle edges
    inner = ndimage.binary_erosion(oracle.covered, iterations=1) & ~oracle.ambiguous & got.mask
    assert inner.sum() > 300
    nearest = min_filter.startswith("NEAREST")
    _lod_errors(got, oracle, inner, nearest, SPEC_LOD_BOUND)
    # the base level alone (an oracle without the level of detail) is far off
    monkeypatch.setattr(surface, "_sample", lambda t, uv, sampler, grad: tex.sample(t, uv, sampler))
    far = np.abs(got.color[..., :3] - cpu.render(scene).color[..., :3]).max(axis=-1)[inner]
    assert far.max() > 0.1
    monkeypatch.undo()
    if "llvmpipe" in got.info["renderer"]:
        # llvmpipe's own approximation of lambda: the oracle then agrees to float precision
        monkeypatch.setattr(tex, "LOD_RULE", "llvmpipe")
        _lod_errors(got, cpu.render(scene), inner, nearest, 1e-4)


@pytest.mark.parametrize("method", SHADED)
def test_texture_coordinate_test_puts_each_corner_where_its_name_says(
    glshade_gl, monkeypatch, method
):
    # TextureCoordinateTest (CC-BY 4.0, Analytical Graphics / Ed Mackey): four textured
    # quads facing -z, named by the corner of the image (and of the view from -z) they
    # show, in front of a grey plane; every material double-sided
    from glshade.meshes import texture as tex

    parts = load_meshes(DATA / "TextureCoordinateTest.gltf")
    assert len(parts) == 10 and all(p.cull == "back" for p in parts)
    corners = {"TopLeft": (0, 1), "TopRight": (1, 1), "BottomLeft": (0, 0), "BottomRight": (1, 0)}
    for p in parts:
        key = p.name.split(":")[1].removesuffix("Node").removesuffix("Node (back)")
        if key in corners:  # glTF's v points down: the image's top-left is v near 1 here
            u, v = corners[key]
            assert ((p.uvs[:, 0] > 0.5) == u).all() and ((p.uvs[:, 1] > 0.5) == v).all()
    items = [
        SceneMesh(
            p,
            material=Material(
                color=SceneMesh(p).material.color, ambient=1.0, diffuse=0.0, specular=0.0
            ),
        )
        for p in parts
    ]
    cam = _ortho((0.0, 0.0, -3.0), 2.8)  # from -z, the side the quads face: +x on the left
    scene = Scene(
        tuple(items),
        (Light(direction=(0.0, 0.0, 1.0)),),
        cam,
        RenderSettings(method=method, size=(56, 56), samples=0),
    )
    got = glshade_gl.render(scene)
    assert np.isfinite(got.color).all() and got.mask[9:47, 9:47].all()  # the plane: +-1
    # the factors: top-left yellow (1, 1, 0), top-right red (1, 0.1, 0), bottom-left blue
    # (0, 0.2, 1), bottom-right green (0, 1, 0), times the near-white texture
    c = got.color[..., :3]
    tl, tr, bl, br = c[12, 12], c[12, 43], c[43, 12], c[43, 43]
    assert tl[2] == 0.0 and tl[0] > 0.5 and abs(tl[0] - tl[1]) < 1e-6
    assert tr[2] == 0.0 and tr[0] > 0.5 and tr[1] == pytest.approx(0.1 * tr[0], abs=1e-5)
    assert bl[0] == 0.0 and bl[2] > 0.5 and bl[1] == pytest.approx(0.2 * bl[2], abs=1e-5)
    assert br[0] == 0.0 and br[2] == 0.0 and br[1] > 0.5
    # the grey back plane (0.5, double-sided: its back faces us) between the quads
    assert np.allclose(c[28, 28], 0.5, atol=1e-5)
    # against the oracle (the 512^2 texture minified, NEAREST_MIPMAP_LINEAR)
    from scipy import ndimage

    # nearest texels within a level: the ties of NEAREST_TIES, here on the labels' edges
    oracle = cpu.render(scene)
    inner = ndimage.binary_erosion(oracle.covered, iterations=1) & ~oracle.ambiguous
    err = np.abs(got.color[..., :3] - oracle.color[..., :3]).max(axis=-1)[inner]
    assert (err > SPEC_LOD_BOUND).mean() < NEAREST_TIES
    if "llvmpipe" in got.info["renderer"]:
        monkeypatch.setattr(tex, "LOD_RULE", "llvmpipe")
        _lod_errors(got, cpu.render(scene), inner, True, 1e-4)
