"""The fast setup and relight paths against the formulas written out plainly.

setup.shading computes walia-singh's control values keypoint-major, with the perspective
eye's terms cached and n.H from the short form (n.L + n.V) / sqrt(1 + |V|^2 + 2 L.V); these
tests compare it with normalize(L + V) formed at every keypoint, and check that blocking,
threads, caching and the upload layout change no value.
"""

from __future__ import annotations

import numpy as np
import pytest

from glshade.errors import EnvError
from glshade.geometry import controls, keypoints, parallel, setup
from glshade.meshes import builtin
from glshade.scene.camera import bounding_sphere
from glshade.scene.model import Camera, Light, Material, RenderSettings, Scene, SceneMesh


def _scene(mesh, lights, camera, material=None):
    settings = RenderSettings(method="walia-singh", size=(64, 64), samples=0)
    item = SceneMesh(mesh, material=material or Material(shininess=30.0))
    return Scene((item,), tuple(lights), camera, settings)


def _shade(scene, cache=None, out=None):
    plan = setup.plan_scene(scene)
    (draw,) = plan.draws
    item, variant, frame, offset, lights = (
        draw.item,
        draw.variant,
        plan.frame,
        plan.offset,
        plan.lights,
    )
    geom = setup.geometry(item, offset, draw.method.keypoints)
    shade = setup.shading(variant, geom, lights, item.material, frame, offset, cache=cache, out=out)
    return shade, geom, frame, offset, lights, variant


def _plain(geom, frame, offset, lights):
    """(m, n, 12) control values with L, V and H formed at every keypoint."""
    kn = geom.keypoints
    kp = keypoints.keypoint_positions(geom.triangles)
    view = controls.view_of(frame, offset)
    V = controls.to_eye(view, kp)
    out = []
    for light in lights:
        L = controls.to_light(light, kp, offset)
        L = np.broadcast_to(L, kp.shape)
        H = controls.half_vector(L, V)
        cd = controls.control_values(np.einsum("mkc,mkc->mk", kn, L))
        cs = controls.control_values(np.einsum("mkc,mkc->mk", kn, H))
        out.append(np.concatenate([cd, cs], axis=1))
    return np.stack(out, axis=1)


PERSPECTIVE = Camera("perspective", eye=(0.3, 0.4, 3.0), fov=45.0)
ORTHO = Camera("orthographic", eye=(0.3, 0.4, 3.0), height=2.5)


@pytest.mark.parametrize("camera", [PERSPECTIVE, ORTHO], ids=["perspective", "ortho"])
@pytest.mark.parametrize(
    "lights",
    [
        (Light(direction=(-1, -1, -1)),),
        (Light(direction=(1, -0.2, -1)), Light(direction=(0, 1, 0.3), intensity=0.5)),
        (Light(direction=(-1, -1, -1)), Light("point", position=(1.5, 0.5, 2.0))),
    ],
    ids=["one", "two", "with-point"],
)
@pytest.mark.parametrize("mesh", ["sphere", "wave", "torus"])
def test_controls_equal_the_plain_formula(mesh, lights, camera):
    m = builtin(mesh, **({"resolution": 24} if mesh == "wave" else {}))
    shade, geom, frame, offset, lights, _ = _shade(_scene(m, lights, camera))
    got = shade.tri.reshape(geom.count, len(lights), 12)
    np.testing.assert_allclose(got, _plain(geom, frame, offset, lights), rtol=0, atol=1e-12)


def test_light_opposite_the_eye_takes_the_exact_half_vector():
    # L = -V exactly at one keypoint and within 1e-5 at its neighbours: the short form's
    # square |L + V|^2 cancels there, and those samples must come from H itself
    mesh = builtin("sphere", segments=12, rings=6)
    eye = np.array([0.0, 0.0, 3.0])
    scene = _scene(mesh, (Light(),), Camera("perspective", eye=tuple(eye), fov=40.0))
    offset, _ = bounding_sphere(scene.bounds)
    target = keypoints.keypoint_positions(mesh.triangles)[5, 4]
    V = (eye - target) / np.linalg.norm(eye - target)
    scene = _scene(mesh, (Light(direction=tuple(V)),), scene.camera)  # travels along V
    shade, geom, frame, offset, lights, _ = _shade(scene)
    assert np.isfinite(shade.tri).all()
    got = shade.tri.reshape(geom.count, 1, 12)
    np.testing.assert_allclose(got, _plain(geom, frame, offset, lights), rtol=0, atol=1e-9)


def test_relight_from_the_cache_equals_a_fresh_setup():
    mesh = builtin("torus")
    a = (Light(direction=(-1, -1, -1)),)
    b = (Light(direction=(1, -0.3, -1)),)
    cache: dict = {}
    shade_a, geom, frame, offset, lights, variant = _shade(
        _scene(mesh, a, PERSPECTIVE), cache=cache
    )
    # the first setup with an eye keeps no eye terms; the first relight with it does
    assert cache["eye"] == PERSPECTIVE.eye and "eye-terms" not in cache
    mat = Material(shininess=30.0)
    relit = setup.shading(variant, geom, b, mat, frame, offset, cache=cache)
    assert len(cache["eye-terms"].terms) == 1  # one block
    fresh = _shade(_scene(mesh, b, PERSPECTIVE))[0]
    np.testing.assert_array_equal(relit.tri, fresh.tri)
    np.testing.assert_array_equal(relit.flags, fresh.flags)
    again = setup.shading(variant, geom, a, mat, frame, offset, cache=cache)  # from the kept
    np.testing.assert_array_equal(again.tri, shade_a.tri)
    np.testing.assert_array_equal(again.flags, shade_a.flags)


def test_float32_output_is_the_float64_result_cast():
    mesh = builtin("sphere", segments=40, rings=20)
    scene = _scene(mesh, (Light(),), PERSPECTIVE)
    f64, geom = _shade(scene)[:2]
    out = (np.zeros((geom.count, 15), np.float32), np.zeros(geom.count, np.uint32))
    f32 = _shade(scene, out=out)[0]
    np.testing.assert_array_equal(out[0][:, :12], f64.tri.astype(np.float32))
    np.testing.assert_array_equal(out[0][:, 12:], 0.0)
    np.testing.assert_array_equal(f32.flags, f64.flags)


def test_threads_and_blocks_change_no_bit(monkeypatch):
    # 20k triangles in 1000-triangle blocks on two threads, against one whole-array block
    mesh = builtin("sphere", segments=100, rings=101)
    scene = _scene(mesh, (Light(), Light("point", position=(2, 1, 2))), PERSPECTIVE)
    monkeypatch.setattr(parallel, "BLOCK", 1000)
    monkeypatch.setattr(parallel, "SERIAL_BELOW", 2000)
    monkeypatch.setenv("GLSHADE_THREADS", "2")
    threaded, geom_t = _shade(scene)[:2]
    monkeypatch.setenv("GLSHADE_THREADS", "1")
    monkeypatch.setattr(parallel, "SERIAL_BELOW", 10**9)  # one whole-array block
    serial, geom_s = _shade(scene)[:2]
    np.testing.assert_array_equal(geom_t.keypoints, geom_s.keypoints)
    np.testing.assert_array_equal(threaded.tri, serial.tri)
    np.testing.assert_array_equal(threaded.flags, serial.flags)


def test_for_blocks_covers_the_range_once_and_reraises(monkeypatch):
    monkeypatch.setenv("GLSHADE_THREADS", "2")
    n = 5 * parallel.BLOCK + 7
    seen = np.zeros(n, dtype=int)

    def mark(sl):
        seen[sl] += 1

    parallel.for_blocks(n, mark)
    assert (seen == 1).all()

    def fail(sl):
        if sl.start >= 2 * parallel.BLOCK:
            raise ValueError("block failed")

    with pytest.raises(ValueError, match="block failed"):
        parallel.for_blocks(n, fail)
    parallel.for_blocks(0, fail)  # nothing to do


def test_threads_setting(monkeypatch):
    monkeypatch.setenv("GLSHADE_THREADS", "3")
    assert parallel.threads() == 3
    monkeypatch.setenv("GLSHADE_THREADS", " ")
    assert 1 <= parallel.threads() <= 8
    for bad in ("0", "many", "2.5"):
        monkeypatch.setenv("GLSHADE_THREADS", bad)
        with pytest.raises(EnvError, match=f"GLSHADE_THREADS='{bad}' is not allowed; use a whole"):
            parallel.threads()


def test_highlight_root_test_equals_the_pow_test():
    # P < (budget / scale)^(1/n)  <=>  scale * clip(P, 0, 1)^n < budget, away from the root
    rng = np.random.default_rng(4)
    cs = rng.uniform(-0.5, 1.5, size=(6, 20000))
    mat = Material(specular=0.6, shininess=25.0)
    light = Light(intensity=0.8)
    cd = np.ones_like(cs)
    bits = controls.light_cull_bits(cd, cs, light, mat, 2)
    peak = np.clip(controls.bernstein_points(cs.T).max(axis=1), 0.0, 1.0)
    scale = mat.specular * float(np.max(light.radiance * mat.specular_color))
    budget = controls.CULL_THRESHOLD / 2
    want = scale * peak**mat.shininess < budget
    near = np.isclose(scale * peak**mat.shininess, budget, rtol=1e-9)
    assert want.any() and (~want).any()
    np.testing.assert_array_equal(((bits >> 1) & 1).astype(bool)[~near], want[~near])
    assert not (bits & 1).any()  # all diffuse controls 1: nothing dark


def test_arch_rows_equals_the_paper_test():
    # random edges plus the cases at the threshold: |n.E| just below and at tol, E = 0
    rng = np.random.default_rng(7)
    k = 4000
    ni = rng.normal(size=(k, 3))
    nj = rng.normal(size=(k, 3))
    edge = rng.normal(size=(k, 3)) * rng.choice([1e-6, 1.0, 1e6], size=(k, 1))
    edge[:10] = 0.0  # zero-length edges are arch-type
    # n.E exactly 0 on some rows, by projecting E out of ni
    ni[10:50] -= (np.einsum("ij,ij->i", ni[10:50], edge[10:50]) / (edge[10:50] ** 2).sum(1))[
        :, None
    ] * edge[10:50]
    want = keypoints.arch_test(ni, nj, edge)
    got = keypoints.arch_rows(ni.T.copy(), nj.T.copy(), edge.T.copy())
    np.testing.assert_array_equal(got, want)
    assert want.any() and (~want).any()


@pytest.mark.parametrize("mode", ["mean", "area", "angle"])
@pytest.mark.parametrize("degenerate", [False, True], ids=["plain", "with-degenerate-face"])
def test_setup_keypoints_equal_the_keypoint_normals(degenerate, mode):
    # the plain mesh takes the component-major gather into the blocks; a degenerate face
    # sends the setup through corner_normals' fallbacks instead: both give keypoint_normals
    from glshade.geometry.normals import corner_normals
    from glshade.meshes.mesh import Mesh

    m = builtin("wave", resolution=12)
    if degenerate:
        f = np.vstack([m.faces, [[0, 0, 1]]])  # a zero-area face
        m = Mesh(m.vertices, f)
    item = SceneMesh(m, material=Material(), normals=mode)
    geom = setup.geometry(item, np.zeros(3), True)
    cn, face = corner_normals(m.vertices, m.faces, mode)
    want = keypoints.keypoint_normals(m.triangles, cn, face)
    np.testing.assert_allclose(geom.keypoints, want, rtol=0, atol=1e-15)
    np.testing.assert_allclose(geom.normals, cn, rtol=0, atol=1e-15)
    np.testing.assert_allclose(geom.face, face, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(geom.triangles, m.triangles)
    flat = setup.geometry(item, np.zeros(3), False)  # phong's setup: no keypoints
    np.testing.assert_allclose(flat.normals, cn, rtol=0, atol=1e-15)


def test_eye_on_a_keypoint_takes_v_zero_there():
    # the eye exactly at a vertex of the mesh: V = 0 there (no NaN), so H = L and
    # |L + V|^2 = 1 instead of the short form's 2 + 2 L.V
    mesh = builtin("sphere", segments=12, rings=6)
    vertex = mesh.triangles[20, 1]
    camera = Camera("perspective", eye=tuple(vertex), target=(0.0, 0.0, 0.0), fov=60.0)
    scene = _scene(mesh, (Light(direction=(-1, -0.5, -1)),), camera)
    shade, geom, frame, offset, lights, _ = _shade(scene)
    view = controls.view_of(frame, offset)
    terms = controls.eye_terms(
        geom.keypoint_block(slice(0, geom.count)), geom.triangles.transpose(2, 1, 0), view
    )
    assert terms.at_eye is not None and np.isfinite(terms.V).all()
    ks, rows = terms.at_eye
    assert (ks < 3).all()  # at corners only
    np.testing.assert_array_equal(terms.V[:, ks, rows], 0.0)
    got = shade.tri.reshape(geom.count, 1, 12)
    np.testing.assert_allclose(got, _plain(geom, frame, offset, lights), rtol=0, atol=1e-12)


def test_culling_shares_are_the_flag_bits_means(monkeypatch):
    # per-block counts summed over several blocks, against the flags themselves
    monkeypatch.setattr(parallel, "BLOCK", 500)
    monkeypatch.setattr(parallel, "SERIAL_BELOW", 1000)
    mesh = builtin("sphere", segments=60, rings=31)
    lights = (Light(direction=(-1, -1, -1)), Light(direction=(1, 0.2, -1), intensity=0.4))
    shade = _shade(_scene(mesh, lights, PERSPECTIVE, Material(shininess=60.0)))[0]
    flags = shade.flags
    for i in range(2):
        assert shade.stats["diffuse_culled"][i] == np.mean((flags >> (2 * i)) & 1)
        assert shade.stats["highlight_culled"][i] == np.mean((flags >> (2 * i + 1)) & 1)
    assert 0 < shade.stats["highlight_culled"][0] < 1


def test_corner_rows_are_the_triangles_component_major(monkeypatch):
    # gathered with the offset, block by block, against vertices[faces] - offset; any slice
    # (also one straddling blocks) reads the same values
    from glshade.geometry.normals import CornerRows

    monkeypatch.setattr(parallel, "BLOCK", 700)
    monkeypatch.setattr(parallel, "SERIAL_BELOW", 1400)
    mesh = builtin("sphere", segments=60, rings=31)
    offset = np.array([0.25, -1.5, 3.0])
    rows = CornerRows.gather(mesh.vertices, mesh.faces, offset)
    want = mesh.vertices[mesh.faces] - offset
    assert len(rows.blocks) == -(-len(mesh.faces) // 700)
    np.testing.assert_array_equal(rows.triangles(), want)
    for sl in (slice(0, 700), slice(650, 2200), slice(3000, len(mesh.faces))):
        np.testing.assert_array_equal(rows.block(sl), want[sl].transpose(2, 1, 0))
    again = CornerRows.of(want)
    assert again.blocks.keys() == rows.blocks.keys()
    np.testing.assert_array_equal(again.triangles(), want)


def test_block_views_split_one_buffer(monkeypatch):
    monkeypatch.setattr(parallel, "BLOCK", 100)
    monkeypatch.setattr(parallel, "SERIAL_BELOW", 200)
    views = parallel.block_views(450, (3, 6))
    assert list(views) == [(0, 100), (100, 200), (200, 300), (300, 400), (400, 450)]
    base = views[(0, 100)].base
    for (a, b), v in views.items():
        assert v.shape == (3, 6, b - a) and v.flags.c_contiguous and v.base is base
    assert parallel.slices(150) == [slice(0, 150)]  # below SERIAL_BELOW: one block
    assert list(parallel.block_views(150, (2,))) == [(0, 150)]
