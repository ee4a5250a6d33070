"""Camera matrices and automatic framing (SPEC §4).

Matrices here are standard column-vector 4x4 float64 (``clip = P @ V @ [p, 1]``); pyrr
builds them in its row-vector convention, so they are transposed on the way in, and the
upload writes ``M.T`` bytes, which is the column-major layout GLSL expects.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from pyrr import matrix44

from glshade.errors import SceneError
from glshade.geometry import parallel
from glshade.numeric import cross3, scaled_norm
from glshade.scene.model import Camera

#: Auto-framing margin: the bounding sphere fills this share of the shorter image side.
FRAME_FILL = 0.9
#: Smallest near/far ratio of a perspective camera: below it the 24-bit depth buffer
#: (steps of 2^-24 in window depth, which lies within ~near/distance of 1) leaves the far
#: part of the range no depth resolution, and it renders blank. The automatic planes
#: keep 1e-4.
MIN_NEAR_FAR = 1e-5


@dataclass(frozen=True)
class Frame:
    """A resolved camera: everything the renderer and the numpy reference need.

    ``view`` and ``projection`` are in world units (they may overflow for a scene far
    beyond unit scale, 1e200 say); ``normalized`` is the same view-projection for points in
    the recentred and rescaled frame ``(p - centre) / scale`` that the setup and the GPU work
    in, built from the camera moved into that frame, so its entries are O(1) at any scale.
    """

    camera: Camera
    view: np.ndarray  # (4, 4) float64
    projection: np.ndarray  # (4, 4) float64
    near: float
    far: float
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))  # (3,) float64
    scale: float = 1.0
    normalized: np.ndarray | None = None  # (4, 4) float64
    aspect: float = 1.0
    size: tuple[int, int] | None = None  # (width, height): a calibrated camera's pixels

    @property
    def eye(self) -> np.ndarray:
        return np.asarray(self.camera.eye, dtype=np.float64)

    @property
    def forward(self) -> np.ndarray:
        """Unit viewing direction (eye towards target)."""
        return self.camera.forward

    @property
    def view_projection(self) -> np.ndarray:
        with np.errstate(over="ignore", invalid="ignore"):
            return self.projection @ self.view

    def normalized_in(self, centre: np.ndarray, scale: float) -> np.ndarray:
        """(4, 4) float64 view-projection for points ``(p - centre) / scale`` (what
        :attr:`normalized` is for this frame's own centre and scale); a SceneError when it
        overflows."""
        cam = self.camera
        eye = (np.asarray(cam.eye, dtype=np.float64) - centre) / scale
        v, p = _matrices(
            cam,
            eye,
            self.near / scale,
            self.far / scale,
            self.aspect,
            cam.height / scale,
            self.size,
        )
        with np.errstate(over="ignore", invalid="ignore"):
            out = p @ v
        if not np.isfinite(out).all():  # e.g. an eye 1e200 scene radii away, fov 1e-198
            d = float(scaled_norm(np.asarray(cam.eye) - centre))
            raise SceneError(
                f"camera.eye = {list(cam.eye)} is {d:.3g} from the scene's centre "
                f"({d / scale:.3g} scene radii): its projection matrix overflows; move the "
                "camera closer"
            )
        return out

    def to_frame(self, points: np.ndarray) -> np.ndarray:
        """World points (..., 3) in the recentred and rescaled frame: ``(p - centre) / scale``."""
        return (np.asarray(points, dtype=np.float64) - self.centre) / self.scale


def bounding_sphere(
    bounds: np.ndarray, points: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """Centre of an axis-aligned box (2, 3) and the radius around it: the farthest of
    ``points`` (n, 3) when given, else the box's half diagonal."""
    centre = 0.5 * (bounds[0] + bounds[1])
    if points is not None and len(points):
        radius = farthest(points, centre)
    else:
        radius = 0.5 * float(scaled_norm(bounds[1] - bounds[0]))
    return centre, radius if radius > 0 else max(1.0, float(np.abs(centre).max()) * 1e-6)


def farthest(points: np.ndarray, centre: np.ndarray) -> float:
    """``max |p - centre|`` over ``points`` (n, 3) (:func:`~glshade.numeric.scaled_norm`:
    no overflow at any scale), block by block on the setup's threads: the same value as
    one whole-array pass (a maximum of maxima rounds nothing)."""
    spans = parallel.slices(len(points))
    far = np.empty(len(spans))
    where = {sl.start: i for i, sl in enumerate(spans)}

    def block(sl: slice) -> None:
        far[where[sl.start]] = scaled_norm(points[sl] - centre).max()

    parallel.for_blocks(len(points), block)
    return float(far.max())


def vec3(v: np.ndarray) -> tuple[float, float, float]:
    """A (3,) array as the tuple of three Python floats a Camera or Light holds."""
    x, y, z = (float(a) for a in v)
    return x, y, z


def calibration(camera: Camera) -> tuple[float, float, float, float]:
    """``(fx, fy, cx, cy)`` of a calibrated camera (pixels of the render size); a
    SceneError for a camera given by ``fov`` or ``height``."""
    fx, fy, cx, cy = camera.fx, camera.fy, camera.cx, camera.cy
    if fx is None or fy is None or cx is None or cy is None:
        raise SceneError("the camera has no calibration fx, fy, cx, cy (it has a fov or height)")
    return fx, fy, cx, cy


def field_of_view(camera: Camera) -> float:
    """The vertical field of view in degrees of a perspective camera given by ``fov``; a
    SceneError for a calibrated camera, whose ``fov`` is None."""
    if camera.fov is None:
        raise SceneError("a calibrated camera (fx, fy, cx, cy) has no fov")
    return camera.fov


def auto_camera(
    bounds: np.ndarray, aspect: float, fov: float = 40.0, points: np.ndarray | None = None
) -> Camera:
    """A perspective camera on the +z axis that frames the scene, y up."""
    centre, radius = bounding_sphere(bounds, points)
    half = math.radians(fov) / 2
    half_h = math.atan(math.tan(half) * min(aspect, 1.0))
    distance = radius / math.sin(min(half, half_h)) / FRAME_FILL
    # a scene smaller than the float64 spacing at its position (1e-73 at z = 0.5) would
    # put the eye on the target: step out to a distance the coordinate can hold (the
    # scene is then below a pixel, as nothing can resolve it there anyway)
    distance = max(distance, 4.0 * float(np.spacing(abs(centre[2]))))
    eye = centre + np.array([0.0, 0.0, distance])
    return Camera("perspective", tuple(eye), tuple(centre), (0.0, 1.0, 0.0), fov=fov)


def near_far(
    camera: Camera, bounds: np.ndarray, points: np.ndarray | None = None
) -> tuple[float, float]:
    """Clip planes that contain the scene: given ones, else from its bounding sphere.

    A given perspective ``near`` closer than the whole scene clips nothing, and only costs
    depth resolution (``near = 1e-7`` leaves a 24-bit depth buffer none at distance 4): it
    is moved up to the scene's bounding sphere, which changes no pixel. A range that still
    cannot be resolved (near/far below :data:`MIN_NEAR_FAR`, e.g. a tiny near with the eye
    inside the scene) is a SceneError naming the value and the limit.
    """
    centre, radius = bounding_sphere(bounds, points)
    eye = np.asarray(camera.eye)
    depth = float(np.dot(centre - eye, camera.forward))
    # a scene far smaller than its distance (a point, a 1e-58 speck) still needs near < far
    r = max(1.01 * radius, 1e-6 * abs(depth))
    if camera.orthographic:
        near, far = depth - r, depth + r
        return (
            camera.near if camera.near is not None else near,
            camera.far if camera.far is not None else far,
        )
    far = max(depth + r, 1e-3 * r) if camera.far is None else camera.far
    near = max(depth - r, 1e-4 * far)
    if camera.near is not None:
        near = camera.near
        if near < depth - r < far:  # nothing between the given plane and the scene
            near = depth - r
        if near < MIN_NEAR_FAR * far:
            given = "" if camera.far is None else " (given)"
            raise SceneError(
                f"camera.near = {camera.near:g} is {near / far:.2g} of far = {far:.6g}"
                f"{given} with the scene reaching to the near plane: a 24-bit depth buffer "
                f"needs near/far >= {MIN_NEAR_FAR:g}; raise camera.near to at least "
                f"{MIN_NEAR_FAR * far:.3g}"
            )
    return near, far


def resolve(
    camera: Camera | None,
    bounds: np.ndarray,
    size: tuple[int, int],
    points: np.ndarray | None = None,
    *,
    normalized: bool = True,
) -> Frame:
    """The camera's matrices for an image of ``size`` = (width, height); ``points`` (the
    used vertices) tighten the bounding sphere used for framing and clip planes.
    ``normalized=False`` leaves :attr:`Frame.normalized` None (for a caller that forms it
    in another frame)."""
    aspect = size[0] / size[1]
    cam = camera if camera is not None else auto_camera(bounds, aspect, points=points)
    near, far = near_far(cam, bounds, points)
    with np.errstate(over="ignore", invalid="ignore"):  # world units overflow at 1e200 scale
        eye = np.asarray(cam.eye, dtype=np.float64)
        view, proj = _matrices(cam, eye, near, far, aspect, size=(int(size[0]), int(size[1])))
    centre, scale = bounding_sphere(bounds)
    if not cam.orthographic:
        # a perspective eye more than 1e6 radii away: the frame's unit grows with the
        # distance, so the projection's depth terms (~ distance² / depth range) stay
        # O(1e12) at most; the scene is then below a pixel, as it is in the world
        scale = max(scale, 1e-6 * float(scaled_norm(np.asarray(cam.eye) - centre)))
    frame = Frame(
        cam, view, proj, float(near), float(far), centre, scale, None, aspect, (size[0], size[1])
    )
    if not normalized:
        return frame
    return replace(frame, normalized=frame.normalized_in(centre, scale))


def _matrices(
    cam: Camera,
    eye: np.ndarray,
    near: float,
    far: float,
    aspect: float,
    height: float | None = None,
    size: tuple[int, int] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(view, projection) (4, 4) float64 of ``cam`` seen from ``eye`` with these planes
    (and orthographic ``height``, the camera's by default; a calibrated camera's pixels
    are those of ``size``)."""
    # the rotation with the eye at the origin (a look-at of target - eye normalises it by
    # sqrt(x·x), which overflows for an eye at 1e200), then the translation
    view = look_at_rotation(cam.forward, cam.up)
    view[:3, 3] = -view[:3, :3] @ eye
    if cam.orthographic:
        h = (cam.height if height is None else height) / 2
        proj = matrix44.create_orthogonal_projection(-h * aspect, h * aspect, -h, h, near, far)
    elif cam.calibrated:
        if size is None:
            raise SceneError("a camera with fx, fy, cx, cy needs the render size")
        return view, calibrated_projection(cam, size, near, far)
    else:
        proj = matrix44.create_perspective_projection(field_of_view(cam), aspect, near, far)
    return view, np.asarray(proj, dtype=np.float64).T


def _pyrr_unit(v) -> np.ndarray:
    """pyrr's ``vector.normalize`` of a 3-vector: ``v / sqrt(sum(v**2))``."""
    x, y, z = (float(t) for t in v)
    n = math.sqrt(x * x + y * y + z * z)  # numpy's sum of three: in this order
    if n == 0.0:  # numpy's division by zero (NaN, or inf for a square that underflowed)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.array((x, y, z)) / n
    return np.array((x / n, y / n, z / n))


def look_at_rotation(forward, up) -> np.ndarray:
    """(4, 4) float64 column-vector view matrix of an eye at the origin looking along
    ``forward`` with ``up``: pyrr's ``matrix44.create_look_at(0, forward, up)``
    transposed, the same bits (the same products, sums and divisions, in the same order;
    ``tests/unit/test_numeric_limits.py``), without its array handling (168 us a call
    against 32 here, ``python -m timeit``; a batch view calls it twice)."""
    f = _pyrr_unit(np.asarray(forward, dtype=np.float64) - 0.0)
    s = _pyrr_unit(cross3(f, up))
    u = _pyrr_unit(cross3(s, f))
    view = np.zeros((4, 4))
    view[0, :3], view[1, :3], view[2, :3], view[3, 3] = s, u, -f, 1.0
    return view


def calibrated_projection(
    cam: Camera, size: tuple[int, int], near: float, far: float
) -> np.ndarray:
    """(4, 4) float64 projection of a calibrated camera (``fx, fy, cx, cy`` in pixels of
    ``size`` = (width, height), SPEC §8's pixel centres at half integers).

    A point at OpenGL eye coordinates (x, y, z), z < 0, lands at window pixel
    ``u = fx x / -z + cx``, ``v = fy (-y) / -z + cy`` (v down from the top edge): the clip
    x is ``(2 fx / w) x + (1 - 2 cx / w) z`` (and so on for y), and depth is the standard
    perspective mapping of [near, far] to [-1, 1]. ``cx = w / 2, cy = h / 2`` and
    ``fx = fy = (h / 2) / tan(fov / 2)`` give the matrix of a centred ``fov`` camera.
    """
    w, h = float(size[0]), float(size[1])
    fx, fy, cx, cy = calibration(cam)
    p = np.zeros((4, 4))
    p[0, 0] = 2.0 * fx / w
    p[0, 2] = 1.0 - 2.0 * cx / w
    p[1, 1] = 2.0 * fy / h
    p[1, 2] = 2.0 * cy / h - 1.0
    p[2, 2] = -(far + near) / (far - near)
    p[2, 3] = -2.0 * far * near / (far - near)
    p[3, 2] = -1.0
    return p


def project(frame: Frame, points: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Window coordinates of world points (..., 3): x right, y *down* (row 0 on top), in
    pixels, plus the clip w, as (..., 3) float64 ``(x, y, w)``. Points on the eye plane
    (w = 0) project to inf/nan; callers check w > 0."""
    p = np.concatenate([points, np.ones(points.shape[:-1] + (1,))], axis=-1)
    clip = p @ frame.view_projection.T
    w = clip[..., 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (clip[..., 0] / w * 0.5 + 0.5) * size[0]
        y = (0.5 - clip[..., 1] / w * 0.5) * size[1]
    return np.stack([x, y, w], axis=-1)


# --- orbits (batch turntables) -----------------------------------------------------------


def rotation(axis, angle: float) -> np.ndarray:
    """(3, 3) float64 rotation by ``angle`` radians about ``axis`` (3,), normalised here
    (Rodrigues' formula)."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def orbit(
    camera: Camera, azimuth_deg: float, elevation_deg: float | None = None
) -> tuple[Camera, np.ndarray]:
    """The camera moved on the sphere around its target, and the rotation applied.

    The eye turns by ``azimuth_deg`` about the camera's up axis (through the target),
    keeping its distance; with ``elevation_deg`` the eye's angle above the plane across
    the up axis is set to it first.

    Returns
    -------
    camera : Camera
        The moved camera (target, up and lens unchanged).
    R : (3, 3) float64
        The azimuth rotation, which the lights follow when they orbit with the camera.
    """
    target = np.asarray(camera.target, dtype=np.float64)
    up = np.asarray(camera.up, dtype=np.float64)
    up = up / np.linalg.norm(up)
    v = np.asarray(camera.eye, dtype=np.float64) - target
    dist = float(np.linalg.norm(v))
    if elevation_deg is not None:
        horiz = v - np.dot(v, up) * up
        if np.linalg.norm(horiz) < 1e-12 * dist:  # looking straight along up
            horiz = cross3(up, [1.0, 0.0, 0.0])
            if np.linalg.norm(horiz) < 1e-6:
                horiz = cross3(up, [0.0, 0.0, 1.0])
        horiz = horiz / np.linalg.norm(horiz)
        e = math.radians(elevation_deg)
        v = dist * (math.cos(e) * horiz + math.sin(e) * up)
    rot = rotation(up, math.radians(azimuth_deg))
    eye = target + rot @ v
    return replace(camera, eye=vec3(eye)), rot


def orbit_lights(lights, rot: np.ndarray, target) -> tuple:
    """Lights turned with an orbit: directions by ``rot`` (3, 3), positions by ``rot``
    about ``target`` (3,). Returns a tuple of Light."""
    target = np.asarray(target, dtype=np.float64)
    out = []
    for li in lights:
        if li.type == "directional":
            d = rot @ np.asarray(li.direction, dtype=np.float64)
            out.append(replace(li, direction=tuple(float(x) for x in d)))
        else:  # a spot light's axis turns with it
            p = target + rot @ (np.asarray(li.position, dtype=np.float64) - target)
            moved = {"position": tuple(float(x) for x in p)}
            if li.type == "spot":
                d = rot @ np.asarray(li.direction, dtype=np.float64)
                moved["direction"] = tuple(float(x) for x in d)
            out.append(replace(li, **moved))
    return tuple(out)


# --- poses: camera-to-world matrices and sets of views ----------------------------------


def camera_to_world(camera: Camera) -> np.ndarray:
    """The (4, 4) float64 camera-to-world matrix of a look-at camera, in OpenGL camera
    axes (x right, y up, looking down -z): columns 0-2 are the camera's right, up and back
    directions in world space, column 3 its eye. It is the inverse of :func:`resolve`'s
    view matrix."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    back = eye - np.asarray(camera.target, dtype=np.float64)
    back /= np.linalg.norm(back)
    right = cross3(np.asarray(camera.up, dtype=np.float64), back)
    right /= np.linalg.norm(right)
    up = cross3(back, right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, up, back, eye
    return m


def camera_from_matrix(
    c2w: np.ndarray,
    *,
    fov: float | None = None,
    height: float | None = None,
    distance: float = 1.0,
    fx: float | None = None,
    fy: float | None = None,
    cx: float | None = None,
    cy: float | None = None,
) -> Camera:
    """The look-at camera of a (4, 4) camera-to-world matrix (OpenGL axes).

    Parameters
    ----------
    c2w : (4, 4) or (3, 4) array_like
        Rotation columns right, up, back, then the eye; a scale in the rotation is ignored.
    fov : float, optional
        Vertical field of view in degrees: a perspective camera.
    height : float, optional
        Vertical extent in world units: an orthographic camera (exclusive with ``fov``).
    distance : float
        How far along the view direction the target is put (it changes no image).
    fx, fy, cx, cy : float, optional
        A calibrated perspective camera instead (pixels; exclusive with ``fov``).
    """
    m = np.asarray(c2w, dtype=np.float64)
    if m.shape not in ((4, 4), (3, 4)) or not np.all(np.isfinite(m)):
        raise SceneError(f"a camera-to-world matrix must be 4x4 finite numbers, got {m.shape}")
    eye = m[:3, 3]
    back, up = m[:3, 2], m[:3, 1]
    nb = np.linalg.norm(back)
    if not nb > 0:
        raise SceneError("the camera-to-world matrix has a zero third (back) column")
    target = eye - distance * back / nb
    kw: dict = {"fov": fov} if fov is not None else {}
    if fx is not None or fy is not None or cx is not None or cy is not None:
        kw = {"fov": fov, "fx": fx, "fy": fy, "cx": cx, "cy": cy}
    if height is not None:
        kw = {"projection": "orthographic", "height": height}
    return Camera(eye=tuple(eye), target=tuple(target), up=tuple(up), **kw)


def rotation_between(a: Camera, b: Camera) -> np.ndarray:
    """(3, 3) rotation taking camera ``a``'s axes onto camera ``b``'s: what lights that
    move with the camera undergo from one view to the next."""
    return camera_to_world(b)[:3, :3] @ camera_to_world(a)[:3, :3].T


def sphere_eyes(
    camera: Camera,
    n: int,
    elevation: tuple[float, float] = (-90.0, 90.0),
    views: Sequence[int] | np.ndarray | None = None,
) -> np.ndarray:
    """(n, 3) eyes spread evenly over the sphere (or a band of it) around ``camera``'s
    target, at its distance (the cameras of :func:`sphere_views` look from them); only the
    eyes of the indices ``views`` (each computed alone, the same floats) when given.

    The eyes lie on a Fibonacci lattice (the golden-angle spiral, equal area per view)
    between the elevations ``elevation = (lo, hi)`` in degrees above the plane across the
    camera's up axis; azimuth 0 is the camera's own direction from the target. Elevations
    of exactly +-90 are never reached (each view sits at the centre of its band), so the
    view direction is never parallel to up.

    Raises
    ------
    SceneError
        ``n < 1`` or a band outside [-90, 90] or empty.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise SceneError(f"--views {n!r} must be a whole number of views >= 1")
    lo, hi = (float(x) for x in elevation)
    if not -90.0 <= lo <= hi <= 90.0:
        raise SceneError(
            f"--elevation-band {lo:g},{hi:g} must satisfy -90 <= low <= high <= 90 degrees"
        )
    target = np.asarray(camera.target, dtype=np.float64)
    up = np.asarray(camera.up, dtype=np.float64)
    up = up / np.linalg.norm(up)
    v = np.asarray(camera.eye, dtype=np.float64) - target
    dist = float(np.linalg.norm(v))
    x = v - np.dot(v, up) * up
    if np.linalg.norm(x) < 1e-9 * dist:  # looking along up: any horizontal direction
        x = cross3(up, [1.0, 0.0, 0.0])
        if np.linalg.norm(x) < 1e-6:
            x = cross3(up, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = cross3(up, x)
    # the views asked for (default all n); each eye depends on its own index only
    k = np.arange(n, dtype=np.float64) if views is None else np.asarray(views, np.float64)
    s0, s1 = math.sin(math.radians(lo)), math.sin(math.radians(hi))
    s = s0 + (k + 0.5) / n * (s1 - s0)  # sin(elevation): equal steps = equal areas
    c = np.sqrt(np.clip(1.0 - s * s, 0.0, 1.0))
    phi = k * math.pi * (3.0 - math.sqrt(5.0))  # the golden angle
    dirs = c[:, None] * (np.cos(phi)[:, None] * x + np.sin(phi)[:, None] * y) + s[:, None] * up
    return target + dist * dirs


def sphere_views(
    camera: Camera, n: int, elevation: tuple[float, float] = (-90.0, 90.0)
) -> list[Camera]:
    """``n`` cameras spread evenly over the sphere (or a band of it) around ``camera``'s
    target, at its distance, looking at the target, with its up vector (the eyes of
    :func:`sphere_eyes`)."""
    eyes = sphere_eyes(camera, n, elevation)
    return [replace(camera, eye=vec3(e)) for e in eyes]


def sphere_view(camera: Camera, n: int, elevation: tuple[float, float], k: int) -> Camera:
    """View ``k`` of :func:`sphere_views` alone (a batch job makes one camera, not n)."""
    (eye,) = sphere_eyes(camera, n, elevation, views=[k])
    return replace(camera, eye=vec3(eye))
