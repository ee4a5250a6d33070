"""glTF materials drawn as the specification defines them: ``doubleSided`` (one-sided
materials back-face culled, double-sided ones lit from behind with the normal reversed),
``emissiveTexture`` and ``alphaMode BLEND`` (docs/files.md), against the numpy oracle and
analytic values.
"""

import numpy as np
import pytest
from test_model_files import QUAD, QUAD_FACES, SHADED, _compare, gltf, png, write

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, cpu
from glshade.meshes import load_meshes
from glshade.meshes.mesh import Mesh

BEHIND = Camera("orthographic", eye=(0, 0, -4), target=(0, 0, 0), up=(0, 1, 0), height=2.2)
FRONT = Camera("orthographic", eye=(0, 0, 4), target=(0, 0, 0), up=(0, 1, 0), height=2.2)
MATTE = Material(color=(1.0, 1.0, 1.0), ambient=0.1, diffuse=0.8, specular=0.0)


def _scene(items, method, camera, light_dir, size=(48, 48)):
    lights = (Light(direction=light_dir),)
    return Scene(tuple(items), lights, camera, RenderSettings(method=method, size=size, samples=0))


# --- doubleSided ----------------------------------------------------------------------------


def _quad(tmp_path, double_sided, normals=True):
    """The quad z = 0, counter-clockwise seen from +z (its front), normals +z."""
    mat = {"doubleSided": double_sided} if double_sided is not None else {"name": "m"}
    doc = gltf(
        QUAD,
        QUAD_FACES,
        normals=np.tile([0.0, 0.0, 1.0], (4, 1)) if normals else None,
        material=mat,
    )
    return load_meshes(write(tmp_path / "q.gltf", doc))


@pytest.mark.parametrize("method", SHADED)
@pytest.mark.parametrize("double_sided", [False, None])
def test_a_one_sided_quad_seen_from_behind_is_culled(glshade_gl, tmp_path, method, double_sided):
    (part,) = _quad(tmp_path, double_sided)
    assert part.cull == "back"
    back = _scene([SceneMesh(part, material=MATTE)], method, BEHIND, (0.3, 0.4, 1.0))
    got, oracle = glshade_gl.render(back), cpu.render(back)
    assert not got.mask.any() and not oracle.covered.any()
    front = _scene([SceneMesh(part, material=MATTE)], method, FRONT, (-0.3, -0.4, -1.0))
    assert glshade_gl.render(front).mask[4:44, 4:44].all()


@pytest.mark.parametrize("method", SHADED)
@pytest.mark.parametrize("normals", [True, False])
def test_a_double_sided_quad_is_lit_from_behind_by_the_reversed_normal(
    glshade_gl, tmp_path, method, normals
):
    parts = _quad(tmp_path, True, normals)
    assert [p.name for p in parts] == ["q", "q (back)"]
    assert all(p.cull == "back" for p in parts)
    light = np.array([0.3, 0.4, 1.0])  # travels towards +z: it lights the -z side
    items = [SceneMesh(p, material=MATTE) for p in parts]
    scene = _scene(items, method, BEHIND, tuple(light))
    got, oracle = glshade_gl.render(scene), cpu.render(scene)
    _compare(got, oracle, tol=2e-4)
    # SPEC 3 with N = -z, L = -light: I = ka + kd N.L (one-sided lighting gave ka alone)
    expect = 0.1 + 0.8 * light[2] / np.linalg.norm(light)
    inner = got.mask.copy()
    inner[[0, -1]] = inner[:, [0, -1]] = False
    assert np.allclose(got.color[inner][:, :3], expect, atol=2e-4)
    # only the back part covers a pixel (the front part is culled)
    assert set(np.unique(oracle.tri[oracle.covered])) <= {2, 3}
    # and from the front, the front part alone, lit by +z
    lit = _scene(items, method, FRONT, tuple(-light))
    seen = glshade_gl.render(lit)
    assert np.allclose(seen.color[inner][:, :3], expect, atol=2e-4)
    _compare(seen, cpu.render(lit), tol=2e-4)


# --- emissiveTexture --------------------------------------------------------------------------

NEAREST = {"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}
FILE_UV = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], dtype=float)  # glTF's v points down
BLACK = Material(color=(1.0, 1.0, 1.0), ambient=0.0, diffuse=0.0, specular=0.0)


def _emissive_doc(base: bool, factor=(0.5, 0.4, 0.3)):
    """A quad with a 4x4 emissive texture (texture 1, or 0 without a base colour)."""
    rng = np.random.default_rng(7)
    glow = rng.integers(30, 250, (4, 4, 3)).astype(np.uint8)
    mat = {"emissiveFactor": list(factor)}
    if base:
        colour = rng.integers(30, 250, (4, 4, 3)).astype(np.uint8)
        doc = gltf(QUAD, QUAD_FACES, uvs=FILE_UV, image=png(colour), material=mat, sampler=NEAREST)
    else:
        doc = gltf(QUAD, QUAD_FACES, uvs=FILE_UV, material=mat)
        doc.update(images=[], textures=[], samplers=[NEAREST])
    doc["images"].append({"uri": "data:image/png;base64," + _b64(png(glow))})
    doc["textures"].append({"source": len(doc["images"]) - 1, "sampler": 0})
    doc["materials"][0]["emissiveTexture"] = {"index": len(doc["textures"]) - 1}
    return doc, glow


def _b64(data: bytes) -> str:
    import base64

    return base64.b64encode(data).decode()


@pytest.mark.parametrize("method", SHADED)
@pytest.mark.parametrize("base", [True, False])
def test_the_emissive_texture_multiplies_the_emissive_factor(glshade_gl, tmp_path, method, base):
    from glshade.meshes.texture import srgb_to_linear

    doc, glow = _emissive_doc(base)
    (part,) = load_meshes(write(tmp_path / "e.gltf", doc))
    assert part.emissive_texture is not None and "emissiveTexture" in part.report["used"]
    assert part.texture.shape[:2] == ((4, 4) if base else (1, 1))
    scene = _scene([SceneMesh(part)], method, FRONT, (-0.3, -0.4, -1.0))
    got = glshade_gl.render(scene)
    _compare(got, cpu.render(scene), tol=2e-4)
    assert got.info["draws"][0]["defines"].get("EMISSIVE")
    # unlit: the colour is the emitted light, factor x texel (sRGB-decoded), texel by texel
    dark = _scene([SceneMesh(part, material=BLACK)], method, FRONT, (-0.3, -0.4, -1.0), (64, 64))
    image = glshade_gl.render(dark).color[..., :3]
    expect = np.array([0.5, 0.4, 0.3]) * srgb_to_linear(glow / 255.0)  # row 0 the top
    centres = np.array([int(64 * (0.5 + (i + 0.5) / 4 * 2 / 2.2 - 1 / 2.2)) for i in range(4)])
    seen = image[centres[:, None], centres[None, :]]
    assert np.allclose(seen, expect, atol=1e-5)


def test_an_emissive_texture_under_a_black_factor_is_listed_as_ignored(tmp_path):
    doc, _ = _emissive_doc(True, factor=(0.0, 0.0, 0.0))
    (part,) = load_meshes(write(tmp_path / "e.gltf", doc))
    assert part.emissive_texture is None
    assert any(
        x.startswith("emissiveTexture (emissiveFactor is black") for x in part.report["ignored"]
    )


# --- alphaMode BLEND ------------------------------------------------------------------------


def _blend_parts(tmp_path, alpha=0.4):
    """An opaque quad at z = 0 (2 x 2) and a translucent one at z = 0.5 (1.2 x 1.2, half
    beyond the first)."""
    back = gltf(
        QUAD,
        QUAD_FACES,
        material={"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.6, 0.9, 1.0]}},
    )
    small = QUAD * [0.6, 0.6, 0.0] + [0.6, 0.0, 0.5]  # x from 0 to 1.2: past the back one
    front = gltf(
        small,
        QUAD_FACES,
        material={
            "alphaMode": "BLEND",
            "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.3, 0.1, alpha]},
        },
    )
    (b,) = load_meshes(write(tmp_path / "back.gltf", back))
    (f,) = load_meshes(write(tmp_path / "front.gltf", front))
    return b, f


@pytest.mark.parametrize("method", SHADED)
def test_a_translucent_quad_over_an_opaque_one_composites_by_its_alpha(
    glshade_gl, tmp_path, method
):
    back, front = _blend_parts(tmp_path)
    assert front.alpha_mode == "BLEND" and front.alpha == pytest.approx(0.4)
    light = (-0.3, -0.4, -1.0)
    cam = Camera("orthographic", eye=(0, 0, 4), target=(0, 0, 0), up=(0, 1, 0), height=2.6)
    scene = _scene([SceneMesh(front), SceneMesh(back)], method, cam, light)  # front listed first
    got, oracle = glshade_gl.render(scene), cpu.render(scene)
    ok = ~oracle.ambiguous
    assert np.abs(got.color - oracle.color)[ok].max() < 2e-4
    defines = [d["defines"] for d in got.info["draws"]]
    assert defines[0].get("ALPHA_BLEND") and "ALPHA_BLEND" not in defines[1]
    # a c_front + (1 - a) c_back, the two rendered alone (the front one opaque)
    alone_back = glshade_gl.render(_scene([SceneMesh(back)], method, cam, light))
    solid = SceneMesh(Mesh(front.vertices, front.faces), material=SceneMesh(front).material)
    alone_front = glshade_gl.render(_scene([solid], method, cam, light))
    over = alone_front.mask & alone_back.mask & ok
    assert over.sum() > 300
    expect = 0.4 * alone_front.color[..., :3] + 0.6 * alone_back.color[..., :3]
    assert np.abs(got.color[..., :3] - expect)[over].max() < 2e-4
    assert np.allclose(got.color[over][:, 3], 1.0)
    # over the background (0): a c_front and alpha a; depth and mask stay the opaque one's
    bare = alone_front.mask & ~alone_back.mask & ok
    assert bare.sum() > 20
    assert np.abs(got.color[..., :3] - 0.4 * alone_front.color[..., :3])[bare].max() < 2e-4
    assert np.allclose(got.color[bare][:, 3], 0.4) and not got.mask[bare].any()


def test_blended_meshes_are_drawn_back_to_front_whatever_their_order(glshade_gl, tmp_path):
    back, front = _blend_parts(tmp_path, alpha=0.5)
    far = Mesh(back.vertices, back.faces, alpha_mode="BLEND", alpha=0.5, cull="back")
    cam = Camera("orthographic", eye=(0, 0, 4), target=(0, 0, 0), up=(0, 1, 0), height=2.6)
    light = (-0.3, -0.4, -1.0)
    images = []
    for items in ([front, far], [far, front]):
        scene = _scene([SceneMesh(m) for m in items], "phong", cam, light)
        got = glshade_gl.render(scene)
        images.append(got.color)
        ok = ~cpu.render(scene).ambiguous
        assert np.abs(got.color - cpu.render(scene).color)[ok].max() < 2e-4
    assert np.abs(images[0] - images[1]).max() < 1e-6


def test_a_second_frame_with_blending_clears_the_depth_of_the_first(glshade_renderer, tmp_path):
    back, front = _blend_parts(tmp_path)
    scene = _scene([SceneMesh(front), SceneMesh(back)], "phong", FRONT, (-0.3, -0.4, -1.0))
    prepared = glshade_renderer.prepare(scene)
    glshade_renderer.draw(prepared)
    once = glshade_renderer.read(prepared).color.copy()
    glshade_renderer.draw(prepared, frames=3)  # depth writes back on before each clear
    assert np.array_equal(glshade_renderer.read(prepared).color, once)


@pytest.mark.parametrize("method", ["phong", "walia-singh", "gouraud"])
def test_a_blended_texture_takes_its_alpha_per_pixel(glshade_gl, tmp_path, method):
    back, _ = _blend_parts(tmp_path)
    rgba = np.zeros((4, 4, 4), dtype=np.uint8)
    rgba[..., :3] = (200, 120, 40)
    rgba[..., 3] = np.array([40, 100, 160, 255], dtype=np.uint8)[None, :]  # by column
    small = QUAD * [0.6, 0.6, 0.0] + [0.0, 0.0, 0.5]
    mat = {"alphaMode": "BLEND", "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.8]}}
    doc = gltf(small, QUAD_FACES, uvs=FILE_UV, image=png(rgba), material=mat, sampler=NEAREST)
    (front,) = load_meshes(write(tmp_path / "t.gltf", doc))
    assert front.texture.shape[2] == 4
    scene = _scene([SceneMesh(front), SceneMesh(back)], method, FRONT, (-0.3, -0.4, -1.0))
    got, oracle = glshade_gl.render(scene), cpu.render(scene)
    ok = ~oracle.ambiguous
    assert np.abs(got.color - oracle.color)[ok].max() < 2e-4
    # four alphas, 0.8 x (40, 100, 160, 255) / 255, give four blends along a row
    row = got.color[24, 12:37, :3]
    assert len(np.unique(np.round(row, 3), axis=0)) == 4
