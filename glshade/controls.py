"""Bi-quadratic control values per triangle and light (SPEC §2-§3): keypoints -> controls.

Sample order everywhere: corners c0, c1, c2, then mid-edge c3 (P1P2), c4 (P2P0), c5 (P0P1).
Control order: C200, C020, C002, C011, C101, C110 — the paper's Equation 1

    B(b) = C200 b0^2 + C020 b1^2 + C002 b2^2 + C011 b1 b2 + C101 b2 b0 + C110 b0 b1

whose Bernstein control points are the corner values and half the edge coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene import Light, Material

#: |L + V| below this means H is undefined and the specular sample is 0 (SPEC §3).
HALF_EPS = 1e-12
#: A point light closer than this to a keypoint gives L = 0 there (no light), never NaN.
POINT_EPS = 1e-12
#: Highlight culling: the specular terms skipped on a triangle may move an 8-bit pixel by
#: less than this in total (SPEC §3), so with n lights each light gets CULL_THRESHOLD / n
#: (a per-light budget alone let two equal lights move a pixel by 0.7/255).
CULL_THRESHOLD = 0.5 / 255.0


def control_values(samples: np.ndarray, axis: int = -1) -> np.ndarray:
    """Control values of Equation 1 from six samples.

    Parameters
    ----------
    samples : (..., 6, ...) float
        c0, c1, c2 (corners), c3, c4, c5 (midpoints of P1P2, P2P0, P0P1) along ``axis``
        (the last by default; ``axis=1`` of an (m, 6, 3) stack of keypoint normals gives
        the control *vectors* without a transpose).

    Returns
    -------
    same shape as ``samples``
        C200, C020, C002, C011, C101, C110 along ``axis``; ``C011 = 4 c3 - C020 - C002``
        and so on.
    """
    c = np.asarray(samples)
    out = np.empty(c.shape, dtype=np.result_type(c.dtype, 4.0))
    lead = (slice(None),) * (axis % c.ndim)

    def at(a: np.ndarray, k: int, n: int = 1) -> np.ndarray:  # a view, also for 1-D input
        return a[(*lead, slice(k, k + n))]

    at(out, 0, 3)[...] = at(c, 0, 3)
    # edges (1,2), (2,0), (0,1): 4 c_mid minus the two corners at its ends
    for e, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        np.subtract(4.0 * at(c, 3 + e), at(c, i) + at(c, j), out=at(out, 3 + e))
    return out


def basis(b: np.ndarray) -> np.ndarray:
    """(..., 6) monomials b0^2, b1^2, b2^2, b1 b2, b2 b0, b0 b1 of barycentrics (..., 3)."""
    b = np.asarray(b)
    return np.concatenate([b * b, b[..., [1, 2, 0]] * b[..., [2, 0, 1]]], axis=-1)


def evaluate(controls: np.ndarray, b: np.ndarray) -> np.ndarray:
    """B(b) of Equation 1: controls (..., 6) with barycentrics (..., 3) -> (...)."""
    return np.einsum("...k,...k->...", controls, basis(b))


def evaluate_vectors(controls: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Equation 1 on vector samples: controls (..., 6, 3), barycentrics (..., 3) -> (..., 3)."""
    return np.einsum("...kc,...k->...c", controls, basis(b))


def bernstein_points(controls: np.ndarray) -> np.ndarray:
    """(..., 6) Bernstein control points: the corners and half the edge coefficients.

    min <= B <= max of these over the whole triangle (convex hull property).
    """
    c = np.asarray(controls)
    return np.concatenate([c[..., :3], 0.5 * c[..., 3:]], axis=-1)


def _bernstein_max(controls: np.ndarray) -> np.ndarray:
    """``bernstein_points(controls).max(axis=-1)`` without building the points (exact: the
    halving commutes with the maximum)."""
    corners = np.maximum(np.maximum(controls[..., 0], controls[..., 1]), controls[..., 2])
    edges = np.maximum(np.maximum(controls[..., 3], controls[..., 4]), controls[..., 5])
    return np.maximum(corners, 0.5 * edges)


@dataclass(frozen=True)
class View:
    """Where the eye is, in the (recentred) world frame the setup works in.

    ``direction`` is the unit vector towards the eye for an orthographic camera; ``eye`` the
    eye position for a perspective one (then V = normalize(eye - p)).
    """

    eye: np.ndarray
    direction: np.ndarray
    finite: bool


def _normalize(v: np.ndarray, eps: float) -> np.ndarray:
    length = np.sqrt(np.einsum("...k,...k->...", v, v))
    ok = length > eps
    return np.where(ok[..., None], v / np.where(ok, length, 1.0)[..., None], 0.0)


def to_light(light: Light, points: np.ndarray | None, offset: np.ndarray) -> np.ndarray:
    """Unit L (towards the light) for a light, at points (..., 3) or as a constant (3,).

    ``offset`` is subtracted from a point light's position (the setup's recentring).
    """
    if light.type == "directional":
        return light.to_light
    pos = np.asarray(light.position, dtype=np.float64) - offset
    return _normalize(pos - points, POINT_EPS * max(1.0, float(np.abs(pos).max())))


def to_eye(view: View, points: np.ndarray) -> np.ndarray:
    """Unit V at points (..., 3), or the constant (3,) of an orthographic view."""
    if not view.finite:
        return view.direction
    return _normalize(view.eye - points, POINT_EPS * max(1.0, float(np.abs(view.eye).max())))


def half_vector(L: np.ndarray, V: np.ndarray) -> np.ndarray:
    """normalize(L + V), 0 where |L + V| ~ 0 (then the specular sample is 0)."""
    return _normalize(L + V, HALF_EPS)


def needs_points(lights: tuple[Light, ...], view: View, specular: bool) -> bool:
    """Whether any L or V varies over the surface (point lights, or a perspective eye with
    specular); with directional lights and an orthographic camera nothing per-keypoint is
    computed at all."""
    return any(li.type == "point" for li in lights) or (specular and view.finite)


def light_controls(
    normals: np.ndarray,
    control_vectors: np.ndarray,
    positions: np.ndarray | None,
    lights: tuple[Light, ...],
    view: View,
    specular: bool,
    offset: np.ndarray,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Equation 1's control values of the diffuse (nk.Lk) and specular (nk.Hk) samples,
    per triangle and light.

    Equation 1 is linear in the samples, so where L (or H) is the same at every keypoint —
    a directional light, and for H also an orthographic camera — the control values are
    ``control_vectors @ L``, with the control *vectors* of the keypoint normals computed
    once per mesh; only point lights and perspective highlights sample per keypoint.

    Parameters
    ----------
    normals : (m, 6, 3) float64
        Keypoint normals n0..n5.
    control_vectors : (m, 6, 3) float64
        :func:`control_values` applied to those normals (component by component).
    positions : (m, 6, 3) float64 or None
        Keypoint positions; only needed when :func:`needs_points` says so.
    lights, view, specular, offset
        The scene's lights, the eye, whether specular values are wanted, and the recentring
        offset subtracted from point-light positions.

    Returns
    -------
    diffuse : (m, n_lights, 6) float64
    specular : (m, n_lights, 6) float64 or None
        Views into one (m, n_lights, 12) array, [diffuse, specular] per light: the
        per-triangle layout the shader reads (``base`` is its ``.base``).
    """
    m = normals.shape[0]
    out = np.empty((m, len(lights), 12 if specular else 6))
    flat_vectors = control_vectors.reshape(-1, 3)  # one gemv per light, not m x 6 dots
    V = to_eye(view, positions) if specular and view.finite else view.direction

    def controls_of(direction: np.ndarray) -> np.ndarray:
        if direction.ndim == 1:
            return (flat_vectors @ direction).reshape(m, 6)
        return control_values(np.einsum("mkc,mkc->mk", normals, direction))

    for i, light in enumerate(lights):  # a handful of lights, never triangles
        L = to_light(light, positions, offset)
        out[:, i, :6] = controls_of(L)
        if specular:
            out[:, i, 6:] = controls_of(half_vector(L, V))
    return out[:, :, :6], (out[:, :, 6:] if specular else None)


def cull_flags(
    diffuse_controls: np.ndarray,
    specular_controls: np.ndarray | None,
    lights: tuple[Light, ...],
    material: Material,
    highlight: bool = True,
    diffuse: bool = True,
) -> np.ndarray:
    """Per-triangle culling bits: bit 2i = light i's diffuse (and specular) work skipped,
    bit 2i+1 = light i's specular work skipped.

    Diffuse culling is exact: all diffuse Bernstein points <= 0 bound B_d <= 0, so d = 0 and
    the (d > 0) factor zeroes the highlight too. Highlight culling skips the specular term
    when ``ks max(Il Cs) max(P, 0)^n < 0.5/255 / n_lights`` for every specular Bernstein
    point P, so that all culled lights together move a pixel by less than 0.5/255.

    Parameters
    ----------
    diffuse_controls : (m, n_lights, 6) float64
    specular_controls : (m, n_lights, 6) float64 or None

    Returns
    -------
    (m,) uint32
    """
    m, n = diffuse_controls.shape[:2]
    flags = np.zeros(m, dtype=np.uint32)
    for i, light in enumerate(lights):
        if diffuse:
            dark = _bernstein_max(diffuse_controls[:, i]) <= 0.0
            flags |= dark.astype(np.uint32) << np.uint32(2 * i)
        if highlight and specular_controls is not None:
            peak = np.clip(_bernstein_max(specular_controls[:, i]), 0.0, 1.0)
            scale = material.specular * float(np.max(light.radiance * material.specular_color))
            culled = scale * peak**material.shininess < CULL_THRESHOLD / n
            flags |= culled.astype(np.uint32) << np.uint32(2 * i + 1)
    return flags
