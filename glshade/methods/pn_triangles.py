"""``pn-triangles``: the quadratic normal field of Vlachos et al.'s curved PN triangles.

Vlachos, Peters, Boyd & Mitchell (2001) give each triangle, besides its cubic geometry
patch, a quadratic normal patch from the three vertex normals N0, N1, N2 and three edge
normals: for the edge from Pi to Pj with E = Pj - Pi,

    v_ij = 2 E.(Ni + Nj) / E.E,    n_ij = normalize(Ni + Nj - v_ij E)

(the reflection of Ni + Nj across the plane perpendicular to E, so an inflection along
the edge tilts the edge normal the other way), and

    n(b) = N0 b0² + N1 b1² + N2 b2² + n_12 b1 b2 + n_20 b2 b0 + n_01 b0 b1,

renormalized per pixel. Only the normal field is used: the geometry stays the flat
triangle. That is Equation 1's form with the six coefficients given directly, so the
per-triangle data and the GLSL are ``lee-jen``'s (six control vectors, the quadratic,
normalize): only the coefficients differ.
"""

from __future__ import annotations

import numpy as np

from glshade.geometry import parallel
from glshade.methods.base import SetupArgs, Shading
from glshade.methods.lee_jen import LeeJen

#: the edges (i, j) of the edge normals, in Equation 1's order: C011, C101, C110
EDGES = ((1, 2), (2, 0), (0, 1))
#: |Ni + Nj| below this: opposite vertex normals, the edge normal is the face normal
OPPOSITE_EPS = 1e-9


def edge_normals(triangles: np.ndarray, normals: np.ndarray, face: np.ndarray) -> np.ndarray:
    """The three PN-triangle edge normals of each triangle.

    Parameters
    ----------
    triangles : (m, 3, 3) float64
        Corner positions.
    normals : (m, 3, 3) float64
        Unit vertex normals at the corners.
    face : (m, 3) float64
        Unit face normals (the fallback).

    Returns
    -------
    (m, 3, 3) float64
        n_12, n_20, n_01: unit ``normalize(Ni + Nj - v_ij E)``; where E = 0 (a collapsed
        edge) v_ij is 0, and where Ni + Nj ~ 0 the face normal. Never NaN.
    """
    i = np.array([e[0] for e in EDGES])
    j = np.array([e[1] for e in EDGES])
    E = triangles[:, j] - triangles[:, i]  # (m, 3 edges, 3)
    s = normals[:, i] + normals[:, j]
    ee = np.einsum("mek,mek->me", E, E)
    v = np.where(ee > 0, 2.0 * np.einsum("mek,mek->me", E, s) / np.where(ee > 0, ee, 1.0), 0.0)
    h = s - v[..., None] * E
    length = np.linalg.norm(h, axis=-1, keepdims=True)
    ok = length > OPPOSITE_EPS
    return np.where(ok, h / np.where(ok, length, 1.0), face[:, None, :])


def normal_controls(triangles: np.ndarray, normals: np.ndarray, face: np.ndarray) -> np.ndarray:
    """(m, 6, 3) float64 the six coefficients N0, N1, N2, n_12, n_20, n_01 of the normal
    field (Equation 1's C200, C020, C002, C011, C101, C110)."""
    return np.concatenate([normals, edge_normals(triangles, normals, face)], axis=1)


def edge_normal_rows(P: np.ndarray, N: np.ndarray, face: np.ndarray) -> np.ndarray:
    """:func:`edge_normals` on component-major rows (the setup's form, every operation
    over a block's k triangles at once).

    Parameters
    ----------
    P, N : (3, 3, k) float64
        Corner positions and unit corner normals, [component, corner, triangle].
    face : (3, k) float64
        Unit face normals.

    Returns
    -------
    (3, 3, k) float64
        [edge, component, triangle]: n_12, n_20, n_01.
    """
    out = np.empty((3, 3, P.shape[2]))
    for e, (i, j) in enumerate(EDGES):  # three edges, never triangles
        E = P[:, j] - P[:, i]
        s = N[:, i] + N[:, j]
        ee = E[0] * E[0] + E[1] * E[1] + E[2] * E[2]
        es = E[0] * s[0] + E[1] * s[1] + E[2] * s[2]
        v = 2.0 * es / np.where(ee > 0, ee, 1.0) * (ee > 0)
        h = s - v * E
        length = np.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2])
        ok = length > OPPOSITE_EPS
        out[e] = np.where(ok, h / np.where(ok, length, 1.0), face)
    return out


class PNTriangles(LeeJen):
    name = "pn-triangles"
    description = "PN triangles' quadratic normal field (Vlachos et al.), lit per pixel"
    glsl = "lee_jen.glsl"  # six control vectors, the quadratic, normalize: lee-jen's
    define = "METHOD_PN_TRIANGLES"
    keypoints = False  # vertex normals and positions only

    def defines(self, variant) -> dict[str, object]:
        return {}  # lee-jen's unnormalized test switch is lee-jen's own

    def setup(self, args: SetupArgs) -> Shading:
        geom, tri = args.geom, args.tri
        assert tri is not None, "pn-triangles writes 18 floats a triangle"
        normals, face = geom.normals, geom.face

        def block(sl: slice) -> None:
            n = normals[sl]
            tri[sl, :9] = n.reshape(-1, 9)  # N0, N1, N2
            rows = edge_normal_rows(geom.corners.block(sl), n.transpose(2, 1, 0), face[sl].T)
            for e in range(3):  # edges and components, never triangles
                for c in range(3):
                    tri[sl, 9 + 3 * e + c] = rows[e, c]

        parallel.for_blocks(geom.count, block)
        return Shading(tri, None)

    def evaluate(self, px) -> np.ndarray:
        C = normal_controls(px.triangles, px.vertex_normals, px.face_normals)[px.idx]
        b0, b1, b2 = px.b.T
        weights = np.stack([b0 * b0, b1 * b1, b2 * b2, b1 * b2, b2 * b0, b0 * b1], axis=1)
        N = np.einsum("nk,nkc->nc", weights, C)
        length = np.linalg.norm(N, axis=1, keepdims=True)
        N = np.where(length > 0, N / np.where(length > 0, length, 1.0), 0.0)
        return px.lighting(N, px.positions)


METHOD = PNTriangles()
