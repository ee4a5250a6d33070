"""Meshes as files hold them: file normals, creases, welding, winding, placement, scene
graphs and file materials (SPEC §7), against the numpy oracle and analytic expectations.

Every asset is generated here with trimesh and pillow; nothing is downloaded.
"""

from pathlib import Path

import numpy as np
import pytest
import trimesh
from helpers import ROOT, assert_finite_and_bounded, vertex_coloured_ball
from PIL import Image

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin, cpu
from glshade.geometry import normals as N
from glshade.geometry.orient import oriented
from glshade.meshes import hard, load_meshes
from glshade.meshes.mesh import Mesh
from glshade.methods.registry import get_method, method_names
from glshade.scene.loader import load_scene

ORTHO = Camera("orthographic", eye=(2.0, 1.5, 4.0), target=(0, 0, 0), up=(0, 1, 0), height=3.0)
LIGHT = (Light(direction=(-1.0, -0.7, -1.6)),)
MAT = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.7, specular=0.4, shininess=12)


def _scene(items, method="phong", camera=ORTHO, size=(64, 64)):
    return Scene(tuple(items), LIGHT, camera, RenderSettings(method=method, size=size, samples=0))


def _compare(gpu, oracle) -> float:
    ok = ~oracle.ambiguous
    assert np.array_equal(gpu.mask[ok], oracle.covered[ok]), "coverage differs"
    both = gpu.mask & oracle.covered & ok
    assert both.sum() > 100
    return float(np.abs(gpu.color[..., :3] - oracle.color[..., :3])[both].max())


def _split_box() -> trimesh.Trimesh:
    """A 2-unit cube stored like an exporter writes it: four private vertices per face
    (so the file's normals can be the face normals), with texture coordinates."""
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    v = box.vertices[box.faces].reshape(-1, 3)
    f = np.arange(len(v)).reshape(-1, 3)
    out = trimesh.Trimesh(v, f, process=False)
    out.vertex_normals = np.repeat(box.face_normals, 3, axis=0)  # the file's normals
    return out


def _write_glb(path: Path, parts: list[tuple[trimesh.Trimesh, np.ndarray, tuple]]) -> Path:
    scene = trimesh.Scene()
    for i, (mesh, transform, rgba) in enumerate(parts):
        normals = mesh._cache.cache.get("vertex_normals")  # only the file-like box has them
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        mesh.visual = trimesh.visual.TextureVisuals(
            material=trimesh.visual.material.PBRMaterial(baseColorFactor=rgba)
        )
        if normals is not None:
            mesh.vertex_normals = normals
        scene.add_geometry(mesh, node_name=f"node{i}", transform=transform)
    scene.export(path)
    return path


# --- file normals and creases -------------------------------------------------------------


def test_glb_cube_keeps_six_flat_faces_from_its_normals(glshade_gl, tmp_path):
    path = _write_glb(tmp_path / "cube.glb", [(_split_box(), np.eye(4), (255, 255, 255, 255))])
    (part,) = load_meshes(path)
    assert part.normals is not None and "vertex normals" in part.report["used"]
    item = SceneMesh(part, material=MAT)
    assert item.normal_rule == "file"
    phong = _scene([item])
    flat = _scene([item], method="flat")
    got = glshade_gl.render(phong)
    assert _compare(got, cpu.render(phong)) < 1e-4
    # file normals = face normals: phong shades every face flat (crisp edges) ...
    assert _compare(got, cpu.render(flat)) < 1e-4
    # ... where the paper's welded mean turns the cube into a pillow
    pillow = glshade_gl.render(_scene([SceneMesh(part, normals="mean", material=MAT)]))
    both = got.mask & pillow.mask
    assert np.abs(got.color - pillow.color)[both].max() > 0.05


@pytest.mark.parametrize("rule", ["mean", "area", "angle"])
def test_crease_angle_keeps_a_shared_vertex_cube_hard(glshade_gl, rule):
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))  # 8 shared vertices
    mesh = Mesh(box.vertices, box.faces, name="box")
    creased = _scene([SceneMesh(mesh, normals=rule, crease_angle=30.0, material=MAT)])
    vn, fn = N.corner_normals(mesh.vertices, mesh.faces, rule, crease_angle=30.0)
    assert np.abs(vn - fn[:, None, :]).max() < 1e-12  # every corner takes its face's normal
    got = glshade_gl.render(creased)
    assert _compare(got, cpu.render(creased)) < 1e-4
    assert _compare(got, cpu.render(_scene([SceneMesh(mesh, material=MAT)], method="flat"))) < 1e-4
    smooth, _ = N.corner_normals(mesh.vertices, mesh.faces, rule)
    assert np.abs(smooth - fn[:, None, :]).max() > 0.3  # without it: the pillow


def test_orient_repairs_the_inconsistent_winding_case(glshade_gl):
    case = hard.inconsistent_winding()
    fixed = _scene([SceneMesh(case.mesh, orient=True, material=MAT)], method="walia-singh")
    sphere = _scene([SceneMesh(builtin("sphere"), material=MAT)], method="walia-singh")
    a, b = glshade_gl.render(fixed), glshade_gl.render(sphere)
    assert np.abs(a.color - b.color).max() < 1e-5
    broken = glshade_gl.render(
        _scene([SceneMesh(case.mesh, orient=False, material=MAT)], method="walia-singh")
    )
    assert np.abs(broken.color - b.color).max() > 0.1


def test_every_hard_case_renders_with_the_file_defaults(glshade_gl):
    """Welded at 1e-6 and oriented as a file's mesh is: each case shows (but edge-on,
    which projects to lines), every covered pixel is finite, opaque and within the
    lighting model's bounds, the background elsewhere; where the file defaults change no
    corner normal (test_the_file_weld_default_changes_no_hard_case_normal) and no winding,
    the image is the one of the mesh as made in code."""
    shown = 0
    for case in hard.catalogue():
        if case.expect != "render":
            continue
        item = SceneMesh(case.mesh, orient=True, weld=1e-6)  # the files' defaults
        scene = _scene([item], method="walia-singh", camera=None)
        got = glshade_gl.render(scene)
        assert_finite_and_bounded(scene, got.color, got.mask)
        shown += bool(got.mask.any())
        if np.array_equal(oriented(item).mesh.faces, case.mesh.faces):  # winding kept
            plain = glshade_gl.render(_scene([SceneMesh(case.mesh)], "walia-singh", None))
            np.testing.assert_array_equal(got.mask, plain.mask, err_msg=case.name)
            diff = np.abs(got.color - plain.color).max()
            assert diff < 1e-6, f"{case.name}: {diff:.3g}"
    assert shown >= len([c for c in hard.catalogue() if c.expect == "render"]) - 1


def test_two_meshes_placed_apart_in_toml_render_where_they_were_put(glshade_gl, tmp_path):
    path = tmp_path / "two.toml"
    path.write_text(
        """
[render]
method = "lee-jen"
size = [96, 64]
samples = 0
[camera]
projection = "orthographic"
eye = [0, 0, 5]
height = 4
[[meshes]]
builtin = "icosphere"
level = 1
translate = [-1.5, 0, 0]
scale = 0.8
[meshes.material]
color = [0.9, 0.2, 0.2]
[[meshes]]
builtin = "icosphere"
level = 1
rotate = [0, 1, 0, 30]
translate = [1.5, 0.5, 0]
scale = [0.5, 0.5, 0.5]
""",
        encoding="utf-8",
    )
    scene = load_scene(path)
    oracle = cpu.render(scene)
    got = glshade_gl.render(scene)
    assert _compare(got, oracle) < 1e-4
    first = len(scene.meshes[0].mesh.faces)
    ys, xs = np.nonzero(oracle.tri >= first)
    # height 4 over 64 rows: 16 px per unit; centre column 48, row 32
    assert abs(xs.mean() - (48 + 1.5 * 16)) < 1.0 and abs(ys.mean() - (32 - 0.5 * 16)) < 1.0
    ys, xs = np.nonzero((oracle.tri >= 0) & (oracle.tri < first))
    assert abs(xs.mean() - (48 - 1.5 * 16)) < 1.0 and abs(ys.mean() - 32) < 1.0
    assert got.mask[:, 48].sum() == 0  # nothing between them


# --- scene graphs and file materials ------------------------------------------------------


def test_two_node_glb_keeps_two_draws_with_their_materials(glshade_gl, tmp_path):
    ball = trimesh.creation.icosphere(subdivisions=1)
    left = trimesh.transformations.translation_matrix([-1.2, 0, 0])
    right = trimesh.transformations.translation_matrix([1.2, 0, 0]) @ np.diag([0.6, 0.6, 0.6, 1])
    path = _write_glb(
        tmp_path / "two.glb", [(ball, left, (255, 0, 0, 255)), (ball, right, (0, 0, 255, 255))]
    )
    parts = load_meshes(path)
    assert len(parts) == 2
    items = [SceneMesh(p) for p in parts]
    colors = sorted(it.material.color for it in items)
    assert colors == [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0)]
    cam = Camera("orthographic", eye=(0, 0, 5), target=(0, 0, 0), height=3.0)
    scene = _scene(items, method="walia-singh", camera=cam, size=(96, 64))
    got = glshade_gl.render(scene)
    assert _compare(got, cpu.render(scene)) < 1e-4
    for item in items:  # each node where its transform put it, in its own colour
        centre = item.mesh.vertices.mean(axis=0)
        col = int(round(48 + centre[0] * 64 / 3.0))
        pixel = got.color[32, col, :3]
        red = item.material.color[0] == 1.0
        assert (pixel[0] > pixel[2] + 0.2) == red and (pixel[2] > pixel[0] + 0.2) == (not red)


# --- colours and textures -----------------------------------------------------------------

#: every registered method with a numpy evaluation, but the analytic reference
SHADED = [name for name in method_names(reference=False) if get_method(name).evaluate is not None]

QUADRANTS = np.array(  # linear RGB of the image's four quadrants, row 0 the top
    [[[0.9, 0.1, 0.1], [0.1, 0.9, 0.1]], [[0.1, 0.1, 0.9], [0.9, 0.9, 0.1]]]
)


def _quadrant_image(n: int = 8) -> Image.Image:
    """An sRGB-encoded image of four flat quadrants (top-left red, top-right green,
    bottom-left blue, bottom-right yellow), n x n texels."""
    lin = np.repeat(np.repeat(QUADRANTS, n // 2, axis=0), n // 2, axis=1)
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
    return Image.fromarray(np.round(srgb * 255).astype(np.uint8))


def _textured_box() -> tuple[trimesh.Trimesh, np.ndarray]:
    """The split box with each pair of triangles mapped into one quadrant of the image
    (face k -> quadrant k % 4), texture coordinates v pointing up (OBJ's and trimesh's)."""
    box = _split_box()
    corners = {0: (0.0, 0.5), 1: (0.5, 0.5), 2: (0.0, 0.0), 3: (0.5, 0.0)}  # (u0, v0)
    quad = np.array([[0.1, 0.1], [0.4, 0.1], [0.4, 0.4], [0.1, 0.4]])
    uv = np.zeros((len(box.vertices), 2))
    face_of = np.arange(12) // 2  # triangle pairs share a quadrant
    for t in range(12):  # 12 triangles: tiny, not the hot path
        u0, v0 = corners[face_of[t] % 4]
        # each triangle's corners onto the quad's corners, roughly: any point inside works
        uv[3 * t : 3 * t + 3] = quad[[0, 1, 2]] + (u0, v0)
    return box, uv


def _write_textured(tmp_path: Path) -> tuple[Path, Path, np.ndarray]:
    box, uv = _textured_box()
    img = _quadrant_image()
    glb = box.copy()
    glb.visual = trimesh.visual.TextureVisuals(
        uv=uv, material=trimesh.visual.material.PBRMaterial(baseColorTexture=img)
    )
    glb.vertex_normals = np.asarray(box.vertex_normals)
    glb.export(tmp_path / "box.glb")
    img.save(tmp_path / "box.png")
    lines = ["mtllib box.mtl", "usemtl m"]
    lines += [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in box.vertices]
    lines += [f"vt {u:.17g} {v:.17g}" for u, v in uv]
    lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in box.vertex_normals]
    lines += [f"f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}" for a, b, c in box.faces + 1]
    (tmp_path / "box.obj").write_text("\n".join(lines) + "\n")
    (tmp_path / "box.mtl").write_text("newmtl m\nKd 1 1 1\nmap_Kd box.png\n")
    return tmp_path / "box.glb", tmp_path / "box.obj", uv


@pytest.mark.parametrize("method", SHADED)
def test_textured_glb_cube_is_flat_crisp_and_textured(glshade_gl, tmp_path, method):
    glb, _, _ = _write_textured(tmp_path)
    (part,) = load_meshes(glb)
    assert {"baseColorTexture", "texture coordinates", "vertex normals"} <= set(part.report["used"])
    assert np.abs(part.texture[0, 0] - QUADRANTS[0, 0]).max() < 5e-3  # decoded to linear
    scene = _scene([SceneMesh(part, material=MAT)], method=method)
    got = glshade_gl.render(scene)
    assert _compare(got, cpu.render(scene)) < 1e-4
    # flat faces, crisp edges: the same image as the flat method with the same texture
    if method in ("phong", "lee-jen", "walia-singh"):
        flat = cpu.render(scene.with_render(method="flat"))
        assert _compare(got, flat) < 1e-4
    # its texture: unlit (ambient 1), each visible face shows its quadrant's colour
    unlit = Material(color=(1.0, 1.0, 1.0), ambient=1.0, diffuse=0.0, specular=0.0)
    plain = glshade_gl.render(_scene([SceneMesh(part, material=unlit)], method=method))
    oracle = cpu.render(_scene([SceneMesh(part, material=unlit)], method=method))
    face = oracle.tri // 2  # the triangle pair under each pixel
    seen = 0
    for side in np.unique(face[face >= 0]):
        mask = (face == side) & ~oracle.ambiguous
        if mask.sum() < 20:
            continue
        q = QUADRANTS[(side % 4) // 2, side % 2]
        assert np.abs(plain.color[mask][:, :3] - q).max() < 5e-3, side
        seen += 1
    assert seen >= 3  # three sides face the camera


def test_the_same_obj_mtl_gives_the_same_image_as_the_glb(glshade_gl, tmp_path):
    glb, obj, _ = _write_textured(tmp_path)
    (a,) = load_meshes(glb)
    (b,) = load_meshes(obj)
    assert "map_Kd" in b.report["used"]
    for method in ("phong", "walia-singh"):
        ga = glshade_gl.render(_scene([SceneMesh(a, material=MAT)], method=method))
        gb = glshade_gl.render(_scene([SceneMesh(b, material=MAT)], method=method))
        assert np.abs(ga.color - gb.color).max() < 1e-5


@pytest.mark.parametrize("method", SHADED)
def test_vertex_coloured_ply_shows_its_colours(glshade_gl, tmp_path, method):
    path, rgb = vertex_coloured_ball(tmp_path)
    (part,) = load_meshes(path)
    assert part.colors is not None and "vertex colours" in part.report["used"]
    expect = np.where(  # sRGB-encoded bytes decoded to linear
        rgb / 255 <= 0.04045, rgb / 255 / 12.92, ((rgb / 255 + 0.055) / 1.055) ** 2.4
    )
    assert np.abs(part.colors - expect).max() < 1e-12
    scene = _scene([SceneMesh(part, material=MAT)], method=method, camera=None)
    got = glshade_gl.render(scene)
    assert _compare(got, cpu.render(scene)) < 1e-4
    # not grey: the colour channels differ as the vertex colours do
    rgb_px = got.color[got.mask][:, :3]
    assert np.ptp(rgb_px[:, 0] - rgb_px[:, 2]) > 0.2
    plain = glshade_gl.render(
        _scene([SceneMesh(builtin("icosphere", level=2), material=MAT)], method=method, camera=None)
    )
    assert np.abs(plain.color - got.color).max() > 0.2


def test_colour_and_texture_paths_are_compiled_only_where_present(glshade_gl, tmp_path):
    glb, _, _ = _write_textured(tmp_path)
    (part,) = load_meshes(glb)
    res = glshade_gl.render(_scene([SceneMesh(part), SceneMesh(builtin("zigzag"))]))
    textured, plain = res.info["draws"]
    assert textured["defines"].get("BASE_TEXTURE") and not textured["defines"].get("VERTEX_COLOR")
    assert not any(
        k in plain["defines"] for k in ("BASE_TEXTURE", "VERTEX_COLOR", "MATERIAL_COLOR")
    )


def test_the_textured_teapot_example_renders_its_generated_texture(glshade_gl, tmp_path):
    import runpy

    example = runpy.run_path(str(ROOT / "examples" / "textured_teapot.py"))
    paths = example["main"](str(tmp_path), "96")
    assert [p.name for p in paths] == [
        "teapot-textured-walia-singh.png",
        "teapot-textured-phong.png",
    ]
    (part,) = load_meshes(tmp_path / "teapot-textured.obj")
    assert part.texture.shape == (256, 256, 3) and "map_Kd" in part.report["used"]
    img = np.asarray(Image.open(paths[0]))
    covered = img[..., 3] > 0
    assert covered.sum() > 500 and np.ptp(img[covered][:, 1].astype(int)) > 60  # the checker
