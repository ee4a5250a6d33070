"""Ray casting against triangles in float64 numpy: the oracle's shadows.

Möller–Trumbore, vectorized over rays × triangles in chunks of bounded memory (no Python
loop over rays or triangles, only over chunks), in the style of :func:`glshade.cpu.rasterize`.
It is written here rather than taken from ``trimesh.ray``: trimesh's fast backend needs
Embree (not installable everywhere) and its fallback needs ``rtree`` and answers the
nearest hit per ray with its own tolerances; an oracle needs only "is anything between
p and the light", exactly, with one documented tolerance, and the scenes it checks are
small.
"""

from __future__ import annotations

import numpy as np

#: Rays × triangles evaluated at once (about 100 MB of float64 temporaries).
CHUNK = 1 << 19


def occluded(
    origins: np.ndarray,
    directions: np.ndarray,
    t_max: np.ndarray,
    triangles: np.ndarray,
    t_min: float,
) -> np.ndarray:
    """Whether each ray hits a triangle at a distance in ``(t_min, t_max)``.

    Parameters
    ----------
    origins, directions : (n, 3) float64
        Ray origins and unit directions.
    t_max : (n,) float64
        Where each ray stops (``inf`` for a directional light).
    triangles : (m, 3, 3) float64
        Corner positions.
    t_min : float
        Hits nearer than this are the ray's own surface, not an occluder.

    Returns
    -------
    (n,) bool
    """
    origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    t_max = np.broadcast_to(np.asarray(t_max, dtype=np.float64), origins.shape[:1])
    tri = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    out = np.zeros(len(origins), dtype=bool)
    if not len(tri) or not len(origins):
        return out
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    scale = np.linalg.norm(np.cross(e1, e2), axis=1)  # twice each area: det's own scale
    tc = max(1, min(len(tri), CHUNK // 64))
    rc = max(1, CHUNK // tc)
    for a in range(0, len(origins), rc):
        todo = np.arange(a, min(a + rc, len(origins)))
        for b in range(0, len(tri), tc):
            todo = todo[~out[todo]]  # rays already blocked are done
            if not len(todo):
                break
            sl = slice(b, b + tc)
            D = directions[todo, None, :]
            pvec = np.cross(D, e2[None, sl])
            det = np.einsum("tk,rtk->rt", e1[sl], pvec)
            ok = np.abs(det) > 1e-12 * scale[None, sl]
            inv = 1.0 / np.where(ok, det, 1.0)
            tvec = origins[todo, None, :] - v0[None, sl]
            u = np.einsum("rtk,rtk->rt", tvec, pvec) * inv
            qvec = np.cross(tvec, e1[None, sl])
            v = np.einsum("rk,rtk->rt", directions[todo], qvec) * inv
            t = np.einsum("tk,rtk->rt", e2[sl], qvec) * inv
            hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > t_min)
            hit &= t < t_max[todo, None]
            out[todo] |= hit.any(axis=1)
    return out


def visibility(light, points: np.ndarray, triangles: np.ndarray, t_min: float) -> np.ndarray:
    """(...) float64: 1 where ``light`` (a :class:`~glshade.scene.model.Light`) reaches
    points (..., 3) float64 past ``triangles`` (m, 3, 3), else 0."""
    p = np.asarray(points, dtype=np.float64)
    flat = p.reshape(-1, 3)
    if light.type == "directional":
        dirs = np.broadcast_to(light.to_light, flat.shape)
        t_max = np.full(len(flat), np.inf)
    else:
        d = np.asarray(light.position, dtype=np.float64) - flat
        t_max = np.linalg.norm(d, axis=1)
        dirs = d / np.where(t_max > 0, t_max, 1.0)[:, None]
        t_max = t_max - t_min
    hit = occluded(flat, dirs, t_max, triangles, t_min)
    return np.where(hit, 0.0, 1.0).reshape(p.shape[:-1])
