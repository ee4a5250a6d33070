"""The camera options of ``glshade render`` (and ``compare``): ``--eye --target --up
--fov --ortho HEIGHT --intrinsics FX,FY,CX,CY``.

Each option replaces one field of the scene's camera — the scene file's ``[camera]``, or
the auto-framed camera when it has none (so ``--eye 0,3,3`` alone still looks at the
scene's centre and ``--fov 20`` alone zooms in from where auto-framing put the eye).
``--fov`` makes the camera perspective, ``--ortho HEIGHT`` orthographic with that vertical
extent in world units, ``--intrinsics`` perspective with a calibration in pixels of the
render size (SPEC §8: x right, y down from the top-left corner, ``cx = w / 2`` the
middle); any two of the three are an error.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from glshade.errors import SceneError


def parse_vector(text: str) -> tuple[float, float, float]:
    """``X,Y,Z`` -> a 3-tuple of floats."""
    try:
        xyz = tuple(float(v) for v in text.split(","))
    except ValueError:
        xyz = ()
    if len(xyz) != 3:
        raise argparse.ArgumentTypeError(f"{text!r} must be three numbers X,Y,Z, e.g. 0,1,4")
    return xyz


def parse_intrinsics(text: str) -> tuple[float, float, float, float]:
    """``FX,FY,CX,CY`` -> a 4-tuple of floats (pixels)."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 4:
        raise argparse.ArgumentTypeError(
            f"{text!r} must be four numbers FX,FY,CX,CY in pixels, e.g. 500,500,320,240"
        )
    return values


def add_intrinsics_argument(parser) -> None:
    """``--intrinsics FX,FY,CX,CY`` (render, compare and batch)."""
    parser.add_argument(
        "--intrinsics",
        type=parse_intrinsics,
        metavar="FX,FY,CX,CY",
        help="perspective camera from a calibration, pixels at the render size (cx = w/2 "
        "is the image's middle; OpenCV's K[0][2] + 0.5)",
    )


def with_intrinsics(cam, values):
    """``cam`` with the calibration ``values`` = (fx, fy, cx, cy) (perspective, no fov)."""
    fx, fy, cx, cy = values
    try:
        return replace(cam, projection="perspective", fov=None, fx=fx, fy=fy, cx=cx, cy=cy)
    except SceneError as exc:
        raise SceneError(f"--intrinsics: {exc}") from None


def add_camera_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the camera options to a sub-command's parser."""
    g = parser.add_argument_group("camera (each replaces one field; default: the scene's)")
    g.add_argument("--eye", type=parse_vector, metavar="X,Y,Z", help="camera position")
    g.add_argument("--target", type=parse_vector, metavar="X,Y,Z", help="point looked at")
    g.add_argument("--up", type=parse_vector, metavar="X,Y,Z", help="up direction")
    g.add_argument("--fov", type=float, metavar="DEG", help="perspective, vertical field of view")
    g.add_argument(
        "--ortho", type=float, metavar="HEIGHT", help="orthographic, vertical extent (world units)"
    )
    add_intrinsics_argument(g)


def apply_camera_options(args: argparse.Namespace, scene):
    """The scene with the camera options applied (unchanged when none is given).

    Raises
    ------
    SceneError
        ``--fov`` with ``--ortho``, or a camera the options make invalid (eye on the
        target, up along the view, a field of view outside (0, 179)).
    """
    from glshade.scene import camera as camera_mod

    given = {
        k: getattr(args, k, None)
        for k in ("eye", "target", "up", "fov", "ortho", "intrinsics")
        if getattr(args, k, None) is not None
    }
    if not given:
        return scene
    kinds = {"fov": "perspective", "ortho": "orthographic", "intrinsics": "calibrated"}
    lenses = [f"--{k} ({v})" for k, v in kinds.items() if k in given]
    if len(lenses) > 1:
        raise SceneError(f"{' and '.join(lenses)} exclude each other; give one lens")
    cam = scene.camera
    if cam is None:
        w, h = scene.render.size
        cam = camera_mod.auto_camera(scene.bounds, w / h, points=scene.points)
    changes: dict = {k: given[k] for k in ("eye", "target", "up") if k in given}
    no_calibration = {"fx": None, "fy": None, "cx": None, "cy": None}
    if "fov" in given:
        changes.update(projection="perspective", fov=given["fov"], **no_calibration)
    if "ortho" in given:
        changes.update(projection="orthographic", height=given["ortho"], **no_calibration)
    if "intrinsics" in given:
        fx, fy, cx, cy = args.intrinsics
        changes.update(projection="perspective", fov=None, fx=fx, fy=fy, cx=cx, cy=cy)
    try:
        cam = replace(cam, **changes)
    except SceneError as exc:
        raise SceneError(f"camera options: {exc}") from None
    return replace(scene, camera=cam)
