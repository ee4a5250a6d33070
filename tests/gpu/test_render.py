"""Real rendering on the headless GL (Mesa llvmpipe in CI) against numpy and the spec."""

import numpy as np
import pytest
from helpers import EXAMPLES

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, cpu
from glshade.gpu.renderer import Renderer
from glshade.meshes import builtin, load_mesh
from glshade.methods import all_methods


def _oracle_params() -> list:
    """Every registered method (built-in, entry point), skipped with the reason where it
    has no numpy evaluation to compare with."""
    out = []
    for m in all_methods():
        skip = pytest.mark.skip(reason=f"method {m.name!r} ({m.origin}) has no numpy evaluation")
        out.append(pytest.param(m.name, marks=() if m.evaluate else skip, id=m.name))
    return out


#: the oracle tests run on the icosphere, an analytic builtin, so ``reference`` is one too
METHODS = _oracle_params()
ORTHO = Camera("orthographic", eye=(0.4, 0.3, 4.0), target=(0, 0, 0), up=(0, 1, 0), height=2.4)
PERSP = Camera("perspective", eye=(0.4, 0.3, 4.0), target=(0, 0, 0), up=(0, 1, 0), fov=38)
LIGHTS = (
    Light(direction=(-1, -0.8, -2)),
    Light("point", position=(2, 2, 3), color=(0.6, 0.5, 0.4), intensity=0.9),
)


def _scene(mesh, method, camera=ORTHO, lights=LIGHTS, size=(64, 64), **render):
    mat = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.7, specular=0.5, shininess=16)
    return Scene(
        (SceneMesh(mesh, material=mat),),
        lights,
        camera,
        RenderSettings(method=method, size=size, samples=0, **render),
    )


def _compare(gpu, oracle):
    ok = ~oracle.ambiguous
    assert np.array_equal(gpu.mask[ok], oracle.covered[ok]), "coverage differs"
    both = gpu.mask & oracle.covered & ok
    assert both.sum() > 100
    return np.abs(gpu.color[..., :3] - oracle.color[..., :3])[both].max()


@pytest.mark.parametrize("method", METHODS)
def test_every_method_equals_numpy_at_pixel_centres(glshade_gl, method):
    mesh = builtin("icosphere", level=1)  # 80 triangles
    scene = _scene(mesh, method)
    err = _compare(glshade_gl.render(scene), cpu.render(scene))
    assert err < 1e-4


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("bary", ["perspective", "screen"])
def test_perspective_camera_and_barycentrics_equal_numpy(glshade_gl, method, bary):
    scene = _scene(builtin("icosphere", level=1), method, camera=PERSP, barycentrics=bary)
    assert _compare(glshade_gl.render(scene), cpu.render(scene)) < 1e-4


def test_screen_and_perspective_barycentrics_differ_under_perspective(glshade_gl):
    base = _scene(builtin("wave", resolution=4), "phong", camera=PERSP)
    a = glshade_gl.render(base).color
    b = glshade_gl.render(base.with_render(barycentrics="screen")).color
    assert np.abs(a - b).max() > 1e-3


def test_walia_singh_equals_unnormalized_lee_jen(glshade_gl):
    mesh = builtin("sphere")
    scene = _scene(
        mesh,
        "walia-singh",
        lights=(Light(direction=(-1, -1, -2)),),
        size=(96, 96),
        highlight_culling=False,
    )
    ws = glshade_gl.render(scene).color
    lj = glshade_gl.render(scene.with_render(method="lee-jen"), unnormalized_lee_jen=True).color
    assert np.abs(ws - lj).max() < 1e-4
    normalized = glshade_gl.render(scene.with_render(method="lee-jen")).color
    assert np.abs(ws - normalized).max() > 1e-3  # they differ only by the normalization


def test_walia_singh_looks_like_lee_jen_on_the_136_triangle_sphere(glshade_gl):
    mesh = builtin("sphere", segments=17, rings=5)
    assert len(mesh.faces) == 136
    scene = _scene(mesh, "walia-singh", lights=(Light(direction=(-1, -1, -1.5)),), size=(256, 256))
    ws = glshade_gl.render(scene)
    lj = glshade_gl.render(scene.with_render(method="lee-jen"))
    m = ws.mask & lj.mask
    rms = np.sqrt(np.mean((ws.color[..., :3] - lj.color[..., :3])[m] ** 2))
    assert 0 < rms < 2 / 255


def test_zigzag_shows_in_lee_jen_and_walia_singh_but_not_phong(glshade_gl):
    cam = Camera("orthographic", eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), height=2.2)
    light = (Light(direction=(-1.0, 0.0, -1.2)),)  # slanted along x: slopes differ
    scene = Scene(
        (SceneMesh(builtin("zigzag"), material=Material(specular=0.0)),),
        light,
        cam,
        RenderSettings(size=(200, 110), samples=0),
    )
    # columns over the two middle quads, where every vertex normal is exactly (0, 0, 1)
    xs = (np.arange(200) + 0.5) / 200 * 2.2 * 200 / 110 - 1.1 * 200 / 110
    rising = (xs > -0.9) & (xs < -0.1)  # quad from x=-1 (z=.5) to 0 (z=-.5): faces +x
    falling = (xs > 0.1) & (xs < 0.9)
    rows = slice(20, 90)
    values = {}
    for method in ("phong", "gouraud", "lee-jen", "walia-singh"):
        img = glshade_gl.render(scene.with_render(method=method)).color[rows, :, 0]
        values[method] = (img[:, rising], img[:, falling])
    for flat_method in ("phong", "gouraud"):
        r, f = values[flat_method]
        assert np.ptp(r) < 1e-5 and np.ptp(f) < 1e-5 and abs(r.mean() - f.mean()) < 1e-5
    for method in ("lee-jen", "walia-singh"):
        r, f = values[method]
        # light from +x: the quad facing +x is brighter on average, by a visible margin
        assert r.mean() - f.mean() > 0.05
        assert np.ptp(r) > 0.05  # and shading varies across each quad


@pytest.mark.parametrize("name", ["sphere", "torus", "bunny"])
def test_highlight_and_diffuse_culling_change_no_pixel_by_half_a_step(glshade_gl, name):
    mesh = load_mesh(EXAMPLES / "bunny.obj") if name == "bunny" else builtin(name)
    lights = (
        Light(direction=(-1, -1, -1)),
        Light(direction=(1, -0.2, -0.5), intensity=0.7),
        Light("point", position=(0.5, 2, 2), intensity=0.8),
    )
    for shininess in (5, 80):
        scene = Scene(
            (SceneMesh(mesh, material=Material(shininess=shininess, specular=0.8)),),
            lights,
            None,
            RenderSettings(size=(128, 128), samples=0),
        )
        culled = glshade_gl.render(scene, explain=True)
        plain = glshade_gl.render(scene.with_render(highlight_culling=False, diffuse_culling=False))
        assert np.abs(culled.color - plain.color).max() < 0.5 / 255
        share = culled.info["draws"][0]["culled_triangles"]["highlight_culled"]
        assert max(share) > 0.3  # culling really happened


@pytest.mark.subprocess
@pytest.mark.slow
def test_both_backends_render_the_same_image(glshade_gl, tmp_path):
    """EGL and OSMesa give the same pixels. The other backend runs in its own process:
    both are Mesa and share its per-thread current context, so one process should use one
    backend (see the README)."""
    import subprocess
    import sys

    other = "osmesa" if glshade_gl.backend == "egl" else "egl"
    out = tmp_path / "other.npy"
    cmd = [
        sys.executable,
        "-m",
        "glshade",
        "render",
        "--builtin",
        "torus",
        "--size",
        "96x96",
        "--samples",
        "0",
        "--backend",
        other,
        "-o",
        str(out),
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    scene = Scene((SceneMesh(builtin("torus")),), render=RenderSettings(size=(96, 96), samples=0))
    a = glshade_gl.render(scene).color
    b = np.load(out)
    assert np.array_equal(a[..., 3] > 0, b[..., 3] > 0)
    assert np.abs(a - b).max() < 1e-5


def test_output_conventions_row_zero_on_top_alpha_and_depth(glshade_gl):
    # one triangle in the upper half of an orthographic view, at z = 0.5
    from glshade import Mesh

    tri = Mesh(np.array([[-1, 0.2, 0.5], [1, 0.2, 0.5], [0, 1.0, 0.5]]), np.array([[0, 1, 2]]))
    cam = Camera(
        "orthographic", eye=(0, 0, 3), target=(0, 0, 0), up=(0, 1, 0), height=2.0, near=1.0, far=5.0
    )
    res = glshade_gl.render(
        Scene(
            (SceneMesh(tri),),
            (Light(),),
            cam,
            RenderSettings(size=(40, 40), samples=0, background=(0.1, 0.2, 0.3, 0.0)),
        )
    )
    assert res.color.dtype == np.float32 and res.color.shape == (40, 40, 4)
    assert res.mask[:16].any() and not res.mask[20:].any()  # top rows only
    assert np.all(res.color[res.mask, 3] == 1.0)
    np.testing.assert_allclose(
        res.color[~res.mask], [[0.1, 0.2, 0.3, 0.0]] * (~res.mask).sum(), atol=1e-7
    )
    # window depth of z=0.5 seen from z=3 with near 1, far 5: (2.5 - 1) / 4
    np.testing.assert_allclose(res.depth[res.mask], 0.375, atol=1e-6)
    np.testing.assert_allclose(res.linear_depth()[res.mask], 2.5, atol=1e-5)


def test_msaa_matches_centre_shading_inside_and_blends_edges(glshade_gl):
    scene = _scene(builtin("sphere"), "walia-singh", size=(96, 96))
    one = glshade_gl.render(scene)
    four = glshade_gl.render(scene.with_render(samples=4))
    inner = one.mask.copy()
    for axis in (0, 1):  # pixels whose 3x3 neighbourhood is covered
        inner &= np.roll(one.mask, 1, axis) & np.roll(one.mask, -1, axis)
    # inside, only the sample positions differ: small; at the silhouette, alpha is fractional
    assert np.abs(one.color - four.color)[inner].max() < 0.05
    alpha = four.color[..., 3]
    assert ((alpha > 0) & (alpha < 1)).sum() > 50


def test_auto_framing_fits_the_mesh(glshade_gl):
    scene = Scene(
        (SceneMesh(load_mesh(EXAMPLES / "teapot.obj")),),
        render=RenderSettings(size=(80, 60), samples=0),
    )
    res = glshade_gl.render(scene)
    assert not res.mask[0].any() and not res.mask[-1].any()
    assert not res.mask[:, 0].any() and not res.mask[:, -1].any()
    # the bounding sphere fills FRAME_FILL (90 %) of the shorter side, so the projected
    # vertices span at least half of it and all lie inside the image
    from glshade.scene.camera import project

    xy = project(res.frame, scene.points, (80, 60))[:, :2]
    assert np.all((xy > 0) & (xy < [80, 60]))
    assert np.ptp(xy, axis=0).max() > 0.5 * 60


@pytest.mark.parametrize(
    ("n_lights", "overrides", "vertex_fetch"),
    [(7, None, True), (7, {"vertex_fetch": False}, False), (12, None, False)],
)
def test_many_lights_use_the_texture_paths_and_still_match_numpy(
    glshade_gl, n_lights, overrides, vertex_fetch
):
    """7 lights x 12 floats outgrow the 16 attributes but fit the varyings (fetched per
    vertex); 12 lights outgrow both (fetched per pixel at gl_PrimitiveID)."""
    lights = tuple(
        Light(direction=(np.cos(a), np.sin(a), -1.5), intensity=0.3)
        for a in np.linspace(0, 5, n_lights)
    )
    scene = _scene(builtin("icosphere", level=1), "walia-singh", lights=lights)
    res = glshade_gl.render(scene, variant_overrides=overrides)
    defines = res.info["draws"][0]["defines"]
    assert defines.get("TRI_TEXTURE")
    assert bool(defines.get("TRI_VERTEX_FETCH")) == vertex_fetch
    assert _compare(res, cpu.render(scene)) < 1e-4


@pytest.mark.parametrize(
    "method, overrides",
    [
        ("walia-singh", None),
        ("walia-singh", {"texture": True}),  # the texture path rewrites its texels
        ("lee-jen", None),  # nothing per triangle depends on the lights: uniforms only
        ("phong", None),
    ],
)
def test_relight_equals_a_fresh_render(glshade_gl, method, overrides):
    scene = _scene(builtin("torus"), method, size=(64, 64))
    moved = (Light(direction=(1, -0.5, -1)), LIGHTS[1])
    with glshade_gl.prepare(scene, variant_overrides=overrides) as p:
        glshade_gl.relight(p, moved)
        glshade_gl.draw(p)
        relit = glshade_gl.read(p).color
    again = Scene(scene.meshes, moved, scene.camera, scene.render)
    fresh = glshade_gl.render(again, variant_overrides=overrides).color
    assert np.array_equal(relit, fresh)
    assert not np.array_equal(relit, glshade_gl.render(scene, variant_overrides=overrides).color)


def test_one_context_serves_many_renders_without_growing_its_caches():
    r = Renderer()
    try:
        scene = _scene(builtin("sphere"), "walia-singh")
        r.render(scene)
        programs = len(r.programs)
        for _ in range(20):
            r.render(scene)
        assert len(r.programs) == programs
        assert r.ctx.error == "GL_NO_ERROR"
    finally:
        r.release()


@pytest.mark.parametrize("method", ["phong", "walia-singh"])
def test_specular_lut_matches_pow_within_the_interpolation_bound(glshade_gl, method):
    shininess, ks, n_lut = 24.0, 0.5, 4096
    mesh = builtin("sphere")
    scene = Scene(
        (SceneMesh(mesh, material=Material(specular=ks, shininess=shininess)),),
        (Light(direction=(-1, -1, -1.5)),),
        ORTHO,
        RenderSettings(method=method, size=(96, 96), samples=0, lut_size=n_lut),
    )
    with_pow = glshade_gl.render(scene)
    with_lut = glshade_gl.render(scene.with_render(specular_lut=True))
    assert "SPECULAR_LUT" in with_lut.info["draws"][0]["defines"]
    # linear interpolation of x^n on a grid of step h errs by at most h^2/8 max|f''|; GPUs
    # may filter with 8-bit weights, which errs by at most (one step of f) / 256
    h = 1.0 / (n_lut - 1)
    bound = ks * max(h * h / 8 * shininess * (shininess - 1), shininess * h / 256) + 1e-6
    diff = np.abs(with_pow.color - with_lut.color).max()
    assert diff <= bound
    assert with_pow.color[..., :3].max() > 0.9  # there is a highlight to compare


def test_relight_uploading_block_by_block_equals_a_fresh_render(glshade_gl, monkeypatch):
    # 2 304 triangles in blocks of 300 on two threads: each block's records go to the GL
    # buffer as it finishes (for_blocks' done), the last one shorter than the others
    from glshade.geometry import parallel

    monkeypatch.setattr(parallel, "BLOCK", 300)
    monkeypatch.setattr(parallel, "SERIAL_BELOW", 600)
    monkeypatch.setenv("GLSHADE_THREADS", "2")
    scene = _scene(builtin("torus"), "walia-singh", size=(64, 64))
    moved = (Light(direction=(1, -0.5, -1)), LIGHTS[1])
    uploads = []
    from glshade.gpu import upload

    with glshade_gl.prepare(scene) as p:
        real = upload.block_writer

        def counting(draw):
            up = real(draw)
            return lambda sl: uploads.append(sl) or up(sl)

        monkeypatch.setattr(upload, "block_writer", counting)
        glshade_gl.relight(p, moved)
        glshade_gl.draw(p)
        relit = glshade_gl.read(p).color
    assert [(s.start, s.stop) for s in uploads] == [
        (s, min(s + 300, 2304)) for s in range(0, 2304, 300)
    ]
    fresh = glshade_gl.render(Scene(scene.meshes, moved, scene.camera, scene.render)).color
    assert np.array_equal(relit, fresh)


@pytest.mark.parametrize("culling", [False, True])
def test_dense_mesh_walia_singh_within_half_a_step_of_the_exact_reference(glshade_gl, culling):
    # 261 120 triangles at 512²: most are smaller than a pixel, where the rasterizer's
    # interpolated barycentrics stop summing to 1 (Mesa llvmpipe: by up to ~1e-2). Without
    # the division by their sum walia-singh's intensity scales with that drift (2.2 steps
    # here); with it walia-singh equals unnormalized Lee-Jen, 0.07 steps from the exact
    # normals. Highlight culling may add less than half a step by construction (SPEC §3).
    mesh = builtin("sphere", segments=512, rings=256)
    cam = Camera("perspective", eye=(0.4, 0.3, 4.0), target=(0, 0, 0), up=(0, 1, 0), fov=32)
    scene = _scene(
        mesh,
        "walia-singh",
        camera=cam,
        lights=(Light(direction=(-1, -0.8, -2)),),
        size=(512, 512),
        highlight_culling=culling,
    )
    ws = glshade_gl.render(scene)
    ref = glshade_gl.render(scene.with_render(method="reference"))
    both = ws.mask & ref.mask
    assert both.sum() > 150_000
    worst = np.abs(ws.color[..., :3] - ref.color[..., :3]).max(axis=-1)[both].max() * 255
    assert worst < (0.5 if culling else 0.2), worst


@pytest.mark.parametrize("method", ["gouraud", "hybrid"])
def test_interpolated_vertex_colours_stay_above_the_ambient_term(glshade_gl, method):
    # Found by hypothesis: on this small perspective heightfield llvmpipe's vertex snapping
    # leaves a covered pixel centre just outside its triangle, where the interpolated vertex
    # colour extrapolated to -2.7e-4 (below Cm ka = 0, the lighting model's lower bound).
    v = np.array(
        [
            [-0.98046875, -0.921875, 0.0],
            [-0.48046875, -0.921875, 0.0],
            [0.01953125, -0.859375, -0.171875],
            [0.51953125, -0.921875, 0.0],
            [1.01953125, -0.921875, 0.0],
            [-0.98046875, 1.078125, 0.0],
            [-0.48046875, 0.8203125, 0.15625],
            [0.01953125, 1.078125, 0.0],
            [0.51953125, 1.078125, 0.0],
            [1.01953125, 1.078125, 0.0],
        ]
    )
    from glshade import Mesh

    f = [[0, 1, 5], [1, 2, 6], [2, 3, 8], [3, 4, 9], [1, 6, 5], [2, 7, 6], [2, 8, 7], [3, 9, 8]]
    # a red highlight and nothing else: no base colour, no ambient or diffuse term
    mat = Material(color=(0.0, 0.0, 0.0), ambient=0.0, diffuse=0.0,
                   specular=1.0, shininess=1.0, specular_color=(1.0, 0.0, 0.0))  # fmt: skip
    scene = Scene(
        (SceneMesh(Mesh(v, np.array(f)), material=mat),),
        (Light(direction=(1.0, 0.0, 0.0), color=(1.0, 0.0, 0.0)),),
        Camera("perspective", eye=(-0.75, 1.0, 4.625), target=(0, 0, 0), fov=84.625),
        RenderSettings(method=method, size=(24, 24), samples=0),
    )
    result = glshade_gl.render(scene)
    rgb = result.color[result.mask][:, :3]
    assert rgb[:, 0].max() > 0.5  # the highlight is there
    assert rgb.min() >= 0.0, rgb.min(axis=0)
