"""Bi-quadratic control values per triangle and light (SPEC §2-§3): keypoints -> controls.

Sample order everywhere: corners c0, c1, c2, then mid-edge c3 (P1P2), c4 (P2P0), c5 (P0P1).
Control order: C200, C020, C002, C011, C101, C110 — the paper's Equation 1

    B(b) = C200 b0^2 + C020 b1^2 + C002 b2^2 + C011 b1 b2 + C101 b2 b0 + C110 b0 b1

whose Bernstein control points are the corner values and half the edge coefficients.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from glshade.geometry import keypoints
from glshade.geometry.normals import dot_rows
from glshade.methods.base import FrameView, LightView, MaterialView

#: |L + V| below this means H is undefined and the specular sample is 0 (SPEC §3).
HALF_EPS = 1e-12
#: A point light (or a perspective eye) closer to a keypoint than POINT_EPS times the
#: larger of its own distance from the scene's centre and the farthest keypoint's distance
#: from it gives L = 0 (V = 0) there: no light, never NaN. Relative, so it means the same
#: at 1e-13 and 1e13 scale.
POINT_EPS = 1e-12
#: Highlight culling: the specular terms skipped on a triangle may move an 8-bit pixel by
#: less than this in total (SPEC §3), so with n lights each light gets CULL_THRESHOLD / n
#: (a per-light budget alone let two equal lights move a pixel by 0.7/255).
CULL_THRESHOLD = 0.5 / 255.0


def control_values(
    samples: np.ndarray, axis: int = -1, out: np.ndarray | None = None
) -> np.ndarray:
    """Control values of Equation 1 from six samples.

    Parameters
    ----------
    samples : (..., 6, ...) float
        c0, c1, c2 (corners), c3, c4, c5 (midpoints of P1P2, P2P0, P0P1) along ``axis``
        (the last by default; ``axis=1`` of an (m, 6, 3) stack of keypoint normals gives
        the control *vectors* without a transpose).
    out : array of the same shape, optional
        Where to write the result (not ``samples`` itself).

    Returns
    -------
    same shape as ``samples``
        C200, C020, C002, C011, C101, C110 along ``axis``; ``C011 = 4 c3 - C020 - C002``
        and so on.
    """
    c = np.asarray(samples)
    if out is None:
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


@dataclass(frozen=True)
class View:
    """Where the eye is, in the (recentred) world frame the setup works in.

    ``direction`` is the unit vector towards the eye for an orthographic camera; ``eye`` the
    eye position for a perspective one (then V = normalize(eye - p)).
    """

    eye: np.ndarray
    direction: np.ndarray
    finite: bool


def view_of(frame: FrameView, offset: np.ndarray, scale: float = 1.0) -> View:
    """The eye of a :class:`glshade.scene.camera.Frame` in the recentred (and rescaled)
    frame ``(p - offset) / scale``."""
    eye = (frame.eye - offset) / scale
    return View(eye, -frame.forward, not frame.camera.orthographic)


def _normalize(v: np.ndarray, eps: float) -> np.ndarray:
    length = np.sqrt(np.einsum("...k,...k->...", v, v))
    ok = length > eps
    return np.where(ok[..., None], v / np.where(ok, length, 1.0)[..., None], 0.0)


def _towards(origin: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Unit ``origin - points`` (..., 3), 0 where a point is within :data:`POINT_EPS` of
    the origin relative to the scene's own scale (see there)."""
    v = origin - points
    length = np.sqrt(np.einsum("...k,...k->...", v, v))
    scale = max(float(np.abs(origin).max()), float(length.max(initial=0.0)))
    ok = length > POINT_EPS * scale
    return np.where(ok[..., None], v / np.where(ok, length, 1.0)[..., None], 0.0)


def to_light(
    light: LightView, points: np.ndarray | None, offset: np.ndarray, scale: float = 1.0
) -> np.ndarray:
    """Unit L (towards the light) for a light, at points (..., 3) or as a constant (3,).

    A point (or spot) light's position goes into the setup's frame: ``(position - offset) /
    scale``.
    """
    if light.type == "directional":
        return light.to_light
    if points is None:
        raise ValueError("a point light's L varies: give the points to evaluate it at")
    pos = (np.asarray(light.position, dtype=np.float64) - offset) / scale
    return _towards(pos, points)


def to_eye(view: View, points: np.ndarray) -> np.ndarray:
    """Unit V at points (..., 3), or the constant (3,) of an orthographic view."""
    if not view.finite:
        return view.direction
    return _towards(view.eye, points)


def half_vector(L: np.ndarray, V: np.ndarray) -> np.ndarray:
    """normalize(L + V), 0 where |L + V| ~ 0 (then the specular sample is 0)."""
    return _normalize(L + V, HALF_EPS)


#: Where 1 + |V|^2 + 2 L.V = |L + V|^2 falls below this, the specular sample of a perspective
#: eye is recomputed from H itself: the short form's rounding (about 1e-16 / |L + V|^2,
#: relative) would otherwise matter as L + V cancels.
SHORT_FORM_EPS = 1e-8


@dataclass(frozen=True)
class EyeTerms:
    """What a perspective eye contributes at the six keypoints of k triangles, computed
    once per eye and reused by every relight, keypoint-major.

    Attributes
    ----------
    V : (3, 6, k) float64
        Unit ``Vk = normalize(eye - pk)`` component-major; 0 where the eye is at the keypoint.
    nv : (6, k) float64
        ``nk . Vk``.
    at_eye : tuple of two index arrays, or None
        ``(keypoint, triangle)`` where V = 0 (then |L + V|^2 = 1, not 2 + 2 L.V); None when
        there is no such keypoint (always, but for an eye on the surface).
    """

    V: np.ndarray
    nv: np.ndarray
    at_eye: tuple[np.ndarray, ...] | None = None  # np.nonzero of a (6, k) mask: two arrays


def eye_terms(
    normals: np.ndarray,
    corners: np.ndarray,
    view: View,
    out: tuple[np.ndarray, np.ndarray] | None = None,
) -> EyeTerms:
    """:class:`EyeTerms` of component-major keypoint normals (3, 6, k) and corner positions
    (3, 3, k) (``[component, corner, triangle]``), written into ``out`` = (V (3, 6, k),
    nv (6, k)) C-contiguous float64 arrays when given."""
    V, nv = out if out is not None else (None, None)
    if V is None:
        V = np.empty((3, 6) + corners.shape[2:])
    # eye - pk, row by row: the corners, then eye - 0.5 (Pi + Pj) at the midpoints (the
    # same roundings as KEYPOINTS.T @ corners subtracted from the eye; several times faster
    # than that broadcast matmul, whose stacked (6, 3) @ (3, k) products skip BLAS)
    eye = view.eye[:, None, None]
    np.subtract(eye, corners, out=V[:, :3])
    for e, (i, j) in enumerate(keypoints.EDGES):  # three edges, never triangles
        np.add(corners[:, i], corners[:, j], out=V[:, 3 + e])
    mid = V[:, 3:]
    mid *= -0.5
    mid += eye
    dist = np.sqrt(dot_rows(V, V))
    eps = POINT_EPS * max(float(np.abs(view.eye).max()), float(dist.max(initial=0.0)))
    at_eye = None
    if float(dist.min()) > eps:  # the eye is at no keypoint: one reduction, no mask
        inv = np.divide(1.0, dist, out=dist)
    else:
        ok = dist > eps
        inv = np.divide(1.0, dist, out=np.zeros_like(dist), where=ok)
        at_eye = np.nonzero(~ok)
    V *= inv
    return EyeTerms(V, dot_rows(normals, V, out=nv), at_eye)


#: Equation 1 as a matrix: ``controls = EQUATION_1 @ samples`` (rows C200, C020, C002,
#: C011, C101, C110; columns c0..c5).
EQUATION_1 = np.array(
    [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, -1.0, -1.0, 4.0, 0.0, 0.0],
        [-1.0, 0.0, -1.0, 0.0, 4.0, 0.0],
        [-1.0, -1.0, 0.0, 0.0, 0.0, 4.0],
    ]
)
#: The six keypoint positions from the three corners: ``pk = sum_j KEYPOINTS[j, k] Pj``.
KEYPOINTS = np.array(
    [
        [1.0, 0.0, 0.0, 0.0, 0.5, 0.5],
        [0.0, 1.0, 0.0, 0.5, 0.0, 0.5],
        [0.0, 0.0, 1.0, 0.5, 0.5, 0.0],
    ]
)


def per_light_controls(
    normals: np.ndarray,
    triangles: np.ndarray,
    lights: tuple[LightView, ...],
    view: View,
    specular: bool,
    offset: np.ndarray,
    scale: float = 1.0,
) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """Equation 1's control values of the diffuse (nk.Lk) and specular (nk.Hk) samples:
    one (diffuse, specular) pair of (m, 6) float64 arrays per light (specular None when not
    wanted).

    Directional lights go through the relight kernel :func:`directional_controls` (on
    component-major copies); point and spot lights take Lk (and Hk) at every keypoint
    position (a spot light's cone is not in these values: it multiplies per pixel), with
    Equation 1 applied as a matrix product (``EQUATION_1``).

    Parameters
    ----------
    normals : (m, 6, 3) float64
        Keypoint normals n0..n5.
    triangles : (m, 3, 3) float64
        Corner positions (recentred), for the keypoint positions where L or V varies.
    lights, view, specular, offset, scale
        The scene's lights, the eye, whether specular values are wanted, and the setup's
        frame ``(position - offset) / scale`` that point-light positions go into.
    """
    positions = None
    if any(li.type != "directional" for li in lights):
        positions = keypoints.keypoint_positions(triangles)
    major = terms = None
    if any(li.type == "directional" for li in lights):
        major = np.ascontiguousarray(normals.transpose(2, 1, 0))
        if specular and view.finite:
            terms = eye_terms(major, triangles.transpose(2, 1, 0), view)
    eq = EQUATION_1.T
    out = []
    for light in lights:  # a handful of lights, never triangles
        if light.type == "directional":  # the relight kernel, keypoint-major
            assert major is not None  # made above: there is a directional light
            cd, cs = directional_controls(major, light.to_light, view, specular, terms)
            out.append((cd.T, None if cs is None else cs.T))
            continue
        assert positions is not None  # made above: there is a point light
        L = to_light(light, positions, offset, scale)
        nl = np.einsum("mkc,mkc->mk", normals, L)
        sh = None
        if specular:
            H = half_vector(L, to_eye(view, positions))
            sh = np.einsum("mkc,mkc->mk", normals, H)
        out.append((nl @ eq, None if sh is None else sh @ eq))
    return out


def cull_flags(
    diffuse_controls: np.ndarray,
    specular_controls: np.ndarray | None,
    lights: tuple[LightView, ...],
    material: MaterialView,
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
        cs = None if specular_controls is None else specular_controls[:, i]
        bits = light_cull_bits(
            diffuse_controls[:, i].T,
            None if cs is None else cs.T,
            light,
            material,
            n,
            highlight,
            diffuse,
        )
        flags |= bits << np.uint32(2 * i)
    return flags


def light_cull_bits(
    cd: np.ndarray,
    cs: np.ndarray | None,
    light: LightView,
    material: MaterialView,
    n_lights: int,
    highlight: bool = True,
    diffuse: bool = True,
) -> np.ndarray:
    """One light's two culling bits (bit 0 diffuse, bit 1 highlight) from its diffuse and
    specular control values, keypoint-major (6, m), as (m,) uint8 (see :func:`cull_flags`).

    The highlight test ``ks max(Il Cs) clip(P, 0, 1)^n < budget`` is evaluated as
    ``P < (budget / (ks max(Il Cs)))^(1/n)`` (pow is monotone on [0, 1]; a root above 1
    culls everything), which needs no per-triangle pow."""
    m = cd.shape[1]
    if diffuse:
        bits = _bernstein_below(cd, 0.0, strict=False).view(np.uint8)
    else:
        bits = np.zeros(m, dtype=np.uint8)
    if highlight and cs is not None:
        root = highlight_root(light, material, n_lights)
        if root > 1.0:  # the brightest highlight stays below the budget: cull everywhere
            bits |= np.uint8(2)
        else:
            culled = _bernstein_below(cs, root, strict=True).view(np.uint8)
            culled <<= np.uint8(1)
            bits |= culled
    return bits


@functools.lru_cache(maxsize=256)
def highlight_root(light: LightView, material: MaterialView, n_lights: int) -> float:
    """The highlight-culling bound of a light: a triangle whose specular Bernstein points P
    all satisfy ``P < root`` skips the light's specular term (``ks max(Il Cs) P^n <
    0.5/255 / n_lights``); above 1 when even ``P = 1`` stays below the budget."""
    scale = material.specular * float(np.max(light.radiance * material.specular_color))
    budget = CULL_THRESHOLD / n_lights
    if scale < budget:
        return float("inf")
    return (budget / scale) ** (1.0 / material.shininess)


def _bernstein_below(c: np.ndarray, bound: float, strict: bool) -> np.ndarray:
    """(m,) bool: every Bernstein point of the keypoint-major controls (6, m) is below
    ``bound`` (``<`` when ``strict``, else ``<=``), without building the points: the
    corners against ``bound`` and the edge coefficients (twice the points) against
    ``2 bound`` (exact: doubling is)."""
    less = np.less if strict else np.less_equal
    top = np.maximum(c[0], c[1])
    np.maximum(top, c[2], out=top)
    edges = np.maximum(c[3], c[4])
    np.maximum(edges, c[5], out=edges)
    below = less(top, bound)
    below &= less(edges, 2.0 * bound)
    return below


def equation_1_rows(samples: np.ndarray) -> np.ndarray:
    """Equation 1 in place on keypoint-major samples (6, m): rows c0..c5 become C200..C110
    (``C011 = 4 c3 - c1 - c2`` and so on); returns ``samples``."""
    s = samples
    s[3:] *= 4.0
    for e, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        s[3 + e] -= s[i]
        s[3 + e] -= s[j]
    return s


def directional_controls(
    normals: np.ndarray,
    L: np.ndarray,
    view: View,
    specular: bool,
    terms: EyeTerms | None = None,
    out: np.ndarray | None = None,
    diffuse: bool = True,
) -> tuple[np.ndarray, np.ndarray | None]:
    """A directional light's diffuse and specular control values, keypoint-major.

    The relight kernel. Every dot product with a constant vector is one matrix product
    over the component-major normals (3, 6k), and the rest runs on (6, k) rows, so each
    numpy operation covers 6k contiguous values (several times faster than over the (k, 6)
    or (k, 6, 3) layouts, whose inner loops are 6 or 3 long). A perspective eye's n.H is
    the short form ``(n.L + n.V) / sqrt(2 + 2 L.V)`` (|L + V|^2 with |L| = |V| = 1), from
    the cached :class:`EyeTerms`; where that square is below :data:`SHORT_FORM_EPS`, H is
    formed itself.

    Parameters
    ----------
    normals : (3, 6, k) float64
        Keypoint normals, component-major (``keypoints.transpose(2, 1, 0)``).
    L : (3,) float64
        Unit direction towards the light.
    view, specular
        The eye, and whether specular values are wanted.
    terms : EyeTerms, optional
        The perspective eye's terms for these triangles (required when the eye is
        perspective and ``specular``).
    out : (12, k) or (6, k) float64, C-contiguous, optional
        Where to write the diffuse rows 0-5 and the specular rows 6-11 (one array, which
        the caller transposes into its upload record in one copy).
    diffuse : bool
        False: the caller only wants the specular values (a camera move): the diffuse rows
        then hold the raw samples n.L, not control values.

    Returns
    -------
    diffuse, specular : (6, k) float64, and (6, k) float64 or None
        C200..C110 by rows (views of ``out`` when given).
    """
    k = normals.shape[2]
    flat = normals.reshape(3, 6 * k)  # a view of contiguous blocks, else a copy
    L = np.asarray(L, dtype=np.float64)
    if out is None:
        out = np.empty((12 if specular else 6, k))
    rows = out.reshape(-1, 6 * k)  # one row of 6k values per light vector
    sh = None
    if specular and not view.finite:
        np.matmul(np.stack([L, half_vector(L, view.direction)]), flat, out=rows)
    else:
        np.matmul(L, flat, out=rows[0])
    nl = out[:6]
    if specular:
        sh = out[6:]
    if specular and view.finite:
        if terms is None:
            raise ValueError("a perspective view's specular values need its eye_terms")
        den = ((2.0 * L) @ terms.V.reshape(3, 6 * k)).reshape(6, k)  # 2 L.V
        den += 2.0
        if terms.at_eye is not None:
            den[terms.at_eye] = 1.0  # V = 0: |L + V|^2 = |L|^2
        short = None
        if float(den.min()) <= SHORT_FORM_EPS:  # one reduction instead of a mask, mostly
            short = np.nonzero(~(den > SHORT_FORM_EPS))
        with np.errstate(invalid="ignore", divide="ignore"):  # the short ones are redone
            np.sqrt(den, out=den)
            np.add(nl, terms.nv, out=sh)
            sh /= den
        if short is not None:  # L + V (nearly) cancels: H itself, or 0 where undefined
            ks, cols = short
            H = half_vector(L, terms.V[:, ks, cols].T)
            sh[ks, cols] = np.einsum("nc,nc->n", normals[:, ks, cols].T, H)
    if diffuse:
        equation_1_rows(nl)
    if sh is not None:
        equation_1_rows(sh)
    return nl, sh
