"""Hard cases (issue 4): every case of the catalogue renders finite, bounded and right, or
is refused with a GlshadeError naming the problem; bad input never writes a file.

The GPU renders are compared with :func:`glshade.cpu.render`, the float64 numpy oracle,
at the same pixel centres (``samples = 0``), away from the pixels whose centre lies within
1e-3 px of a triangle edge (``ambiguous``), where the two rasterizers may disagree.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from glshade import cpu
from glshade.errors import GlshadeError, MeshError, SceneError
from glshade.geometry import prepare as setup
from glshade.meshes import hard
from glshade.meshes.builtins import sphere, zigzag
from glshade.meshes.mesh import Mesh
from glshade.scene.model import METHODS, Camera, Light, Scene
from glshade.tools.gallery import ERROR_TILE, hard_case_scene, render_cases, render_gallery

SIZE = (32, 32)
RENDER_CASES = [c.name for c in hard.catalogue() if c.expect == "render"]
ERROR_CASES = [c.name for c in hard.catalogue() if c.expect == "error"]
#: Cases the numpy oracle cannot stand in for, and why.
NOT_ORACLE = {
    # two coincident sheets of opposite normal: which one wins the depth test at a pixel
    # is a tie the rasterizers break differently (tested on its own below)
    "two-sided-sheet",
    # cpu.rasterize does not clip against the near plane (tested on its own below)
    "near-plane-cut",
}
#: float32 shading against the float64 oracle, in linear intensity.
ORACLE_TOL = 1e-4


def _case(name: str) -> hard.HardCase:
    return hard.CASES[name]()


def lighting_bounds(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(3,) lower and upper per-channel bound of I for a one-mesh scene (SPEC §3):
    ``Cm ka <= I <= Cm ka + sum_l Il (kd Cm + ks Cs)``."""
    mat = scene.meshes[0].material
    cm, cs = np.asarray(mat.color), np.asarray(mat.specular_color)
    lo = cm * mat.ambient
    hi = lo + sum(li.radiance * (mat.diffuse * cm + mat.specular * cs) for li in scene.lights)
    return lo, hi


def assert_finite_and_bounded(scene: Scene, color: np.ndarray, covered: np.ndarray) -> None:
    """Finite everywhere, the background where uncovered, within the lighting bounds
    where covered (samples = 0: every covered pixel is one surface sample)."""
    assert np.isfinite(color).all()
    bg = np.asarray(scene.render.background, dtype=np.float32)
    np.testing.assert_array_equal(color[~covered], np.broadcast_to(bg, color[~covered].shape))
    np.testing.assert_array_equal(color[covered, 3], 1.0)
    lo, hi = lighting_bounds(scene)
    rgb = color[covered, :3].astype(np.float64)
    slack = 1e-6 * (1.0 + hi)  # float32 rounding
    assert (rgb >= lo - slack).all(), (rgb.min(axis=0), lo)
    assert (rgb <= hi + slack).all(), (rgb.max(axis=0), hi)


# --- the gallery ------------------------------------------------------------------------


def test_hard_case_scene_applies_the_overrides():
    case = _case("shininess-10000")
    scene = hard_case_scene(case, "phong", (40, 30))
    assert scene.meshes[0].mesh is case.mesh
    assert scene.meshes[0].material.shininess == 10000.0
    assert scene.lights == (Light(direction=(-1.0, -1.0, -1.0)),)
    assert scene.camera is None
    assert (scene.render.method, scene.render.size, scene.render.samples) == ("phong", (40, 30), 0)
    near = hard_case_scene(_case("near-plane-cut"), "flat", SIZE, samples=4)
    assert near.camera == Camera(eye=(0.0, 0.0, 2.0), near=1.05)
    assert near.render.samples == 4
    grazing = hard_case_scene(_case("grazing-light"), "flat", SIZE)
    assert grazing.lights == (Light(direction=(1.0, 0.0, 0.0)),)
    # no light named: the scene default light
    assert hard_case_scene(_case("sliver"), "flat", SIZE).lights == (Light(),)


@pytest.mark.parametrize(
    ("name", "key"), [("light-direction-zero", "light.direction"), ("shininess-0", "shininess")]
)
def test_error_cases_are_refused_naming_the_key(name, key):
    assert name in ERROR_CASES
    for method in METHODS:
        with pytest.raises(SceneError, match=key.replace(".", r"\.")):
            hard_case_scene(_case(name), method, SIZE)


def test_every_error_case_is_named_above():
    assert ERROR_CASES == ["light-direction-zero", "shininess-0"]


def test_render_cases_gives_error_tiles_and_labels(glshade_gl):
    cases = [_case("single-triangle"), _case("shininess-0")]
    tiles, labels = render_cases(glshade_gl, cases, ("flat", "phong"), (8, 6), samples=0)
    assert labels == ["flat", "phong", "SceneError", "SceneError"]
    assert all(t.shape == (6, 8, 4) for t in tiles)
    np.testing.assert_array_equal(tiles[2], np.broadcast_to(np.float32(ERROR_TILE), (6, 8, 4)))
    assert tiles[0][3, 4, 3] == 1.0  # the triangle covers the centre


def test_render_gallery_writes_one_labelled_grid(glshade_gl, tmp_path):
    from PIL import Image

    from glshade.imaging.image import grid

    cases = hard.catalogue()
    path = render_gallery(glshade_gl, tmp_path / "sub" / "g.png", ("flat", "walia-singh"), (12, 10))
    assert path == tmp_path / "sub" / "g.png"
    with Image.open(path) as im:
        width, height = im.size
    # the same layout as glshade.imaging.image.grid of those tiles with case-name row titles
    tiles = [np.zeros((10, 12, 4), np.float32)] * (2 * len(cases))
    like = grid(tiles, ["flat"] * len(tiles), ncols=2, row_titles=[c.name for c in cases])
    assert (height, width) == like.shape[:2]
    assert [p.name for p in (tmp_path / "sub").iterdir()] == ["g.png"]  # no temporaries


# --- every case x every method ----------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", RENDER_CASES)
def test_hard_case_renders_finite_and_bounded(glshade_gl, name, method):
    _check_hard_case(glshade_gl, name, hard_case_scene(_case(name), method, SIZE))


def _check_hard_case(renderer, name: str, scene: Scene) -> None:
    """Visible, finite and bounded, and on the oracle (but for NOT_ORACLE)."""
    result = renderer.render(scene)
    assert result.mask.any(), "the case must be visible"
    assert_finite_and_bounded(scene, result.color, result.mask)
    assert np.isfinite(result.depth).all()
    if name in NOT_ORACLE:
        return
    ref = cpu.render(scene)
    sure = ~ref.ambiguous
    np.testing.assert_array_equal(result.mask[sure], ref.covered[sure])
    both = sure & ref.covered
    err = np.abs(result.color[..., :3] - ref.color[..., :3])[both]
    assert err.max() < ORACLE_TOL, f"max |gpu - numpy| = {err.max():.3g}"


@pytest.mark.parametrize(
    "method", ["lee-jen", "walia-singh", "phong", "flat", "pn-triangles", "bishop-weimer"]
)
@pytest.mark.parametrize("name", RENDER_CASES)
def test_hard_case_setup_arrays_are_finite(name, method):
    """The numpy setup (normals, keypoints, control values, flags) of every case: finite,
    unit normals, never NaN."""
    scene = hard_case_scene(_case(name), method, SIZE)
    plan = setup.plan_scene(scene, {})
    (draw,) = plan.draws
    geom = setup.geometry(draw.item, plan.offset, draw.method.keypoints)
    shade = setup.shading(
        draw.variant, geom, plan.lights, draw.item.material, plan.frame, plan.offset
    )
    unit = [geom.normals, geom.face] + ([geom.keypoints] if geom.keypoints is not None else [])
    for n in unit:
        assert np.isfinite(n).all()
        np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-12)
    if shade.tri is not None:
        assert np.isfinite(shade.tri).all()
        assert np.isfinite(shade.tri.astype(np.float32)).all()  # what is uploaded


# --- what particular cases must show ----------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", ["grazing-light", "light-behind"])
def test_unlit_sheet_shows_the_ambient_colour_only(glshade_gl, name, method):
    """N.L = 0 (grazing) or -1 (behind, where also L + V = 0): no diffuse, no highlight,
    no speckle: every covered pixel is exactly Cm ka."""
    scene = hard_case_scene(_case(name), method, SIZE)
    result = glshade_gl.render(scene)
    lo, _ = lighting_bounds(scene)
    assert result.mask.sum() > 100
    rgb = result.color[result.mask, :3]
    np.testing.assert_allclose(rgb, np.broadcast_to(lo, rgb.shape), rtol=0, atol=1e-7)


def _with_mesh(case: hard.HardCase, mesh: Mesh) -> hard.HardCase:
    return dataclasses.replace(case, mesh=mesh)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(
    "name, indexed", [("duplicate-vertices", sphere), ("unused-vertices", zigzag)]
)
def test_redundant_vertices_render_as_the_indexed_mesh(glshade_gl, method, name, indexed):
    """Duplicate vertices weld to the indexed sphere; unused vertices change nothing. Not
    the normals, not the bounds, not the auto-framed camera: the same image."""
    case = _case(name)
    a = glshade_gl.render(hard_case_scene(case, method, SIZE))
    b = glshade_gl.render(hard_case_scene(_with_mesh(case, indexed()), method, SIZE))
    np.testing.assert_array_equal(a.color, b.color)
    np.testing.assert_array_equal(a.frame.view, b.frame.view)


def _sphere_at_origin(method: str) -> Scene:
    """The paper's sphere seen from (0, 0, 4): what offset-1e6 and scaled-1e-6 show."""
    return hard_case_scene(hard.HardCase("s", "", sphere(), camera=hard._front()), method, SIZE)


@pytest.mark.parametrize("method", METHODS)
def test_offset_1e6_is_recentred_before_float32(glshade_gl, method):
    """At 1e6 float32 spacing is 0.0625; the renderer subtracts the bounds centre in
    float64 first, so the image is that of the sphere at the origin."""
    far = glshade_gl.render(hard_case_scene(_case("offset-1e6"), method, SIZE))
    near = glshade_gl.render(_sphere_at_origin(method))
    np.testing.assert_array_equal(far.mask, near.mask)
    assert np.abs(far.color - near.color).max() <= 1e-6


@pytest.mark.parametrize("method", METHODS)
def test_scaled_1e_6_is_the_same_sphere(glshade_gl, method):
    """Relative epsilons only: radius 1e-6 shades like radius 1."""
    small_scene = hard_case_scene(_case("scaled-1e-6"), method, SIZE)
    small = glshade_gl.render(small_scene)
    unit = glshade_gl.render(_sphere_at_origin(method))
    sure = ~cpu.render(small_scene).ambiguous
    np.testing.assert_array_equal(small.mask[sure], unit.mask[sure])
    both = sure & small.mask
    assert np.abs(small.color - unit.color)[both].max() <= 1e-4


def test_two_sided_sheet_shows_one_of_its_two_faces(glshade_gl):
    """Coincident sheets wound towards +z and -z: each pixel is the numpy shading of one
    of them (the depth test breaks the tie), and the vertex normals fell back to the
    face normals instead of 0/0."""
    case = _case("two-sided-sheet")
    for method in METHODS:
        scene = hard_case_scene(case, method, SIZE)
        gpu = glshade_gl.render(scene)
        faces = case.mesh.faces
        shown = []
        for half in (faces[:2], faces[2:]):
            one = Mesh(case.mesh.vertices, half, name="half")
            shown.append(cpu.render(hard_case_scene(_with_mesh(case, one), method, SIZE)))
        sure = ~shown[0].ambiguous
        np.testing.assert_array_equal(gpu.mask[sure], shown[0].covered[sure])
        px = sure & gpu.mask
        err = np.minimum(
            *(np.abs(gpu.color[..., :3] - s.color[..., :3]).max(axis=-1) for s in shown)
        )
        assert err[px].max() < ORACLE_TOL
        # the two faces really do shade differently (else the test shows nothing)
        assert np.abs(shown[0].color - shown[1].color)[px].max() > 0.05 or method == "flat"


def test_near_plane_cut_shows_the_inside_through_the_hole(glshade_gl):
    """The near plane z = 0.95 removes the cap around (0, 0, 1): the centre pixel sees
    the inside of the back near the far pole (0, 0, -1), at distance ~3; pixels whose
    numpy triangle is not one of the six cut triangles agree with numpy."""
    case = _case("near-plane-cut")
    for method in METHODS:
        scene = hard_case_scene(case, method, SIZE)
        gpu = glshade_gl.render(scene)
        assert gpu.mask.all()
        assert 2.9 < gpu.linear_depth()[16, 16] <= 3.0 + 1e-4  # the back, not the cut cap
        ref = cpu.render(scene)
        z = case.mesh.triangles[:, :, 2]
        cut = np.flatnonzero((z.max(axis=1) > 0.95) & (z.min(axis=1) < 0.95))
        assert len(cut) == 6
        keep = ~ref.ambiguous & ~np.isin(ref.tri, cut) & (gpu.linear_depth() > 1.05)
        assert keep.sum() > 300
        err = np.abs(gpu.color[..., :3] - ref.color[..., :3])[keep]
        assert err.max() < ORACLE_TOL


def test_edge_on_faces_produce_no_pixels():
    """The cube's eight side triangles project to lines: numpy assigns no pixel to them,
    and (test_hard_case_renders_finite_and_bounded) the GPU coverage equals numpy's."""
    case = _case("edge-on")
    ref = cpu.render(hard_case_scene(case, "flat", SIZE))
    n = np.cross(*(case.mesh.triangles[:, 1:] - case.mesh.triangles[:, :1]).transpose(1, 0, 2))
    side = np.flatnonzero(n[:, 2] == 0)
    assert len(side) == 8
    assert ref.covered.sum() > 100
    assert not np.isin(ref.tri, side).any()


def test_point_light_on_a_vertex_gives_that_vertex_no_light():
    """position - p = 0 at the centre vertex: L = 0 there, so its diffuse sample is 0."""
    case = _case("point-light-on-vertex")
    scene = hard_case_scene(case, "walia-singh", SIZE)
    plan = setup.plan_scene(scene, {})
    (draw,) = plan.draws
    geom = setup.geometry(draw.item, plan.offset, draw.method.keypoints)
    shade = setup.shading(
        draw.variant, geom, plan.lights, draw.item.material, plan.frame, plan.offset
    )
    corner_samples = shade.tri.reshape(len(geom.triangles), 12)[:, :3]  # C200..C002 = c0..c2
    at_light = case.mesh.faces == 40
    assert at_light.sum() == 6
    np.testing.assert_array_equal(corner_samples[at_light], 0.0)
    assert np.abs(corner_samples[~at_light]).max() > 0.1


def test_highlight_culling_follows_shininess(glshade_gl):
    """Shininess 10 000 culls the highlight on nearly every triangle, shininess 1 on far
    fewer (only where n.H is below 0.5/255 / ks everywhere)."""
    share = {}
    for name in ("shininess-1", "shininess-10000"):
        info = glshade_gl.render(hard_case_scene(_case(name), "walia-singh", SIZE)).info
        share[name] = info["draws"][0]["culled_triangles"]["highlight_culled"][0]
    assert share["shininess-10000"] > 0.9
    assert share["shininess-1"] < 0.5


def test_ks_zero_compiles_no_specular(glshade_gl):
    for method in METHODS:
        info = glshade_gl.render(hard_case_scene(_case("ks-0"), method, SIZE)).info
        assert "SPECULAR" not in info["draws"][0]["defines"]


# --- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("vertices", "faces", "fragment"),
    [
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, np.nan, 0]], [[0, 1, 2]], "vertex 3 is not finite"),
        ([[0, 0, 0], [np.inf, 0, 0], [0, 1, 0]], [[0, 1, 2]], "vertex 1 is not finite"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 1, 3]], "face 1 has index out of"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, -1, 2]], "face 0 has index out of range"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1.5, 2]], "face indices must be integers"),
        ([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]], "vertices must have shape (n, 3)"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.zeros((0, 3), int), "no faces"),
    ],
)
def test_bad_mesh_arrays_name_the_first_bad_item(vertices, faces, fragment):
    with pytest.raises(MeshError) as info:
        Mesh(np.asarray(vertices, dtype=float), np.asarray(faces), name="m")
    assert str(info.value).startswith("m: ") and fragment in str(info.value)


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda: Light(type="point", position=(0, np.nan, 1)), "light.position[1] = nan"),
        (lambda: Light(color=(1, -0.5, 1)), "light.color[1] = -0.5 must be >= 0"),
        (lambda: Light(direction=(0, 0, 0)), "light.direction = [0.0, 0.0, 0.0] has zero length"),
        (lambda: Camera(eye=(0, 0, 0), target=(0, 0, 0)), "equals camera.target"),
        (lambda: Camera(up=(0, 0, 1)), "camera.up"),
    ],
)
def test_bad_scene_values_name_the_key(make, fragment):
    with pytest.raises(SceneError) as info:
        make()
    assert fragment in str(info.value)


def test_failed_render_writes_no_file(glshade_gl, tmp_path):
    """A scene that cannot be rendered (over the size limit) raises before anything is
    written; a failed save leaves no partial file."""
    too_big = glshade_gl.limits["max_size"] + 1
    scene = hard_case_scene(_case("single-triangle"), "flat", (too_big, 4))
    out = tmp_path / "out.png"
    with pytest.raises(GlshadeError, match="exceeds this GL's limit"):
        glshade_gl.render(scene).save(out)
    result = glshade_gl.render(hard_case_scene(_case("single-triangle"), "flat", (8, 8)))
    with pytest.raises(GlshadeError):
        result.save(tmp_path / "out.unknown-format")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", RENDER_CASES)
def test_hard_case_with_gpu_controls_renders_finite_and_bounded(glshade_gl, name):
    """walia-singh's control values formed in float32 in the shader (controls = "gpu")
    stay finite, bounded and on the oracle for every case."""
    scene = hard_case_scene(_case(name), "walia-singh", SIZE)
    scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, controls="gpu"))
    _check_hard_case(glshade_gl, name, scene)
