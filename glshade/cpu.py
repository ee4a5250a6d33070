"""A float64 numpy evaluation of every method at pixel centres (no OpenGL).

It is the oracle the tests compare the GPU against: the same SPEC §3 formulas, written
once more directly in numpy, at the centres of the same pixels, for small meshes
(``samples = 0``, no face culling). Vectorized over pixels x triangles in chunks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glshade.geometry import controls, keypoints, normals
from glshade.scene import camera as camera_mod
from glshade.scene.model import REFERENCE, Light, Material, Scene

HALF_EPS = 1e-6  # the shader's HALF_EPS


@dataclass
class CpuImage:
    """Result of :func:`render`.

    color : (h, w, 4) float64; covered : (h, w) bool; ambiguous : (h, w) bool — pixel
    centres within ``edge_tol`` pixels of a triangle edge, where GPU and numpy coverage may
    legitimately differ; tri : (h, w) int64 triangle index (-1 background), into the
    concatenation of the scene's meshes; bary : (h, w, 3) float64 the barycentrics used.
    """

    color: np.ndarray
    covered: np.ndarray
    ambiguous: np.ndarray
    tri: np.ndarray
    bary: np.ndarray


def _to_light(light: Light, points: np.ndarray) -> np.ndarray:
    """Unit L at points (..., 3): constant for a directional light, 0 exactly at a point
    light's position."""
    if light.type == "directional":
        return np.broadcast_to(light.to_light, points.shape)
    L = np.asarray(light.position) - points
    ln = np.linalg.norm(L, axis=-1, keepdims=True)
    return np.where(ln > 0, L / np.where(ln > 0, ln, 1), 0.0)


def _lighting(N, p, lights, material: Material, view_eye, view_dir, finite):
    """I of SPEC §3 for normals N (..., 3) at points p (..., 3)."""
    Cm = np.asarray(material.color)
    Cs = np.asarray(material.specular_color)
    out = np.broadcast_to(Cm * material.ambient, N.shape).copy()
    if finite:
        V = view_eye - p
        V = V / np.maximum(np.linalg.norm(V, axis=-1, keepdims=True), 1e-300)
    else:
        V = np.broadcast_to(view_dir, N.shape)
    for light in lights:
        L = _to_light(light, p)
        d = np.clip(np.einsum("...k,...k->...", N, L), 0.0, 1.0)
        c = material.diffuse * d[..., None] * Cm
        if material.has_specular:
            h = L + V
            hl = np.linalg.norm(h, axis=-1, keepdims=True)
            H = h / np.where(hl > HALF_EPS, hl, 1.0)
            s = np.clip(np.einsum("...k,...k->...", N, H), 0.0, 1.0) ** material.shininess
            s = np.where((d > 0) & (hl[..., 0] > HALF_EPS), s, 0.0)
            c = c + material.specular * s[..., None] * Cs
        out = out + light.radiance * c
    return out


def rasterize(
    triangles: np.ndarray, frame, size, screen: bool, edge_tol: float = 1e-3, chunk: int = 64
):
    """Nearest triangle and barycentrics at every pixel centre.

    Parameters
    ----------
    triangles : (m, 3, 3) float64 world positions.

    Returns
    -------
    tri (h, w) int64, bary (h, w, 3) float64, ambiguous (h, w) bool
    """
    w, h = size
    win = camera_mod.project(frame, triangles, size)  # (m, 3, 3): x, y, clip w
    # window depth via clip z / w
    p = np.concatenate([triangles, np.ones(triangles.shape[:2] + (1,))], axis=-1)
    clip = p @ frame.view_projection.T
    with np.errstate(divide="ignore", invalid="ignore"):  # eye-plane corners: w = 0
        zndc = clip[..., 2] / clip[..., 3]
    ys, xs = np.mgrid[0:h, 0:w]
    px = (xs + 0.5).ravel()
    py = (ys + 0.5).ravel()
    best = np.full(px.shape, np.inf)
    tri = np.full(px.shape, -1, dtype=np.int64)
    bary = np.zeros(px.shape + (3,))
    amb = np.zeros(px.shape, dtype=bool)
    for start in range(0, len(triangles), chunk):  # bounded memory, not per triangle
        sl = slice(start, start + chunk)
        x, y, cw = win[sl, :, 0], win[sl, :, 1], win[sl, :, 2]
        x0, x1, x2 = x[:, 0, None], x[:, 1, None], x[:, 2, None]
        y0, y1, y2 = y[:, 0, None], y[:, 1, None], y[:, 2, None]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        ok = (np.abs(area[:, 0]) > 1e-12) & (cw > 0).all(axis=1)
        safe = np.where(np.abs(area) > 1e-12, area, 1.0)
        l0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) / safe
        l1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) / safe
        l2 = 1.0 - l0 - l1
        lam = np.stack([l0, l1, l2], axis=-1)  # (c, n, 3)
        # distance in pixels to each edge line = lambda * (2 area / edge length)
        edges = np.stack(
            [np.hypot(x2 - x1, y2 - y1), np.hypot(x0 - x2, y0 - y2), np.hypot(x1 - x0, y1 - y0)],
            axis=-1,
        )  # (c, 1, 3)
        dist = lam * np.abs(area)[..., None] / np.maximum(edges, 1e-300)
        inside = ok[:, None] & (lam >= 0).all(axis=-1)
        near_edge = (
            ok[:, None] & (dist > -edge_tol).all(axis=-1) & (np.abs(dist) < edge_tol).any(axis=-1)
        )
        z = np.einsum("cnk,ck->cn", lam, zndc[sl])
        z = np.where(inside, z, np.inf)
        k = np.argmin(z, axis=0)
        zk = z[k, np.arange(len(px))]
        closer = zk < best
        best = np.where(closer, zk, best)
        tri = np.where(closer, start + k, tri)
        lam_k = lam[k, np.arange(len(px))]
        if not screen:
            with np.errstate(divide="ignore", invalid="ignore"):  # only where not inside
                lw = lam_k / cw[k]
                lam_k = lw / lw.sum(axis=-1, keepdims=True)
        bary = np.where(closer[:, None], lam_k, bary)
        amb |= near_edge.any(axis=0)
    return tri.reshape(h, w), bary.reshape(h, w, 3), amb.reshape(h, w)


def render(scene: Scene, edge_tol: float = 1e-3, unnormalized_lee_jen: bool = False) -> CpuImage:
    """Evaluate ``scene.render.method`` in float64 at every pixel centre."""
    settings = scene.render
    size = settings.size
    frame = camera_mod.resolve(scene.camera, scene.bounds, size, scene.points)
    finite = not frame.camera.orthographic
    eye, vdir = frame.eye, -frame.forward
    lights = tuple(scene.lights)
    tris, colors_per = [], []
    for item in scene.meshes:
        tris.append(item.mesh.vertices[item.mesh.faces])
    all_tri = np.concatenate(tris)
    tri, bary, amb = rasterize(all_tri, frame, size, settings.barycentrics == "screen", edge_tol)
    h, w = size[1], size[0]
    color = np.zeros((h, w, 4))
    color[:] = settings.background
    first = 0
    for item, t in zip(scene.meshes, tris, strict=True):
        m = len(t)
        sel = (tri >= first) & (tri < first + m)
        idx = tri[sel] - first
        b = bary[sel]
        colors_per.append(
            _shade(item, t, idx, b, lights, eye, vdir, finite, settings, unnormalized_lee_jen)
        )
        color[sel, :3] = colors_per[-1]
        color[sel, 3] = 1.0
        first += m
    return CpuImage(color, tri >= 0, amb, tri, bary)


def _shade(item, t, idx, b, lights: tuple[Light, ...], eye, vdir, finite, settings, unnormalized):
    mat = item.material
    method = settings.method
    vn, fn = normals.corner_normals(item.mesh.vertices, item.mesh.faces, item.normals)
    P = np.einsum("nk,nkc->nc", b, t[idx])
    if method == "flat":
        return _lighting(fn[idx], t[idx].mean(axis=1), lights, mat, eye, vdir, finite)
    if method == "gouraud":
        corner_I = _lighting(vn, t, lights, mat, eye, vdir, finite)  # (m, 3, 3)
        return np.einsum("nk,nkc->nc", b, corner_I[idx])
    if method == "phong":
        N = np.einsum("nk,nkc->nc", b, vn[idx])
        N /= np.linalg.norm(N, axis=1, keepdims=True)
        return _lighting(N, P, lights, mat, eye, vdir, finite)
    if method == REFERENCE:
        return _lighting(exact_normal(item.mesh.analytic, P), P, lights, mat, eye, vdir, finite)
    kn = keypoints.keypoint_normals(t, vn, fn, item.midpoints)  # (m, 6, 3)
    if method == "lee-jen":
        C = controls.control_values(np.moveaxis(kn, 1, 2))  # (m, 3, 6)
        N = controls.evaluate_vectors(np.moveaxis(C, 1, 2)[idx], b)
        if not unnormalized:
            N /= np.linalg.norm(N, axis=1, keepdims=True)
        return _lighting(N, P, lights, mat, eye, vdir, finite)
    # walia-singh: six cosines per keypoint, Equation 1, clamp after interpolating
    kp = keypoints.keypoint_positions(t)
    Cm, Cs = np.asarray(mat.color), np.asarray(mat.specular_color)
    out = np.broadcast_to(Cm * mat.ambient, P.shape).copy()
    V = eye - kp if finite else np.broadcast_to(vdir, kp.shape)
    if finite:
        V = V / np.linalg.norm(V, axis=-1, keepdims=True)
    for light in lights:
        L = _to_light(light, kp)
        cd = controls.control_values(np.einsum("mkc,mkc->mk", kn, L))
        d = np.clip(controls.evaluate(cd[idx], b), 0.0, 1.0)
        dark = controls.bernstein_points(cd).max(axis=1) <= 0.0
        c = mat.diffuse * d[:, None] * Cm
        if mat.has_specular:
            hh = L + V
            hl = np.linalg.norm(hh, axis=-1, keepdims=True)
            H = np.where(hl > controls.HALF_EPS, hh / np.where(hl > 0, hl, 1), 0.0)
            cs = controls.control_values(np.einsum("mkc,mkc->mk", kn, H))
            s = np.clip(controls.evaluate(cs[idx], b), 0.0, 1.0) ** mat.shininess
            if settings.highlight_culling:
                peak = np.clip(controls.bernstein_points(cs).max(axis=1), 0.0, 1.0)
                scale = mat.specular * float(np.max(light.radiance * Cs))
                budget = controls.CULL_THRESHOLD / len(lights)  # as controls.cull_flags
                s = np.where((scale * peak**mat.shininess < budget)[idx], 0.0, s)
            c = c + mat.specular * np.where(d > 0, s, 0.0)[:, None] * Cs
        if settings.diffuse_culling:
            c = np.where(dark[idx][:, None], 0.0, c)
        out = out + light.radiance * c
    return out


def exact_normal(analytic: dict, p: np.ndarray) -> np.ndarray:
    """(n, 3) unit normals of an analytic builtin's exact surface at points p (n, 3)."""
    kind = analytic["kind"]
    if kind == "sphere":
        n = p - np.asarray(analytic["center"])
    elif kind == "torus":
        r = p - np.asarray(analytic["center"])
        axis = np.asarray(analytic["axis"], dtype=np.float64)
        axis = axis / np.linalg.norm(axis)
        plane = r - np.einsum("nk,k->n", r, axis)[:, None] * axis
        core = plane / np.linalg.norm(plane, axis=1, keepdims=True) * analytic["major"]
        n = r - core
    elif kind == "wave":
        a, k = analytic["amplitude"], analytic["frequency"]
        gx = a * k * np.cos(k * p[:, 0]) * np.sin(k * p[:, 1])
        gy = a * k * np.sin(k * p[:, 0]) * np.cos(k * p[:, 1])
        n = np.stack([-gx, -gy, np.ones_like(gx)], axis=1)
    else:
        raise ValueError(f"no exact normal for {kind!r}")
    return n / np.linalg.norm(n, axis=1, keepdims=True)
