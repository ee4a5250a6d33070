"""The six keypoint normals of each triangle (SPEC §1): normals -> keypoints.

Vertices n0, n1, n2 and edge midpoints n3 (edge P1P2), n4 (P2P0), n5 (P0P1), the midpoint
normal chosen by the paper's arch/serpentine test. The quadratic (serpentine) rule is our
own construction — the normal at t = 1/2 of the cubic Hermite edge curve whose end tangents
are the edge projected into each end's tangent plane — because Lee and Jen's own formula is
not in the seed paper. All float64: the setup's :func:`midpoint_rows` works on
component-major rows (3, 3, k), and the (..., 3) functions are its plain-array faces.
"""

from __future__ import annotations

import numpy as np

from glshade.errors import SceneError
from glshade.geometry.normals import dot_rows

#: |x| < ZERO_EPS * |E| counts as 0 in the arch test (SPEC §1).
ZERO_EPS = 1e-9
#: Below this length a sum of unit normals or a projected normal has cancelled out.
CANCEL_EPS = 1e-9
#: Edge index pairs (i, j) of the midpoints n3, n4, n5.
EDGES = np.array([[1, 2], [2, 0], [0, 1]])


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...k,...k->...", a, b)


def _normalize(v: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    length = np.sqrt(_dot(v, v))
    ok = length > eps
    inv = np.divide(1.0, length, out=np.zeros_like(length), where=ok)
    return v * inv[..., None], ok


def arch_test(ni: np.ndarray, nj: np.ndarray, edge: np.ndarray) -> np.ndarray:
    """The paper's arch test for edges from Pi to Pj.

    Parameters
    ----------
    ni, nj : (..., 3) float64
        Unit normals at the two ends.
    edge : (..., 3) float64
        ``E = Pj - Pi``.

    Returns
    -------
    (...,) bool
        True for arch-type edges (linear midpoint rule), False for serpentine. The answer
        is the same for the edge taken from either end.
    """
    tol = ZERO_EPS * np.sqrt(_dot(edge, edge))
    a = _dot(ni, edge)
    b = -_dot(nj, edge)
    a = np.where(np.abs(a) < tol, 0.0, a)
    b = np.where(np.abs(b) < tol, 0.0, b)
    return ((a >= 0) & (b >= 0)) | ((a <= 0) & (b <= 0))


def linear_midpoint(ni: np.ndarray, nj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``normalize(ni + nj)`` and where it is defined; (..., 3), (...,)."""
    return _normalize(ni + nj, CANCEL_EPS)


def hermite_midpoint(
    ni: np.ndarray, nj: np.ndarray, edge: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Normal at t = 1/2 of the Hermite edge curve (SPEC §1 serpentine rule).

    ``Ti = E - (E.ni) ni``, ``Tj = E - (E.nj) nj``, ``D = 1.5 E - 0.25 (Ti + Tj)``,
    ``s = ni + nj``, ``m = normalize(s - (s.D^) D^)``.

    Returns
    -------
    m : (..., 3) float64
    ok : (...,) bool
        False where E = 0, |s| ~ 0, |D| ~ 0 or the projection cancels; callers fall back.
    """
    ti = edge - _dot(edge, ni)[..., None] * ni
    tj = edge - _dot(edge, nj)[..., None] * nj
    d = 1.5 * edge - 0.25 * (ti + tj)
    elen = np.sqrt(_dot(edge, edge))
    d_hat, d_ok = _normalize(d, 0.0)
    d_ok &= np.sqrt(_dot(d, d)) > CANCEL_EPS * elen
    s = ni + nj
    s_ok = np.sqrt(_dot(s, s)) > CANCEL_EPS
    m, m_ok = _normalize(s - _dot(s, d_hat)[..., None] * d_hat, CANCEL_EPS)
    return m, m_ok & d_ok & s_ok & (elen > 0)


def midpoint_normals(
    triangles: np.ndarray,
    normals: np.ndarray,
    face: np.ndarray,
    mode: str = "adaptive",
) -> tuple[np.ndarray, np.ndarray]:
    """Edge-midpoint normals n3, n4, n5.

    Parameters
    ----------
    triangles : (m, 3, 3) float64
    normals : (m, 3, 3) float64
        Unit corner normals.
    face : (m, 3) float64
        Unit face normals, the last fallback.
    mode : {"adaptive", "linear", "quadratic"}

    Returns
    -------
    mid : (m, 3, 3) float64
        Unit normals at the midpoints of edges (P1, P2), (P2, P0), (P0, P1).
    serpentine : (m, 3) bool
        Which edges the quadratic rule was asked for (all False for ``linear``).

    The work is done component-major by :func:`midpoint_rows`; this is its (m, 3, 3) face.
    """
    check_mode(mode)
    m = len(triangles)
    out = np.empty((3, 3, m))
    serp = midpoint_rows(
        np.ascontiguousarray(np.transpose(triangles, (2, 1, 0))),
        np.ascontiguousarray(np.transpose(normals, (2, 1, 0))),
        np.ascontiguousarray(np.transpose(face)),
        mode,
        out,
    )
    return out.transpose(2, 1, 0), serp.T


def check_mode(mode: str) -> None:
    """Raise SceneError unless ``mode`` is a midpoint rule of SPEC §1."""
    if mode not in ("adaptive", "linear", "quadratic"):
        raise SceneError(
            f"midpoints = {mode!r} is not allowed; use one of: adaptive, linear, quadratic"
        )


def arch_rows(ni: np.ndarray, nj: np.ndarray, edge: np.ndarray) -> np.ndarray:
    """:func:`arch_test` on component-major rows (3, k) -> (k,) bool."""
    return ~_serpentine_rows(ni, nj, edge)


def _serpentine_rows(ni: np.ndarray, nj: np.ndarray, edge: np.ndarray) -> np.ndarray:
    """Not :func:`arch_test`, without its where()s: serpentine means both ``ni.E`` and
    ``nj.E`` at least ``tol`` on the same side of 0 (the thresholded ``a = ni.E`` and
    ``b = -nj.E`` then have opposite signs)."""
    tol = np.sqrt(dot_rows(edge, edge))
    tol *= ZERO_EPS
    np.maximum(tol, np.finfo(float).smallest_subnormal, out=tol)  # |x| >= tol implies x != 0
    a = dot_rows(ni, edge)
    c = dot_rows(nj, edge)
    lo = np.minimum(a, c)
    np.maximum(a, c, out=a)
    serp = lo >= tol
    np.negative(tol, out=tol)
    serp |= a <= tol
    return serp


def _serpentine_into(
    ni: np.ndarray, nj: np.ndarray, edge: np.ndarray, out: np.ndarray
) -> np.ndarray:
    """:func:`_serpentine_rows` into ``out`` (k,) bool, and the indices where it is True.

    Tested in full only where ``(ni.E) (nj.E) >= 0``: a serpentine edge has both on the
    same side of 0 (or a product that underflows to 0), so every other edge is an arch
    without its tolerance formed (on a smooth mesh, most edges)."""
    a = dot_rows(ni, edge)
    c = dot_rows(nj, edge)
    np.multiply(a, c, out=c)
    maybe = np.flatnonzero(c >= 0.0)
    out[...] = False
    if not len(maybe):
        return maybe
    got = _serpentine_rows(ni[:, maybe], nj[:, maybe], edge[:, maybe])
    out[maybe] = got
    return maybe[got]


def midpoint_rows(
    corners: np.ndarray,
    normals: np.ndarray,
    face: np.ndarray,
    mode: str,
    out: np.ndarray,
) -> np.ndarray:
    """Edge-midpoint normals of k triangles, component-major: every operation runs over k
    contiguous values (numpy is several times slower over the inner length-3 loops of
    (k, 3, 3) arrays).

    Parameters
    ----------
    corners, normals : (3, 3, k) float64
        ``[component, corner, triangle]`` positions and unit corner normals.
    face : (3, k) float64
        Unit face normals, the last fallback.
    mode : {"adaptive", "linear", "quadratic"}
    out : (3, 3, k) float64
        Receives ``[component, edge, triangle]`` for edges (P1, P2), (P2, P0), (P0, P1).

    Returns
    -------
    (3, k) bool
        Which edges the quadratic rule was asked for.
    """
    check_mode(mode)
    k = corners.shape[2]
    serp = np.zeros((3, k), dtype=bool)
    for e, (i, j) in enumerate(EDGES):  # three edges, not triangles
        ni, nj = normals[:, i], normals[:, j]
        mid = out[:, e]
        np.add(ni, nj, out=mid)
        length = np.sqrt(dot_rows(mid, mid))
        if float(length.min()) > CANCEL_EPS:  # nothing cancelled: one reduction, no mask
            mid *= np.divide(1.0, length, out=length)
        else:
            ok = length > CANCEL_EPS
            mid *= np.divide(1.0, length, out=np.zeros_like(length), where=ok)
            mid[:, ~ok] = face[:, ~ok]
        if mode == "linear":
            continue
        edge = corners[:, j] - corners[:, i]
        if mode == "quadratic":
            serp[e] = True
            idx = np.arange(k)
        else:
            idx = _serpentine_into(ni, nj, edge, serp[e])
        if len(idx):  # only the serpentine edges (few on most meshes) need the Hermite rule
            quad, quad_ok = hermite_midpoint(ni[:, idx].T, nj[:, idx].T, edge[:, idx].T)
            mid[:, idx] = np.where(quad_ok, quad.T, mid[:, idx])
    return serp


def keypoint_normals(
    triangles: np.ndarray, normals: np.ndarray, face: np.ndarray, mode: str = "adaptive"
) -> np.ndarray:
    """(m, 6, 3) float64 unit normals n0..n5 at the six keypoints."""
    mid, _ = midpoint_normals(triangles, normals, face, mode)
    return np.concatenate([normals, mid], axis=1)


def keypoint_positions(triangles: np.ndarray) -> np.ndarray:
    """(m, 6, 3) float64 P0, P1, P2 and the midpoints of (P1,P2), (P2,P0), (P0,P1)."""
    mid = 0.5 * (np.roll(triangles, -1, axis=1) + np.roll(triangles, 1, axis=1))
    return np.concatenate([triangles, mid], axis=1)
