"""The camera of a scene (SPEC §4, §8): a frozen dataclass, perspective (a field of view or
a calibration) or orthographic, that validates its own values. The camera maths (frames,
projections, poses) are in :mod:`glshade.scene.camera`."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from glshade.errors import SceneError
from glshade.numeric import cross3, unit
from glshade.scene.validate import _choice, _number, _vector

PROJECTIONS = ("perspective", "orthographic")


#: The calibration fields of a :class:`Camera` (pixels at the render size).
INTRINSICS = ("fx", "fy", "cx", "cy")


@dataclass(frozen=True)
class Camera:
    """A look-at camera: perspective with ``fov`` (degrees, vertical; 40 when nothing
    else is given) or with a calibration ``fx, fy, cx, cy``, or orthographic with
    ``height`` (world units).

    The calibration is in pixels of the render size: x right, y down, measured from the
    image's top-left corner, so the pixel of row i and column j has its centre at
    (j + 0.5, i + 0.5) and ``cx = w / 2`` is the middle of the image (nerfstudio's reading;
    :func:`glshade.scene.poses.from_opencv` converts OpenCV's integer-centred pixels). A
    point at camera coordinates (x, y, z) (x right, y down, z forward) lands at
    ``(fx x / z + cx, fy y / z + cy)``. ``fov`` and the calibration exclude each other;
    with a calibration ``fov`` is None.

    A scene with ``camera=None`` is framed automatically instead (a perspective camera on
    the +z axis of the scene's bounding sphere, fov 40°).

    Parameters
    ----------
    projection : {"perspective", "orthographic"}
    eye, target : (3,) float
        Where the camera is and what it looks at; they must differ.
    up : (3,) float
        Any vector across the view direction (not parallel to it).
    fov : float or None
        Perspective: the vertical field of view in degrees, in (0, 179]; 40 unless a
        calibration is given.
    height : float
        Orthographic: the vertical extent of the view in world units, > 0.
    fx, fy, cx, cy : float or None
        Perspective: the calibration, in pixels of the render size (all four or none).
    near, far : float or None
        Clip planes, > 0 with ``far > near``; None takes them from the scene's bounding
        sphere. A ``near`` in front of the whole scene is moved up to it; one that clips
        the scene must keep ``near / far >= 1e-5``.

    Raises
    ------
    SceneError
        An unknown projection, a value out of range, ``eye == target``, a zero ``up`` or
        one parallel to the view, naming the key (``camera.up``).

    Examples
    --------
    >>> import glshade
    >>> camera = glshade.Camera("perspective", eye=(3, 1, 3), target=(0, 0, 0), fov=30)
    >>> camera.forward  # unit, from the eye towards the target
    array([-0.6882472 , -0.22941573, -0.6882472 ])
    >>> glshade.Camera("orthographic", height=2.3).orthographic
    True
    >>> glshade.Camera(up=(0, 0, 1))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: camera.up = [0.0, 0.0, 1.0] is parallel to the view direction ...
    """

    projection: str = "perspective"
    eye: tuple[float, float, float] = (0.0, 0.0, 4.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float | None = None
    height: float = 2.5
    near: float | None = None
    far: float | None = None
    fx: float | None = None
    fy: float | None = None
    cx: float | None = None
    cy: float | None = None

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "projection", _choice("camera.projection", self.projection, PROJECTIONS))
        s(self, "eye", _vector("camera.eye", self.eye, 3))
        s(self, "target", _vector("camera.target", self.target, 3))
        s(self, "up", _vector("camera.up", self.up, 3))
        given = [k for k in INTRINSICS if getattr(self, k) is not None]
        if given:
            if len(given) < 4:
                missing = ", ".join(k for k in INTRINSICS if k not in given)
                raise SceneError(
                    f"camera.{given[0]} needs all of fx, fy, cx, cy (pixels at the render "
                    f"size); {missing} missing"
                )
            if self.projection != "perspective":
                raise SceneError(
                    "camera.fx, fy, cx, cy describe a perspective camera; remove them or "
                    'use projection = "perspective"'
                )
            if self.fov is not None:
                raise SceneError(
                    f"camera.fov = {self.fov!r} and camera.fx, fy, cx, cy exclude each other; "
                    "give the field of view or the calibration"
                )
            for k in ("fx", "fy"):
                s(self, k, _number(f"camera.{k}", getattr(self, k), 0.0, lo_open=True))
            for k in ("cx", "cy"):
                s(self, k, _number(f"camera.{k}", getattr(self, k)))
        else:
            fov = 40.0 if self.fov is None else self.fov
            s(self, "fov", _number("camera.fov", fov, 0.0, 179.0, lo_open=True))
        s(self, "height", _number("camera.height", self.height, 0.0, lo_open=True))
        if self.near is not None:
            s(self, "near", _number("camera.near", self.near, 0.0, lo_open=True))
        if self.far is not None:
            s(self, "far", _number("camera.far", self.far, 0.0, lo_open=True))
        if self.near is not None and self.far is not None and not self.far > self.near:
            raise SceneError(f"camera.far = {self.far} must be greater than near = {self.near}")
        fwd = self.forward
        if not np.any(fwd):
            raise SceneError(
                f"camera.eye = {list(self.eye)} equals camera.target; "
                "the camera needs a direction to look in"
            )
        up = unit(np.asarray(self.up))
        if not np.any(up):
            raise SceneError(f"camera.up = {list(self.up)} has zero length; use e.g. [0, 1, 0]")
        # both unit: |f × u| is the sine of their angle, the same at every scale
        if not np.linalg.norm(cross3(fwd, up)) > 1e-12:
            raise SceneError(
                f"camera.up = {list(self.up)} is parallel to the view direction "
                f"{fwd.tolist()}; choose an up vector across it"
            )

    @cached_property
    def forward(self) -> np.ndarray:
        """(3,) float64 unit viewing direction, eye towards target (0 when they are equal);
        formed after scaling both points by their max-abs, so that it has a direction at
        any finite scale (1e200 and 1e-300 included). Computed once (read-only)."""
        e = np.asarray(self.eye, dtype=np.float64)
        t = np.asarray(self.target, dtype=np.float64)
        big = max(float(np.abs(e).max()), float(np.abs(t).max()))
        f = np.zeros(3) if big == 0.0 else unit(t / big - e / big)
        f.setflags(write=False)
        return f

    @property
    def orthographic(self) -> bool:
        return self.projection == "orthographic"

    @property
    def calibrated(self) -> bool:
        """Whether the camera is given by ``fx, fy, cx, cy`` (else ``fov`` or ``height``)."""
        return self.fx is not None
