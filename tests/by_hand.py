"""Scenes whose every pixel is known from SPEC §2-§3 by hand, for the analytic tests.

Each scene is one large triangle seen from straight above by an orthographic camera, so a
pixel centre's world x, y (and so its barycentrics) follow from the camera alone; V is the
constant (0, 0, 1). The expected intensities are written here from the specification's
formulas, never through ``glshade.cpu`` (the oracle) or the setup, so a mistake shared by
the shader and the oracle still fails: ``tests/unit/test_analytic.py`` holds the oracle
to these values, ``tests/gpu/test_analytic_render.py`` the GPU.
"""

from __future__ import annotations

import math

import numpy as np

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh
from glshade.meshes.mesh import Mesh

SIZE = (48, 48)  # width, height in pixels
EXTENT = 4.0  # the orthographic camera's vertical extent in world units
V = np.array([0.0, 0.0, 1.0])  # to the eye, everywhere (orthographic, looking down -z)

# every shading method that lights a normal with SPEC §3's model (not `reference`, which
# needs an analytic builtin surface)
METHODS = ("flat", "gouraud", "phong", "lee-jen", "walia-singh", "hybrid", "schlick")


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def camera(extent: float = EXTENT) -> Camera:
    return Camera(projection="orthographic", eye=(0, 0, 5), target=(0, 0, 0), height=extent)


def pixel_xy(size: tuple[int, int] = SIZE, extent: float = EXTENT) -> np.ndarray:
    """(h, w, 2) world x, y of each pixel centre under :func:`camera`: row 0 on top, pixel
    (i, j) centred at (j + 1/2, i + 1/2) in window pixels (SPEC §8)."""
    w, h = size
    step = extent / h  # square pixels: the horizontal extent is extent * w / h
    j = np.arange(w) + 0.5
    i = np.arange(h) + 0.5
    x = (j - w / 2) * step
    y = (h / 2 - i) * step
    return np.stack(np.broadcast_arrays(x[None, :], y[:, None]), axis=-1)


def plane_triangle(normal=(0.0, 0.0, 1.0)) -> np.ndarray:
    """(3, 3) a large triangle through the origin with unit face normal ``normal`` wound
    counter-clockwise around it, whose top view covers most of the image."""
    n = unit(normal)
    # the triangle's top-view corners, lifted onto the plane n . p = 0
    xy = np.array([[-1.7, -1.5], [1.7, -1.5], [0.0, 1.7]])
    z = -(n[0] * xy[:, 0] + n[1] * xy[:, 1]) / n[2]
    tri = np.column_stack([xy, z])
    got = unit(np.cross(tri[1] - tri[0], tri[2] - tri[0]))
    assert np.allclose(got, n), "the plane must face the camera (n_z > 0)"
    return tri


def barycentrics(tri: np.ndarray, size: tuple[int, int] = SIZE) -> np.ndarray:
    """(h, w, 3) the barycentrics of each pixel centre's top-view point in ``tri``'s top
    view (orthographic from above: the same as on the 3D triangle)."""
    xy = pixel_xy(size)
    a, b, c = tri[:, :2]
    m = np.column_stack([b - a, c - a])  # (2, 2)
    uv = np.linalg.solve(m, (xy - a).reshape(-1, 2).T).T.reshape(xy.shape)
    return np.concatenate([1 - uv.sum(axis=-1, keepdims=True), uv], axis=-1)


def inside(b: np.ndarray, margin: float = 0.02) -> np.ndarray:
    """(h, w) bool: pixel centres at least ``margin`` (in barycentrics) inside."""
    return np.all(b > margin, axis=-1)


def scene(
    tri: np.ndarray,
    lights,
    material: Material,
    method: str,
    normals: np.ndarray | None = None,
    **render,
) -> Scene:
    mesh = Mesh(tri, np.array([[0, 1, 2]]), normals=normals)
    item = SceneMesh(mesh, material=material, midpoints="linear")
    settings = RenderSettings(method=method, size=SIZE, samples=0, **render)
    return Scene((item,), tuple(lights), camera(), settings)


def model(N, p, lights, mat: Material) -> np.ndarray:
    """SPEC §3's I for unit normals N (..., 3) at points p (..., 3): Cm ka + sum over
    lights of Il (kd Cm d + ks Cs s), d = max(0, N.L), s = (d > 0) max(0, N.H)^n,
    H = normalize(L + V)."""
    Cm, Cs = np.asarray(mat.color), np.asarray(mat.specular_color)
    N = np.broadcast_to(N, np.broadcast_shapes(np.shape(N), np.shape(p)))
    out = np.broadcast_to(Cm * mat.ambient, N.shape).astype(np.float64)
    for light in lights:
        Il = np.asarray(light.color) * light.intensity
        if light.type == "directional":
            L = np.broadcast_to(-unit(light.direction), N.shape)
        else:
            L = unit(np.asarray(light.position) - p)
        d = np.maximum(0.0, np.sum(N * L, axis=-1))
        H = unit(L + V)
        s = np.where(d > 0, np.maximum(0.0, np.sum(N * H, axis=-1)) ** mat.shininess, 0.0)
        out = out + Il * (mat.diffuse * d[..., None] * Cm + mat.specular * s[..., None] * Cs)
    return out


def equation1(samples: np.ndarray, b: np.ndarray) -> np.ndarray:
    """SPEC §2's B at barycentrics b (..., 3) from the six samples c0..c5 (6,)."""
    c0, c1, c2, c3, c4, c5 = samples
    c011, c101, c110 = 4 * c3 - c1 - c2, 4 * c4 - c2 - c0, 4 * c5 - c0 - c1
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return c0 * b0**2 + c1 * b1**2 + c2 * b2**2 + c110 * b0 * b1 + c011 * b1 * b2 + c101 * b2 * b0


def linear_keypoints(n: np.ndarray) -> np.ndarray:
    """(6, 3): the corner normals n0..n2 and the linear midpoints of the edges (P1,P2),
    (P2,P0), (P0,P1) (SPEC §1, ``midpoints = "linear"``)."""
    n = unit(n)
    return np.concatenate([n, unit(n[[1, 2, 0]] + n[[2, 0, 1]])])


def walia_singh(b, keypoints, light: Light, mat: Material, clamp_first: str = ""):
    """SPEC §3's walia-singh I for one directional light at barycentrics b (..., 3), with
    an orthographic camera (L, H constant), from the keypoint normals (6, 3).

    ``clamp_first="specular"`` (or ``"diffuse"``) clamps those six samples to [0, 1] before
    Equation 1, which the specification forbids: the tests use it to show they can tell.
    """
    L = -unit(light.direction)
    H = unit(L + V)
    cd, cs = keypoints @ L, keypoints @ H
    if clamp_first == "diffuse":
        cd = np.clip(cd, 0, 1)
    if clamp_first == "specular":
        cs = np.clip(cs, 0, 1)
    d = np.clip(equation1(cd, b), 0.0, 1.0)
    s = np.where(d > 0, np.clip(equation1(cs, b), 0.0, 1.0) ** mat.shininess, 0.0)
    Cm, Cs = np.asarray(mat.color), np.asarray(mat.specular_color)
    Il = np.asarray(light.color) * light.intensity
    return Cm * mat.ambient + Il * (
        mat.diffuse * d[..., None] * Cm + mat.specular * s[..., None] * Cs
    )


# --- the cases: (scene, expected (h, w, 3) linear RGB, pixels to compare (h, w) bool) ---

MATTE = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.7, specular=0.0)
SHINY = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.6, specular=1.0, shininess=1)


def flat_under_a_point_light():
    """``flat``, one triangle under a near point light: every pixel is the model lit once
    with the face normal at the hand-computed centroid."""
    tri = plane_triangle()
    light = Light("point", position=(1.2, 0.9, 0.6))
    mat = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.7, specular=0.5, shininess=8)
    centroid = (tri[0] + tri[1] + tri[2]) / 3
    expected = model(np.array([0.0, 0.0, 1.0]), centroid, [light], mat)
    b = barycentrics(tri)
    full = np.broadcast_to(expected, b.shape).copy()
    return scene(tri, [light], mat, "flat"), full, inside(b)


def half_intensity(method: str):
    """A plane facing a directional light of intensity 0.5 at 45 degrees, no specular:
    ``Cm ka + 0.5 kd Cm cos(theta)`` everywhere."""
    tri = plane_triangle()
    light = Light(direction=(-1.0, 0.0, -1.0), intensity=0.5)
    cos_theta = np.sqrt(0.5)  # N = (0, 0, 1), L = (1, 0, 1)/sqrt(2)
    Cm = np.asarray(MATTE.color)
    expected = Cm * MATTE.ambient + 0.5 * MATTE.diffuse * Cm * cos_theta
    b = barycentrics(tri)
    full = np.broadcast_to(expected, b.shape).copy()
    return scene(tri, [light], MATTE, method), full, inside(b)


def unlit_but_facing_the_half_vector(method: str, **render):
    """A plane whose normal N has N.L < 0 < N.H: the diffuse term is 0, so the (d > 0)
    gate must keep the highlight off: every pixel is Cm ka."""
    n = unit([-1.0, 0.0, 1.2])
    light = Light(direction=(-1.0, 0.0, -0.1))
    L = -unit(light.direction)
    assert n @ L < 0 < n @ unit(L + V)  # by hand: -0.56 and +0.14
    tri = plane_triangle(n)
    b = barycentrics(tri)
    full = np.broadcast_to(np.asarray(SHINY.color) * SHINY.ambient, b.shape).copy()
    return scene(tri, [light], SHINY, method, **render), full, inside(b)


def straddling_specular_samples(**render):
    """``walia-singh`` with n = 1 on one triangle whose vertex normals lean outwards so
    that the specular samples nk.H straddle 0: Equation 1 from the raw samples, clamped
    after interpolating. Returns also the image with the samples clamped first."""
    tri = plane_triangle()
    normals = unit((tri - tri.mean(axis=0)) * 1.3 + [0.0, 0.0, 1.0])
    light = Light(direction=(-1.0, -0.5, -0.3))
    kp = linear_keypoints(normals)
    b = barycentrics(tri)
    expected = walia_singh(b, kp, light, SHINY)
    wrong = walia_singh(b, kp, light, SHINY, clamp_first="specular")
    cs = kp @ unit(-unit(light.direction) + V)
    assert cs.min() < -0.2 and cs.max() > 0.9  # straddling 0
    found = scene(tri, [light], SHINY, "walia-singh", normals=normals, **render)
    return found, expected, inside(b), wrong


def facing_the_half_vector(method: str):
    """A plane whose normal is H = normalize(L + V): N.H = 1, so s = 1 for any n, and
    I = Cm ka + Il (kd Cm N.L + ks Cs)."""
    light = Light(direction=(-1.0, 0.0, -1.0))
    L = -unit(light.direction)
    n = unit(L + V)
    mat = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.6, specular=0.3, shininess=50)
    Cm, Cs = np.asarray(mat.color), np.asarray(mat.specular_color)
    cos_l = np.cos(np.pi / 8)  # N lies halfway between L and V, 45 degrees apart
    expected = Cm * mat.ambient + mat.diffuse * Cm * cos_l + mat.specular * Cs
    tri = plane_triangle(n)
    b = barycentrics(tri)
    full = np.broadcast_to(expected, b.shape).copy()
    return scene(tri, [light], mat, method), full, inside(b)


SPHERE_EXTENT = 2.4


def sphere_highlight(method: str, level: int = 4, size: tuple[int, int] = (96, 96)):
    """A unit sphere (an icosphere of ``level``), specular only (n = 200), under a
    directional light: the highlight peaks where the normal is H = normalize(L + V), which
    from above is the pixel over (H.x, H.y). Returns the scene and that point in window
    pixels (column, row), continuous."""
    from glshade import builtin

    light = Light(direction=(-0.6, -0.3, -1.0))
    H = unit(-unit(light.direction) + V)
    mat = Material(color=(1, 1, 1), ambient=0.0, diffuse=0.0, specular=1.0, shininess=200)
    item = SceneMesh(builtin("icosphere", level=level), material=mat)
    settings = RenderSettings(method=method, size=size, samples=0)
    found = Scene((item,), (light,), camera(SPHERE_EXTENT), settings)
    w, h = size
    step = SPHERE_EXTENT / h
    return found, (H[0] / step + w / 2, h / 2 - H[1] / step)


def assert_peak_at(image: np.ndarray, peak, tol: float = 1.0) -> None:
    """The brightest pixel of ``image`` (h, w) is a full highlight (s near 1) and the
    centroid of the pixels above half of it lies within ``tol`` pixels of ``peak``."""
    top = image.max()
    assert top > 0.85, f"no full highlight: the brightest pixel is {top:.3g}"
    rows, cols = np.nonzero(image > 0.5 * top)
    weights = image[rows, cols]
    at = (np.average(cols + 0.5, weights=weights), np.average(rows + 0.5, weights=weights))
    off = np.hypot(at[0] - peak[0], at[1] - peak[1])
    assert off < tol, f"the highlight's centre {at} is {off:.2f} pixels from {peak}"


# -- a spot light straight down at the plane (KHR_lights_punctual's cone) ---------------------
SPOT_HEIGHT = 1.5  # the spot light above the plane z = 0, pointing straight down
SPOT_INNER, SPOT_OUTER = 15.0, 35.0


def khr_factor(cd, inner=SPOT_INNER, outer=SPOT_OUTER):
    """KHR_lights_punctual: lightAngleScale = 1 / max(0.001, cos(inner) - cos(outer)),
    lightAngleOffset = -cos(outer) * lightAngleScale, (cd * scale + offset) clamped to
    [0, 1] and squared."""
    ci, co = math.cos(math.radians(inner)), math.cos(math.radians(outer))
    scale = 1.0 / max(0.001, ci - co)
    offset = -co * scale
    return np.clip(np.asarray(cd) * scale + offset, 0.0, 1.0) ** 2


def down_spot(**kw) -> Light:
    return Light(
        "spot",
        position=(0.0, 0.0, SPOT_HEIGHT),
        direction=(0.0, 0.0, -2.0),
        inner_angle=SPOT_INNER,
        outer_angle=SPOT_OUTER,
        **kw,
    )


def spot_plane(method: str, light: Light | None = None):
    """A plane z = 0 seen from straight above, a matte material and a spot light straight
    down: (scene, expected (h, w, 3) by hand, angle from the axis (h, w) in degrees,
    pixels well inside the triangle, ambient (3,))."""
    light = down_spot(intensity=0.9) if light is None else light
    mat = Material(color=(0.7, 0.6, 0.5), ambient=0.05, diffuse=0.9, specular=0.0)
    tri = plane_triangle()
    xy = pixel_xy()
    r = np.hypot(xy[..., 0], xy[..., 1])
    angle = np.degrees(np.arctan2(r, SPOT_HEIGHT))
    cd = SPOT_HEIGHT / np.hypot(r, SPOT_HEIGHT)  # the cosine from the axis; N.L too (N = +z)
    ambient = np.asarray(mat.color) * mat.ambient
    b = barycentrics(tri)
    d = cd
    if method == "walia-singh":  # B_d of the six keypoint cosines; the cone per pixel
        keys = np.concatenate([tri, 0.5 * (tri[[1, 2, 0]] + tri[[2, 0, 1]])])  # c3, c4, c5
        samples = SPOT_HEIGHT / np.linalg.norm(np.array(light.position) - keys, axis=1)
        d = np.clip(equation1(samples, b), 0.0, 1.0)
    Il = light.intensity * np.asarray(light.color)
    expected = ambient + Il * mat.diffuse * (d * khr_factor(cd))[..., None] * mat.color
    return scene(tri, [light], mat, method), expected, angle, inside(b), ambient
