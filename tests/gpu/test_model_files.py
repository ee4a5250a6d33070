"""Model files as their authors meant them: texture wrap and filter modes, MTL map
options, glTF URIs, image formats, KHR_texture_transform, alpha MASK, glTF transforms and
defaults, lenient loading with --strict, the path policy, memory pricing, lights and
cameras (docs/files.md), against the numpy oracle, analytic values and the specification.

Every asset is written here (glTF JSON by :func:`gltf`, images by pillow), apart from the
Khronos samples in tests/data (licences in tests/data/LICENSES.md).
"""

import base64
import json
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, cpu
from glshade.errors import GlshadeError, MeshError
from glshade.meshes import load_meshes
from glshade.meshes import texture as tex
from glshade.meshes.mesh import Mesh
from glshade.meshes.policy import MeshWarning
from glshade.methods.registry import get_method, method_names
from glshade.tools.cli import main

DATA = Path(__file__).resolve().parents[1] / "data"
FRONT = Camera("orthographic", eye=(0, 0, 4), target=(0, 0, 0), up=(0, 1, 0), height=2.2)
UNLIT = Material(color=(1.0, 1.0, 1.0), ambient=1.0, diffuse=0.0, specular=0.0)
SHADED = [name for name in method_names(reference=False) if get_method(name).evaluate is not None]


def _scene(items, method="phong", camera=FRONT, size=(64, 64)):
    lights = (Light(direction=(-0.3, -0.4, -1.0)),)
    return Scene(tuple(items), lights, camera, RenderSettings(method=method, size=size, samples=0))


def _compare(gpu, oracle, tol=1e-4) -> float:
    ok = ~oracle.ambiguous
    assert np.array_equal(gpu.mask[ok], oracle.covered[ok]), "coverage differs"
    both = gpu.mask & oracle.covered & ok
    assert both.sum() > 100
    err = float(np.abs(gpu.color[..., :3] - oracle.color[..., :3])[both].max())
    assert err < tol, err
    return err


# --- a small glTF writer ------------------------------------------------------------------


def gltf(
    positions,
    indices,
    *,
    uvs=None,
    normals=None,
    colors=None,
    material=None,
    image=None,
    sampler=None,
    nodes=None,
    extra=None,
):
    """A glTF document (dict) of one mesh with one primitive, its data in a base64 buffer.

    ``nodes`` (default: one node with the mesh) may refer to the mesh as ``"mesh": 0``;
    ``image`` is a uri string or PNG bytes (embedded); ``material`` the material dict
    (its ``baseColorTexture`` set to texture 0 when an image is given)."""
    blobs, views, accessors, attrs = [], [], [], {}

    def add(array, ctype, kind):
        a = np.ascontiguousarray(array)
        data = a.tobytes()
        offset = sum(len(b) for b in blobs)
        blobs.append(data + b"\0" * (-len(data) % 4))
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data)})
        accessors.append(
            {"bufferView": len(views) - 1, "componentType": ctype, "count": len(a), "type": kind}
        )
        return len(accessors) - 1

    attrs["POSITION"] = add(np.asarray(positions, "<f4"), 5126, "VEC3")
    if uvs is not None:
        attrs["TEXCOORD_0"] = add(np.asarray(uvs, "<f4"), 5126, "VEC2")
    if normals is not None:
        attrs["NORMAL"] = add(np.asarray(normals, "<f4"), 5126, "VEC3")
    if colors is not None:
        attrs["COLOR_0"] = add(np.asarray(colors, "<f4"), 5126, "VEC3")
    ind = add(np.asarray(indices, "<u4").ravel(), 5125, "SCALAR")
    prim = {"attributes": attrs, "indices": ind}
    doc = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": nodes or [{"mesh": 0}],
        "meshes": [{"primitives": [prim]}],
        "accessors": accessors,
        "bufferViews": views,
    }
    body = b"".join(blobs)
    doc["buffers"] = [
        {
            "byteLength": len(body),
            "uri": "data:application/octet-stream;base64," + base64.b64encode(body).decode(),
        }
    ]
    mat = dict(material or {})
    if image is not None:
        uri = (
            image
            if isinstance(image, str)
            else "data:image/png;base64," + base64.b64encode(image).decode()
        )
        doc["images"] = [{"uri": uri}]
        doc["textures"] = [{"source": 0, **({"sampler": 0} if sampler else {})}]
        if sampler:
            doc["samplers"] = [sampler]
        pbr = dict(mat.get("pbrMetallicRoughness", {}))
        pbr.setdefault("baseColorTexture", {"index": 0})
        mat["pbrMetallicRoughness"] = pbr
    if mat:
        doc["materials"] = [mat]
        prim["material"] = 0
    doc.update(extra or {})
    return doc


def write(path: Path, doc: dict) -> Path:
    path.write_text(json.dumps(doc))
    return path


def png(array: np.ndarray) -> bytes:
    """PNG bytes of an array in the mode pillow gives its dtype and shape (uint16 (h, w):
    16-bit grey; uint8 (h, w), (h, w, 2), (h, w, 3), (h, w, 4): L, LA, RGB, RGBA)."""
    import io

    out = io.BytesIO()
    Image.fromarray(array).save(out, "PNG")
    return out.getvalue()


QUAD = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=float)
QUAD_FACES = np.array([[0, 1, 2], [0, 2, 3]])
#: texture coordinates from -1 to 2 over the quad (glshade's frame: v up)
WIDE_UV = np.array([[-1, -1], [2, -1], [2, 2], [-1, 2]], dtype=float)


def _checker(n=4, seed=3) -> np.ndarray:
    """(n, n, 3) float32 linear texels, all different."""
    return np.random.default_rng(seed).uniform(0.05, 0.95, (n, n, 3)).astype(np.float32)


# --- the numpy sampler: OpenGL's wrap rules ---------------------------------------------------


def test_wrap_indices_follow_opengl():
    i = np.array([-5, -1, 0, 3, 4, 7, 8, 9])
    # OpenGL 3.3 §3.8.10 with w = 4: repeat i mod 4; mirrored: (w-1) - mirror((i mod 2w) - w)
    assert tex.wrap_index(i, 4, "REPEAT").tolist() == [3, 3, 0, 3, 0, 3, 0, 1]
    assert tex.wrap_index(i, 4, "MIRRORED_REPEAT").tolist() == [3, 0, 0, 3, 3, 0, 0, 1]
    assert tex.wrap_index(i, 4, "CLAMP_TO_EDGE").tolist() == [0, 0, 0, 3, 3, 3, 3, 3]


def test_sampler_values_of_the_spec():
    s = tex.gltf_sampler({"wrapS": 33648, "wrapT": 33071, "magFilter": 9728, "minFilter": 9984})
    assert (s.wrap_s, s.wrap_t, s.mag_filter, s.min_filter) == (
        "MIRRORED_REPEAT",
        "CLAMP_TO_EDGE",
        "NEAREST",
        "NEAREST_MIPMAP_NEAREST",
    )
    assert tex.gltf_sampler(None).wrap_s == "REPEAT"  # glTF's default
    with pytest.raises(MeshError, match="wrapS = 1234"):
        tex.gltf_sampler({"wrapS": 1234})


@pytest.mark.parametrize("wrap", tex.WRAP_MODES)
@pytest.mark.parametrize("mag", ["LINEAR", "NEAREST"])
def test_a_quad_with_uvs_from_minus_1_to_2_wraps_as_its_sampler_says(glshade_gl, wrap, mag):
    sampler = tex.Sampler(wrap, wrap, mag, "LINEAR_MIPMAP_LINEAR")
    mesh = Mesh(QUAD, QUAD_FACES, uvs=WIDE_UV, texture=_checker(), sampler=sampler)
    scene = _scene([SceneMesh(mesh, material=UNLIT)], size=(72, 72))
    got = glshade_gl.render(scene)
    oracle = cpu.render(scene)
    if mag == "LINEAR":
        _compare(got, oracle)
    else:  # texel edges can fall on a pixel centre: all but those pixels agree
        both = got.mask & oracle.covered & ~oracle.ambiguous
        diff = np.abs(got.color[..., :3] - oracle.color[..., :3])[both].max(axis=1)
        assert (diff < 1e-4).mean() > 0.97
    # the three modes differ from each other outside [0, 1]: wrap really is applied
    other = "CLAMP_TO_EDGE" if wrap != "CLAMP_TO_EDGE" else "REPEAT"
    alt = Mesh(QUAD, QUAD_FACES, uvs=WIDE_UV, texture=_checker(), sampler=tex.Sampler(other, other))
    assert (
        np.abs(
            cpu.render(_scene([SceneMesh(alt, material=UNLIT)], size=(72, 72))).color - oracle.color
        ).max()
        > 0.1
    )


def test_gltf_sampler_reaches_the_gpu_and_the_oracle(glshade_gl, tmp_path):
    img = (np.clip(_checker(), 0, 1) * 255).astype(np.uint8)
    sampler = {"wrapS": 33648, "wrapT": 10497, "magFilter": 9729, "minFilter": 9729}
    # glTF's v points down: the file's v = 1 - glshade's v
    file_uv = np.column_stack([WIDE_UV[:, 0], 1 - WIDE_UV[:, 1]])
    path = write(
        tmp_path / "q.gltf", gltf(QUAD, QUAD_FACES, uvs=file_uv, image=png(img), sampler=sampler)
    )
    (part,) = load_meshes(path)
    assert part.sampler == tex.Sampler("MIRRORED_REPEAT", "REPEAT", "LINEAR", "LINEAR")
    assert np.allclose(part.uvs, WIDE_UV)
    scene = _scene([SceneMesh(part, material=UNLIT)], size=(72, 72))
    _compare(glshade_gl.render(scene), cpu.render(scene))


# --- KHR_texture_transform --------------------------------------------------------------------


def test_khr_texture_transform_maps_the_coordinates(glshade_gl, tmp_path):
    ext = {"offset": [0.25, -0.5], "rotation": 0.6, "scale": [2.0, 0.5]}
    file_uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], dtype=float)  # glTF frame (v down)
    img = (_checker() * 255).astype(np.uint8)
    doc = gltf(QUAD, QUAD_FACES, uvs=file_uv, image=png(img))
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
        "KHR_texture_transform": ext
    }
    doc["extensionsRequired"] = doc["extensionsUsed"] = ["KHR_texture_transform"]
    (part,) = load_meshes(write(tmp_path / "t.gltf", doc))
    # the extension's matrix: T(offset) R(rotation) S(scale), R = [[c, s], [-s, c]]
    c, s = np.cos(0.6), np.sin(0.6)
    u, v = file_uv[:, 0] * 2.0, file_uv[:, 1] * 0.5
    expect = np.column_stack([c * u + s * v + 0.25, -s * u + c * v - 0.5])
    assert np.allclose(part.uvs, np.column_stack([expect[:, 0], 1 - expect[:, 1]]))
    assert "KHR_texture_transform" in part.report["used"]
    scene = _scene([SceneMesh(part, material=UNLIT)], size=(72, 72))
    _compare(glshade_gl.render(scene), cpu.render(scene))


def test_an_extension_the_file_requires_and_glshade_lacks_is_refused(tmp_path):
    doc = gltf(QUAD, QUAD_FACES, extra={"extensionsRequired": ["KHR_draco_mesh_compression"]})
    with pytest.raises(MeshError, match="requires the extension.*KHR_draco_mesh_compression"):
        load_meshes(write(tmp_path / "d.gltf", doc))


# --- file names ---------------------------------------------------------------------------------


def _tex_png(path: Path, value=(200, 40, 90)) -> np.ndarray:
    Image.fromarray(np.full((2, 2, 3), value, dtype=np.uint8)).save(path)
    return tex.srgb_to_linear(np.asarray(value) / 255.0)


def _obj(tmp_path: Path, map_line: str, uv="0 0\nvt 1 0\nvt 0 1") -> Path:
    (tmp_path / "m.mtl").write_text(f"newmtl m\nKd 1 1 1\n{map_line}\n")
    path = tmp_path / "m.obj"
    path.write_text(f"mtllib m.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt {uv}\nf 1/1 2/2 3/3\n")
    return path


@pytest.mark.parametrize(
    "line, wrap, scale",
    [
        ("map_Kd fuze uv.png", "REPEAT", (1.0, 1.0)),  # trimesh's fuze.obj
        ("map_Kd -s 2 3 1 fuze uv.png", "REPEAT", (2.0, 3.0)),
        ("map_Kd -clamp on -bm 0.5 fuze uv.png", "CLAMP_TO_EDGE", (1.0, 1.0)),
    ],
)
def test_mtl_file_name_is_the_rest_of_the_line_after_its_options(tmp_path, line, wrap, scale):
    colour = _tex_png(tmp_path / "fuze uv.png")
    (part,) = load_meshes(_obj(tmp_path, line, uv="0.5 0.5\nvt 1 0\nvt 0 1"))
    assert part.texture is not None and np.allclose(part.texture[0, 0], colour, atol=1e-6)
    assert part.sampler.wrap_s == part.sampler.wrap_t == wrap
    assert np.allclose(part.uvs[0], np.multiply((0.5, 0.5), scale))  # -s scales u, v
    if "-bm" in line:
        assert "map_Kd option -bm 0.5" in part.report["ignored"]


def test_gltf_uri_is_percent_decoded(tmp_path):
    colour = _tex_png(tmp_path / "my tex.png")
    doc = gltf(QUAD, QUAD_FACES, uvs=np.zeros((4, 2)), image="my%20tex.png")
    (part,) = load_meshes(write(tmp_path / "p.gltf", doc))
    assert np.allclose(part.texture[0, 0], colour, atol=1e-6)


# --- image formats ------------------------------------------------------------------------------


def test_images_read_with_their_real_values():
    grey16 = np.array([[0, 32768], [65535, 1000]], dtype=np.uint16)
    got = tex.decode_image(png(grey16), "g16")
    expect = tex.srgb_to_linear(grey16 / 65535.0)
    assert np.allclose(got[..., 0], expect, atol=1e-6) and np.allclose(
        got[..., 2], expect, atol=1e-6
    )
    la = np.array([[[10, 255], [200, 0]]], dtype=np.uint8)
    got = tex.decode_image(png(la), "la")
    assert np.allclose(got[..., 1], tex.srgb_to_linear(la[..., 0] / 255.0), atol=1e-6)
    assert got[..., 3].tolist() == [[1.0, 0.0]]
    pal = Image.new("P", (2, 1))
    pal.putpalette([255, 0, 0, 0, 0, 255] + [0] * 762)
    pal.putpixel((1, 0), 1)
    import io

    buf = io.BytesIO()
    pal.save(buf, "PNG")
    got = tex.decode_image(buf.getvalue(), "p")
    assert np.allclose(got[0, :, :3], [[1, 0, 0], [0, 0, 1]])
    with pytest.raises(MeshError, match="cannot decode"):
        tex.decode_image(png(np.zeros((2, 2, 3), np.uint8))[:40], "cut")


# --- alpha MASK ---------------------------------------------------------------------------------


def test_alpha_mask_discards_below_the_cutoff(glshade_gl, tmp_path):
    rgba = np.zeros((4, 4, 4), dtype=np.uint8)
    rgba[..., :3] = 180
    rgba[..., 3] = np.where(np.arange(4)[None, :] < 2, 255, 40)  # left half opaque
    file_uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], dtype=float)
    mat = {"alphaMode": "MASK", "alphaCutoff": 0.5}
    sampler = {"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}
    doc = gltf(QUAD, QUAD_FACES, uvs=file_uv, image=png(rgba), material=mat, sampler=sampler)
    (part,) = load_meshes(write(tmp_path / "a.gltf", doc))
    assert part.alpha_mode == "MASK" and part.texture.shape[2] == 4
    scene = _scene([SceneMesh(part, material=UNLIT)])
    got = glshade_gl.render(scene)
    oracle = cpu.render(scene)
    _compare(got, oracle)
    # the image's left half (x < 0) is drawn, the right half is not
    assert got.mask[5:58, 5:28].all() and not got.mask[:, 36:].any()
    assert got.info["draws"][0]["defines"].get("ALPHA_MASK")
    opaque = Mesh(QUAD, QUAD_FACES, uvs=part.uvs, texture=part.texture[..., :3])
    plain = glshade_gl.render(_scene([SceneMesh(opaque, material=UNLIT)]))
    assert "ALPHA_MASK" not in plain.info["draws"][0]["defines"]


# --- glTF transforms and materials -------------------------------------------------------------


def _box_doc(**kw):
    import trimesh

    box = trimesh.creation.box()
    v = box.vertices[box.faces].reshape(-1, 3)
    n = np.repeat(box.face_normals, 3, axis=0)
    return gltf(v, np.arange(len(v)).reshape(-1, 3), normals=n, **kw)


def test_a_mirrored_node_reverses_the_winding(tmp_path):
    doc = _box_doc(nodes=[{"mesh": 0, "scale": [-1.0, 1.0, 1.0]}])
    (part,) = load_meshes(write(tmp_path / "m.gltf", doc))
    tri = part.vertices[part.faces]
    geometric = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    centroid = tri.mean(axis=1)
    # wound outwards (as the unmirrored box) and the file's normals still outwards
    assert (np.einsum("ij,ij->i", geometric, centroid) > 0).all()
    assert (np.einsum("ij,ij->i", part.normals[part.faces[:, 0]], centroid) > 0).all()


def test_a_zero_scale_node_is_skipped_not_an_internal_error(tmp_path):
    nodes = [
        {"children": [1, 2]},
        {"mesh": 0, "scale": [0, 0, 0]},
        {"mesh": 0, "translation": [3, 0, 0]},
    ]
    doc = _box_doc(nodes=nodes)
    parts = load_meshes(write(tmp_path / "z.gltf", doc))
    assert len(parts) == 1 and np.allclose(parts[0].vertices.mean(axis=0), (3, 0, 0))
    assert any("zero scale" in note for note in parts[0].report["ignored"])


def test_gltf_material_defaults_are_the_specs(tmp_path):
    (part,) = load_meshes(
        write(tmp_path / "d.gltf", gltf(QUAD, QUAD_FACES, material={"name": "x"}))
    )
    assert part.material["color"] == (1.0, 1.0, 1.0)  # baseColorFactor defaults to 1
    assert "metallicFactor 1.0 (default)" in part.report["ignored"]
    assert "roughnessFactor 1.0 (default)" in part.report["ignored"]


def test_float_colours_stay_floats(tmp_path):
    colors = np.full((4, 3), 0.0015)
    mat = {"pbrMetallicRoughness": {"baseColorFactor": [0.0015, 0.5, 0.25, 1.0]}}
    (part,) = load_meshes(
        write(tmp_path / "c.gltf", gltf(QUAD, QUAD_FACES, colors=colors, material=mat))
    )
    assert np.allclose(part.colors, 0.0015, rtol=1e-6)  # not quantized to 0 or 1/255
    assert part.material["color"][0] == pytest.approx(0.0015, rel=1e-9)


def test_a_deep_node_chain_is_walked_in_order(tmp_path):
    depth = 700
    nodes = [{"children": [k + 1], "translation": [0.01, 0, 0]} for k in range(depth)]
    nodes.append({"mesh": 0})
    parts = load_meshes(write(tmp_path / "deep.gltf", gltf(QUAD, QUAD_FACES, nodes=nodes)))
    assert np.allclose(parts[0].vertices, QUAD + [0.01 * depth, 0, 0])


def test_a_node_cycle_is_refused(tmp_path):
    nodes = [{"children": [1]}, {"children": [0], "mesh": 0}]
    with pytest.raises(MeshError, match="reached twice"):
        load_meshes(write(tmp_path / "cyc.gltf", gltf(QUAD, QUAD_FACES, nodes=nodes)))


def test_names_with_escape_codes_are_printed_escaped(tmp_path, capsys):
    nodes = [{"mesh": 0, "name": "a\x1b[31mred\nline"}, {"mesh": 0, "name": "b"}]
    doc = gltf(QUAD, QUAD_FACES, nodes=nodes, extra={"scenes": [{"nodes": [0, 1]}]})
    parts = load_meshes(write(tmp_path / "n.gltf", doc))
    assert parts[0].name == "n:a\\x1b[31mred\\nline"
    assert (
        main(
            [
                "render",
                str(tmp_path / "n.gltf"),
                "-o",
                str(tmp_path / "o.png"),
                "--size",
                "16x16",
                "--explain",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "\x1b" not in out and "a\\x1b[31mred\\nline" in out


# --- memory budget ----------------------------------------------------------------------------


def test_declared_accessor_sizes_are_priced_before_decoding(tmp_path, monkeypatch):
    doc = gltf(QUAD, QUAD_FACES)
    doc["accessors"][0]["count"] = 20_000_000  # a 1 KB file declaring 20 M vertices
    monkeypatch.setenv("GLSHADE_MAX_MEMORY", "256M")
    with pytest.raises(MeshError, match="declared elements needs about .* memory budget"):
        load_meshes(write(tmp_path / "big.gltf", doc))


def test_declared_image_size_is_priced_before_decoding(tmp_path, monkeypatch):
    big = png(np.zeros((4096, 4096), dtype=np.uint8))  # a few KB, 4096² texels
    doc = gltf(QUAD, QUAD_FACES, uvs=np.zeros((4, 2)), image=big)
    monkeypatch.setenv("GLSHADE_MAX_MEMORY", "256M")
    with pytest.raises(MeshError, match="4096x4096 texels needs about"):
        load_meshes(write(tmp_path / "img.gltf", doc))


# --- lenient by default, strict on request ----------------------------------------------------


def test_uvs_without_a_texture_are_fine(tmp_path):
    path = tmp_path / "uv.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt -3 0\nvt 7 0\nvt 0 1.5\nf 1/1 2/2 3/3\n")
    (part,) = load_meshes(path)
    assert part.texture is None and part.uvs is not None and part.uvs.max() == 7.0


def test_a_missing_mtllib_warns_and_renders_with_the_default_material(
    tmp_path, capsys, monkeypatch
):
    path = tmp_path / "m.obj"
    path.write_text("mtllib gone.mtl\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.warns(MeshWarning, match="mtllib gone.mtl: no such file"):
        (part,) = load_meshes(path)
    assert part.material == {} and any("mtllib gone.mtl" in x for x in part.report["ignored"])
    out = tmp_path / "o.png"
    assert main(["render", str(path), "-o", str(out), "--size", "16x16"]) == 0 and out.exists()
    err = capsys.readouterr().err
    warned = [line for line in err.splitlines() if line.startswith("glshade: warning:")]
    assert len(warned) == 1 and "gone.mtl" in warned[0] and "default material" in warned[0]
    out.unlink()
    assert main(["render", "--strict", str(path), "-o", str(out)]) == 2 and not out.exists()
    err = capsys.readouterr().err
    assert err.startswith("glshade: error: ") and "mtllib gone.mtl: no such file" in err
    monkeypatch.setenv("GLSHADE_STRICT", "1")
    with pytest.raises(MeshError, match="mtllib gone.mtl"):
        load_meshes(path)


def test_a_strict_scene_file_refuses_what_a_lenient_one_drops(tmp_path):
    from glshade.scene.loader import load_scene

    path = tmp_path / "m.obj"
    path.write_text("mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "lenient.toml").write_text('[[meshes]]\nfile = "m.obj"\n')
    (tmp_path / "strict.toml").write_text('strict = true\n[[meshes]]\nfile = "m.obj"\n')
    with pytest.warns(MeshWarning):
        load_scene(tmp_path / "lenient.toml")
    with pytest.raises(GlshadeError, match="mtllib gone.mtl: no such file"):
        load_scene(tmp_path / "strict.toml")


def test_files_outside_the_model_folder_are_not_read_unless_allowed(tmp_path, capsys):
    (tmp_path / "model").mkdir()
    colour = _tex_png(tmp_path / "secret.png")
    doc = gltf(QUAD, QUAD_FACES, uvs=np.zeros((4, 2)), image="../secret.png")
    path = write(tmp_path / "model" / "o.gltf", doc)
    with pytest.warns(MeshWarning, match="outside the model's folder"):
        (part,) = load_meshes(path)
    assert part.texture is None
    (part,) = load_meshes(path, allow_outside=True)
    assert np.allclose(part.texture[0, 0], colour, atol=1e-6)
    # a symbolic link inside the folder pointing out of it is outside too
    (tmp_path / "model" / "link.png").symlink_to(tmp_path / "secret.png")
    doc["images"][0]["uri"] = "link.png"
    write(path, doc)
    with pytest.raises(MeshError, match="outside the model's folder"):
        load_meshes(path, strict=True)
    out = tmp_path / "o.png"
    assert main(["render", "--allow-outside", str(path), "-o", str(out), "--size", "16x16"]) == 0


def test_a_truncated_embedded_image_drops_the_texture_with_a_warning(tmp_path):
    img = png((_checker() * 255).astype(np.uint8))[:60]
    doc = gltf(QUAD, QUAD_FACES, uvs=np.zeros((4, 2)), image=img)
    with pytest.warns(MeshWarning, match="image 0"):
        (part,) = load_meshes(write(tmp_path / "t.gltf", doc))
    assert part.texture is None
    assert any("baseColorTexture" in x for x in part.report["ignored"])


def test_mtl_ns_0_is_listed(tmp_path):
    path = _obj(tmp_path, "Ns 0")
    (part,) = load_meshes(path)
    assert "shininess" not in part.material
    assert any(x.startswith("Ns 0") for x in part.report["ignored"])


def test_an_mtllib_outside_the_folder_is_not_reported_as_used(tmp_path):
    (tmp_path / "model").mkdir()
    (tmp_path / "shared.mtl").write_text("newmtl m\nKd 0.1 0.2 0.3\nmap_Kd t.png\n")
    _tex_png(tmp_path / "t.png")
    path = tmp_path / "model" / "m.obj"
    path.write_text(
        "mtllib ../shared.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
        "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    )
    with pytest.warns(MeshWarning, match="outside"):
        (part,) = load_meshes(path)
    assert "map_Kd" not in part.report["used"] and part.texture is None
    (part,) = load_meshes(path, allow_outside=True)
    assert "map_Kd" in part.report["used"] and part.material["color"] == (0.1, 0.2, 0.3)


# --- lights, cameras, render FILE ------------------------------------------------------------


def test_gltf_lights_and_camera_are_used_when_nothing_sets_them(tmp_path, capsys):
    lights = {"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 2.0}]}}
    cams = [
        {
            "type": "orthographic",
            "orthographic": {"xmag": 1.5, "ymag": 1.5, "znear": 0.1, "zfar": 10},
        }
    ]
    nodes = [
        {"mesh": 0},
        {"extensions": {"KHR_lights_punctual": {"light": 0}}, "rotation": [0, 0, 0, 1]},
        {"camera": 0, "translation": [0, 0, 5]},
    ]
    doc = gltf(
        QUAD,
        QUAD_FACES,
        nodes=nodes,
        extra={"extensions": lights, "cameras": cams, "scenes": [{"nodes": [0, 1, 2]}]},
    )
    path = write(tmp_path / "l.gltf", doc)
    from glshade.tools.cli import build_parser, build_scene

    args = build_parser().parse_args(["render", str(path), "-o", str(tmp_path / "o.png")])
    scene = build_scene(args)
    # the light node looks down its -z: the light travels along -z, intensity 2
    assert scene.lights == (Light("directional", direction=(0.0, 0.0, -1.0), intensity=2.0),)
    cam = scene.camera
    assert cam.projection == "orthographic" and cam.height == 3.0 and cam.eye == (0.0, 0.0, 5.0)
    assert any("KHR_lights_punctual" in x for x in scene.meshes[0].mesh.report["used"])


@pytest.mark.parametrize("method", SHADED)
def test_the_khronos_box_textured_renders_under_every_method(glshade_gl, method):
    # glTF-Sample-Assets BoxTextured (CC-BY 4.0, Cesium): texture coordinates up to 6
    (part,) = load_meshes(DATA / "BoxTextured.gltf")
    assert part.uvs.max() == 6.0 and part.sampler.wrap_s == "REPEAT"
    cam = Camera("orthographic", eye=(1.5, 1.2, 2.0), target=(0, 0, 0), up=(0, 1, 0), height=2.0)
    scene = _scene([SceneMesh(part)], method=method, camera=cam, size=(64, 64))
    got = glshade_gl.render(scene)
    oracle = cpu.render(scene)
    ok = ~oracle.ambiguous
    assert np.array_equal(got.mask[ok], oracle.covered[ok])
    both = got.mask & oracle.covered & ok
    # the 256² texture is minified at 64², read from its mipmaps by both; the oracle takes
    # the specification's exact log2 for the level of detail, llvmpipe an approximation
    # (tests/gpu/test_khronos_samples.py measures the bound)
    assert np.abs(got.color[..., :3] - oracle.color[..., :3])[both].max() < 0.03


def test_render_accepts_a_mesh_file_in_place_of_a_scene(tmp_path):
    path = tmp_path / "tri.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    out = tmp_path / "o.png"
    assert main(["render", str(path), "-o", str(out), "--size", "16x16"]) == 0 and out.exists()


def test_a_glb_is_read_as_a_glb(tmp_path):
    doc = gltf(QUAD, QUAD_FACES)
    raw = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
    del doc["buffers"][0]["uri"]
    body = json.dumps(doc).encode()
    body += b" " * (-len(body) % 4)
    raw += b"\0" * (-len(raw) % 4)
    glb = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(body) + 8 + len(raw))
    glb += (
        struct.pack("<II", len(body), 0x4E4F534A)
        + body
        + struct.pack("<II", len(raw), 0x004E4942)
        + raw
    )
    (tmp_path / "q.glb").write_bytes(glb)
    (part,) = load_meshes(tmp_path / "q.glb")
    assert np.allclose(part.vertices, QUAD) and part.faces.tolist() == QUAD_FACES.tolist()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (tmp_path / "cut.glb").write_bytes(glb[:-8])
        with pytest.raises(MeshError):
            load_meshes(tmp_path / "cut.glb")


def test_the_textured_gltf_example_renders(tmp_path):
    root = Path(__file__).resolve().parents[2] / "examples"
    out = tmp_path / "box.png"
    assert main(["render", str(root / "box_textured.toml"), "-o", str(out), "--size", "48x48"]) == 0
    img = np.asarray(Image.open(out))
    covered = img[..., 3] > 0
    # the Cesium logo: blue sky and green hills on the visible faces, not one flat colour
    assert covered.sum() > 300 and np.ptp(img[covered][:, 2].astype(int)) > 60


# --- winding and welding at the extremes -------------------------------------------------------


def test_orient_keeps_a_consistent_inward_room_beside_a_box_with_one_flipped_face():
    import trimesh

    from glshade.geometry.normals import weld_faces
    from glshade.geometry.orient import orient_faces

    room = trimesh.creation.box(extents=(10, 10, 10))
    box = trimesh.creation.box(extents=(1, 1, 1))
    room_faces = room.faces[:, ::-1]  # consistent, facing inwards
    box_faces = box.faces.copy()
    box_faces[0] = box_faces[0][::-1]  # one flipped face
    v = np.concatenate([room.vertices, box.vertices])
    f = np.concatenate([room_faces, box_faces + len(room.vertices)])
    out = orient_faces(v, f, weld_faces(v, f))
    assert np.array_equal(out[: len(room_faces)], room_faces)  # the room untouched
    assert np.array_equal(out[len(room_faces) :], box.faces + len(room.vertices))  # repaired


@pytest.mark.parametrize("scale", [1e200, 1e300, 1e-300])
def test_the_tolerance_weld_does_not_overflow_at_any_scale(scale):
    from glshade.geometry.normals import weld_faces
    from glshade.meshes import sphere

    s = sphere()
    v = s.triangles.reshape(-1, 3)  # three private vertices per face
    f = np.arange(len(v)).reshape(-1, 3)
    expect = len(np.unique(weld_faces(v, f, 1e-6)))
    assert expect == len(s.vertices)
    assert len(np.unique(weld_faces(v * scale, f, 1e-6))) == expect


@pytest.mark.parametrize("method", SHADED)
def test_the_emissive_factor_adds_to_the_intensity(glshade_gl, tmp_path, method):
    mat = {
        "emissiveFactor": [0.2, 0.1, 0.0],
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 1.5}},
    }
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    doc = gltf(QUAD, QUAD_FACES, normals=normals, material=mat)
    (part,) = load_meshes(write(tmp_path / "e.gltf", doc))
    assert part.emissive == pytest.approx((0.3, 0.15, 0.0))
    scene = _scene([SceneMesh(part)], method=method)
    got = glshade_gl.render(scene)
    _compare(got, cpu.render(scene))
    plain = Mesh(part.vertices, part.faces, normals=part.normals)
    base = glshade_gl.render(
        _scene([SceneMesh(plain, material=SceneMesh(part).material)], method=method)
    )
    both = got.mask & base.mask
    assert np.allclose(
        got.color[both][:, :3] - base.color[both][:, :3], (0.3, 0.15, 0.0), atol=1e-5
    )
    assert got.info["draws"][0]["defines"].get("EMISSIVE")
    assert "EMISSIVE" not in base.info["draws"][0]["defines"]


def test_a_scene_file_without_lights_takes_the_gltf_lights(tmp_path):
    from glshade.scene.loader import load_scene

    ext = {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 8.0}]}}
    nodes = [
        {"mesh": 0},
        {"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [0, 0, 2]},
    ]
    doc = gltf(
        QUAD, QUAD_FACES, nodes=nodes, extra={"extensions": ext, "scenes": [{"nodes": [0, 1]}]}
    )
    write(tmp_path / "l.gltf", doc)
    (tmp_path / "a.toml").write_text('[[meshes]]\nfile = "l.gltf"\n')
    (tmp_path / "b.toml").write_text(
        '[[lights]]\ntype = "directional"\ndirection = [0, 0, -1]\n[[meshes]]\nfile = "l.gltf"\n'
    )
    (light,) = load_scene(tmp_path / "a.toml").lights
    # a point light 2 from the quad's centre: glTF's inverse square, 8 / 2² = 2 there
    assert light.type == "point" and light.position == (0.0, 0.0, 2.0)
    assert light.intensity == pytest.approx(2.0)
    (light,) = load_scene(tmp_path / "b.toml").lights
    assert light.type == "directional"  # the scene's own


def test_the_command_line_loads_trimesh_only_for_a_mesh_file():
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from glshade.tools.cli import build_parser, build_scene\n"
        "build_scene(build_parser().parse_args(['render', '--builtin', 'sphere', '-o', 'x.png']))\n"
        "print(sorted(m for m in ('trimesh', 'scipy', 'networkx') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_a_ply_texture_file_is_used_and_trimesh_placeholder_is_not(tmp_path):
    header = (
        "ply\nformat ascii 1.0\n{comment}element vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nproperty float s\nproperty float t\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n"
        "0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n"
    )
    colour = _tex_png(tmp_path / "t.png")
    (tmp_path / "a.ply").write_text(header.format(comment="comment TextureFile t.png\n"))
    (tmp_path / "b.ply").write_text(header.format(comment=""))
    (a,) = load_meshes(tmp_path / "a.ply")
    assert np.allclose(a.texture[0, 0], colour, atol=1e-6)
    (b,) = load_meshes(tmp_path / "b.ply")
    assert b.texture is None and b.uvs is not None


def test_a_signal_during_the_late_trimesh_import_is_not_swallowed(tmp_path, monkeypatch):
    # trimesh guards its optional imports with ``except BaseException``; a SIGTERM that
    # arrives inside must still reach the command line's handler, after the import
    import signal
    import sys

    from glshade.meshes.lazy import import_trimesh

    (tmp_path / "swallowing_module.py").write_text(
        "import os, signal, time\n"
        "try:\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "    time.sleep(0.2)\n"
        "except BaseException:\n"
        "    pass\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))

    class Stopped(Exception):
        pass

    def stop(signum, frame):
        raise Stopped

    old = signal.signal(signal.SIGTERM, stop)
    try:
        with pytest.raises(Stopped):
            import_trimesh("swallowing_module")
        assert "swallowing_module" in sys.modules  # the import itself completed
    finally:
        signal.signal(signal.SIGTERM, old)
        sys.modules.pop("swallowing_module", None)


def test_a_gltf_spot_light_is_a_spot_light_with_its_cone_and_falloff(tmp_path):
    import math

    from glshade.scene.loader import load_scene

    cone = {"innerConeAngle": math.radians(10.0), "outerConeAngle": math.radians(30.0)}
    spot = {"type": "spot", "intensity": 8.0, "spot": cone}
    nodes = [
        {"mesh": 0},  # glTF lights shine along the node's -z: straight down at the quad
        {"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [0, 0, 2]},
    ]
    ext = {"KHR_lights_punctual": {"lights": [spot]}}
    doc = gltf(
        QUAD, QUAD_FACES, nodes=nodes, extra={"extensions": ext, "scenes": [{"nodes": [0, 1]}]}
    )
    write(tmp_path / "s.gltf", doc)
    (tmp_path / "s.toml").write_text('[[meshes]]\nfile = "s.gltf"\n')
    (light,) = load_scene(tmp_path / "s.toml").lights
    assert light.type == "spot" and light.position == (0.0, 0.0, 2.0)
    assert light.inner_angle == pytest.approx(10.0) and light.outer_angle == pytest.approx(30.0)
    np.testing.assert_allclose(light.axis, (0.0, 0.0, -1.0), atol=1e-12)
    assert light.attenuation == "inverse-square" and light.intensity == pytest.approx(8.0)
