"""``bishop-weimer``: Bishop & Weimer's fast Phong shading (SIGGRAPH 1986).

Phong's cosines with the linearly interpolated normal N(b) = Σ bi ni,

    f(b) = N(b).D / |N(b)|       (D = L for the diffuse term, H for the specular one),

are replaced per triangle by their second-order Taylor expansion about the centroid c,
evaluated per pixel:

    T(b) = f(c) + g.δ + δᵀ G δ,   δ = b - c.

With a = Nc.D, q = |Nc|², αi = ni.D, βi = Nc.ni and Mij = ni.nj (Nc = N(c)):

    f(c) = a / √q,   g = (α - a β / q) / √q,
    G = (3 a β βᵀ / (2 q²) - (α βᵀ + β αᵀ) / (2 q) - a M / (2 q)) / √q.

T is exact at the centroid and drifts from Phong toward the corners (third order in δ),
where walia-singh's interpolation of six exact samples is exact. The lights and the eye
are taken at the centroid (Bishop & Weimer's lights and viewer at infinity; a point light
or a perspective eye gives each triangle its centroid's L and H). As in the paper, x^n
is applied per pixel to the clamped expanded cosine: d = clamp(T_L, 0, 1),
s = (d > 0) clamp(T_H, 0, 1)^n, with ``d > 0`` read as walia-singh reads it (no highlight
on a triangle whose Bernstein points of T_L are all <= 0).

T is a quadratic in b, so its values at the six keypoints determine it exactly: the
per-triangle data are those six samples turned into Equation 1's control values, in
walia-singh's layout, and the GLSL is walia-singh's (with no culling flags).
"""

from __future__ import annotations

import numpy as np

from glshade.errors import SceneError
from glshade.geometry import controls, parallel
from glshade.geometry.controls import view_of
from glshade.methods.base import LightView, Method, SetupArgs, Shading

#: |Nc|² below this (the vertex normals all but cancel at the centroid, |Nc| < 1e-3, where
#: the expansion's 1/|Nc|⁵ terms explode): the face normal instead
CANCEL_EPS = 1e-6
#: barycentrics of the six keypoints: corners, then the midpoints of P1P2, P2P0, P0P1
KEYPOINTS = np.array(
    [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0.5, 0.5], [0.5, 0, 0.5], [0.5, 0.5, 0]], dtype=float
)
CENTROID = np.full(3, 1.0 / 3.0)


def taylor_terms(
    normals: np.ndarray, D: np.ndarray, face: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The second-order Taylor expansion of ``N(b).D / |N(b)|`` about the centroid.

    Parameters
    ----------
    normals : (m, 3, 3) float64
        Unit vertex normals at the corners.
    D : (m, 3) or (3,) float64
        The direction (unit L or H, or 0) per triangle.
    face : (m, 3) float64
        Unit face normals: where the vertex normals cancel at the centroid the expansion
        is the constant ``face.D``.

    Returns
    -------
    f0 : (m,) float64
        The cosine at the centroid.
    g : (m, 3) float64
        Its gradient with respect to the barycentrics.
    G : (m, 3, 3) float64
        Half its Hessian (T = f0 + g.δ + δᵀ G δ).
    """
    D = np.broadcast_to(D, face.shape)
    Nc = normals.mean(axis=1)  # (m, 3)
    q = np.einsum("mc,mc->m", Nc, Nc)
    ok = q > CANCEL_EPS
    qs = np.where(ok, q, 1.0)
    r = np.sqrt(qs)
    a = np.einsum("mc,mc->m", Nc, D)
    alpha = np.einsum("mkc,mc->mk", normals, D)
    beta = np.einsum("mkc,mc->mk", normals, Nc)
    M = np.einsum("mic,mjc->mij", normals, normals)
    f0 = np.where(ok, a / r, np.einsum("mc,mc->m", face, D))
    g = (alpha - (a / qs)[:, None] * beta) / r[:, None]
    ab = alpha[:, :, None] * beta[:, None, :]
    G = (
        (1.5 * a / qs**2)[:, None, None] * beta[:, :, None] * beta[:, None, :]
        - (ab + ab.transpose(0, 2, 1)) / (2.0 * qs)[:, None, None]
        - (a / (2.0 * qs))[:, None, None] * M
    ) / r[:, None, None]
    g = np.where(ok[:, None], g, 0.0)
    G = np.where(ok[:, None, None], G, 0.0)
    return f0, g, G


def taylor_at(
    terms: tuple[np.ndarray, np.ndarray, np.ndarray], b: np.ndarray, idx: np.ndarray | None = None
) -> np.ndarray:
    """T at barycentrics ``b`` (n, 3) of triangles ``idx`` (n,) (all, with b (k, 3) the
    same for each: then (m, k))."""
    f0, g, G = terms
    d = b - CENTROID
    if idx is not None:
        return f0[idx] + np.einsum("nk,nk->n", g[idx], d) + np.einsum("nj,njk,nk->n", d, G[idx], d)
    return f0[:, None] + g @ d.T + np.einsum("sj,mjk,sk->ms", d, G, d)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of component-major (3, k) rows (or a constant (3,))."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def corner_dots(nt: np.ndarray) -> np.ndarray:
    """(3, 3, k) float64 the dot products ni.nj of the corner normals ``nt`` (3 corners,
    3 components, k triangles): what the expansion needs of the normals whatever the
    light, computed once a block."""
    M = np.empty((3, 3, nt.shape[2]))
    for i in range(3):  # corners, never triangles
        for j in range(i, 3):
            M[i, j] = M[j, i] = _dot(nt[i], nt[j])
    return M


def keypoint_samples(
    nt: np.ndarray, M: np.ndarray, D: np.ndarray, face: np.ndarray, out: np.ndarray
) -> np.ndarray:
    """T (the expansion of :func:`taylor_terms`) at the six keypoints, on rows: the
    setup's form, every operation over the k triangles of a block at once.

    Parameters
    ----------
    nt : (3, 3, k) float64
        Corner normals, [corner, component, triangle].
    M : (3, 3, k) float64
        Their dot products (:func:`corner_dots`).
    D : (3,) or (3, k) float64
        The direction (L or H), constant or per triangle, component-major.
    face : (3, k) float64
        Face normals (the fallback where the normals cancel).
    out : (6, k) float64
        Where the six samples go (keypoint-major).

    With δ a keypoint's offset from the centroid: α·δ = α_k - a and β·δ = β_k - q at
    corner k, ((α_i + α_j) / 2 - a) and ((β_i + β_j) / 2 - q) at the midpoint of edge
    (i, j) (Σ αi / 3 = a, Σ βi / 3 = q), δᵀMδ likewise from M; then with u = β·δ / q,
    T = (a (1 - u + 3 u² / 2) + α·δ (1 - u) - a δᵀMδ / (2 q)) / √q.
    """
    alpha = [_dot(nt[i], D) for i in range(3)]
    beta = M.sum(axis=1) / 3.0  # Nc.ni = Σj ni.nj / 3
    q = (beta[0] + beta[1] + beta[2]) / 3.0  # |Nc|²
    a = (alpha[0] + alpha[1] + alpha[2]) / 3.0
    ok = q > CANCEL_EPS
    inv_q = 1.0 / np.where(ok, q, 1.0)
    inv_r = np.sqrt(inv_q)
    cancel = not ok.all()
    fallback = _dot(face, D) if cancel else None
    for k in range(6):  # six keypoints, never triangles
        if k < 3:  # corner k: δ = e_k - c
            ad, bd = alpha[k] - a, beta[k] - q
            md = M[k, k] - 2.0 * beta[k] + q
        else:  # the midpoint of edge (i, j): δ = (e_i + e_j) / 2 - c
            i, j = ((1, 2), (2, 0), (0, 1))[k - 3]
            ad = 0.5 * (alpha[i] + alpha[j]) - a
            bd = 0.5 * (beta[i] + beta[j]) - q
            md = 0.25 * (M[i, i] + 2.0 * M[i, j] + M[j, j]) - (beta[i] + beta[j]) + q
        u = bd * inv_q
        t = a * (1.0 - u + 1.5 * u * u) + ad * (1.0 - u) - 0.5 * a * md * inv_q
        np.multiply(t, inv_r, out=out[k])
        if fallback is not None:  # some normals cancel: their face's sample instead
            np.copyto(out[k], fallback, where=~ok)
    return out


def _unit_rows(v: np.ndarray, eps: np.ndarray | float) -> np.ndarray:
    """Unit columns of component-major ``v`` (3, k) (or a (3,) constant); 0 where the
    length is not above ``eps``."""
    length = np.sqrt(_dot(v, v))
    ok = length > eps
    return np.where(ok, v / np.where(ok, length, 1.0), 0.0)


def _towards_rows(origin: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Unit ``origin - points`` on rows (3, k), 0 where a point is within POINT_EPS of the
    origin relative to the scene's scale (as :func:`glshade.geometry.controls.to_light`)."""
    v = origin[:, None] - points
    length = np.sqrt(_dot(v, v))
    scale = max(float(np.abs(origin).max()), float(length.max(initial=0.0)))
    return _unit_rows(v, controls.POINT_EPS * scale)


def directions(
    light: LightView,
    centroids: np.ndarray,
    view: controls.View,
    offset: np.ndarray,
    scale: float,
    specular: bool,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Unit L and (with ``specular``) H of ``light`` at the triangles' centroids, given
    component-major (3, k), in the frame ``(p - offset) / scale``: each (3,) where it is
    the same for every triangle (a directional light, an orthographic eye), else (3, k);
    H is 0 where L + V ~ 0."""
    if light.type == "directional":
        L = np.asarray(light.to_light, dtype=np.float64)
    else:
        pos = (np.asarray(light.position, dtype=np.float64) - offset) / scale
        L = _towards_rows(pos, centroids)
    if not specular:
        return L, None
    V = _towards_rows(view.eye, centroids) if view.finite else view.direction
    return L, _unit_rows(L + V if np.ndim(L) == np.ndim(V) else (L.T + V.T).T, controls.HALF_EPS)


class BishopWeimer(Method):
    name = "bishop-weimer"
    description = "fast Phong: Taylor expansion of Phong's cosines about each centroid"
    glsl = "walia_singh.glsl"  # six control values per term and light: walia-singh's
    define = "METHOD_BISHOP_WEIMER"
    position = "never"
    lighting = False  # L and H are in the per-triangle values
    relights = True
    eye_dependent = True

    def defines(self, variant) -> dict[str, object]:
        return {"WALIA_STRIDE": 12 if variant.specular else 6}

    def depends_on_eye(self, variant) -> bool:
        return variant.specular  # only H follows the eye

    def tri_floats(self, n_lights: int, specular: bool) -> int:
        return n_lights * (12 if specular else 6)

    def setup(self, args: SetupArgs) -> Shading:
        geom, tri, lights = args.geom, args.tri, args.lights
        if any(light.type == "spot" for light in lights):
            raise SceneError(
                "method bishop-weimer takes directional and point lights, not spot lights "
                "(its Taylor terms have no cone yet); use walia-singh, phong or lee-jen"
            )
        specular = args.variant.specular
        view = view_of(args.frame, args.offset, args.scale)
        stride = 12 if specular else 6
        normals, face = geom.normals, geom.face

        def block(sl: slice) -> None:
            nt = np.ascontiguousarray(normals[sl].transpose(1, 2, 0))  # corner, comp, tri
            ft = np.ascontiguousarray(face[sl].T)
            M = corner_dots(nt)
            centroids = geom.corners.block(sl).mean(axis=1)  # (3, k) component-major
            rows = np.empty((6, sl.stop - sl.start))
            for i, light in enumerate(lights):  # lights, never triangles
                assert tri is not None, "bishop-weimer writes 6 or 12 floats a light"
                L, H = directions(light, centroids, view, args.offset, args.scale, specular)
                for t, D in enumerate((L,) if H is None else (L, H)):  # H with specular
                    keypoint_samples(nt, M, D, ft, rows)
                    lo = stride * i + 6 * t
                    tri[sl, lo : lo + 6] = controls.equation_1_rows(rows).T

        parallel.for_blocks(geom.count, block, done=args.on_block)
        return Shading(tri, None)

    def evaluate(self, px) -> np.ndarray:
        """T per pixel from the Taylor terms (not through the keypoint samples), clamped,
        lit as walia-singh lights its interpolated cosines."""
        mat, idx = px.material, px.idx
        Cm = px.material_color if px.surface_color else np.asarray(mat.color)
        Cs = np.asarray(mat.specular_color)
        n, f = px.vertex_normals, px.face_normals
        centroids = px.triangles.mean(axis=1)
        out = np.broadcast_to(Cm * mat.ambient, px.positions.shape).copy()
        V = px.eye - centroids if px.finite else np.broadcast_to(px.view_dir, centroids.shape)
        if px.finite:
            V = V / np.linalg.norm(V, axis=-1, keepdims=True)
        shadow = px.visibility  # (n, lights) or None: each light's visibility at the pixel
        for j, light in enumerate(px.lights):
            L = px.to_light(light, centroids)
            terms = taylor_terms(n, L, f)
            d = np.clip(taylor_at(terms, px.b, idx), 0.0, 1.0)
            # walia-singh's gate: no highlight on a triangle whose Bernstein points of T_L
            # (from its six keypoint values) are all <= 0, whatever rounding leaves of d
            points = controls.bernstein_points(controls.control_values(taylor_at(terms, KEYPOINTS)))
            dark = points.max(axis=1) <= 0.0
            c = mat.diffuse * d[:, None] * Cm
            if mat.has_specular:
                hh = L + V
                hl = np.linalg.norm(hh, axis=-1, keepdims=True)
                H = np.where(hl > controls.HALF_EPS, hh / np.where(hl > 0, hl, 1), 0.0)
                s = np.clip(taylor_at(taylor_terms(n, H, f), px.b, idx), 0.0, 1.0)
                lit = (d > 0) & ~dark[idx]
                c = c + mat.specular * np.where(lit, s**mat.shininess, 0.0)[:, None] * Cs
            if shadow is not None:
                c = c * shadow[:, j, None]
            out = out + light.radiance * c
        return out


METHOD = BishopWeimer()
