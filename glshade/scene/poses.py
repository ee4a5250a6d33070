"""Camera poses in ``transforms.json`` (the instant-ngp / nerfstudio convention, SPEC §7),
and the conversion to and from OpenCV's camera convention (SPEC §8).

A file holds the intrinsics ``fl_x, fl_y, cx, cy, w, h`` (pixels; at the top level when
every frame shares them, else in each frame) and ``frames``, each with ``file_path`` (the
colour image, relative to the file's folder) and ``transform_matrix``: the 4x4
camera-to-world matrix in OpenGL camera axes (x right, y up, looking down -z). Frames
glshade writes also carry ``depth_file_path``, ``normal_file_path``, ``mask_path``, ...
for the other outputs, and a ``glshade`` block with the exact camera (eye, target, up,
fov, height or fx, fy, cx, cy) and lights, so that re-rendering the file reproduces the
images bit for bit: a camera rebuilt from the matrix alone can differ from the original in
the last bits of the view matrix. The block is used only while it agrees with the
frame's ``transform_matrix`` and intrinsics; a frame edited since is read from those.

``cx, cy`` are measured from the image's top-left corner with pixel centres at half
integers (pixel (row i, column j) spans [j, j + 1] x [i, i + 1]; ``cx = w / 2`` is the
middle), as nerfstudio reads them. A frame with ``fl_x != fl_y`` or an off-centre
principal point is rendered with exactly those numbers (a calibrated
:class:`~glshade.scene.model.Camera`); square pixels and a centred point give a ``fov``
camera. An orthographic camera writes ``fl_x = fl_y`` as pixels per world unit (and
``glshade.camera.height``); no NeRF tool reads that model.

OpenCV puts pixel centres at integers and its camera looks down +z with y down:
:func:`from_opencv` and :func:`to_opencv` convert, moving the principal point by half a
pixel (``cx = K[0, 2] + 0.5``).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from glshade.errors import GlshadeError, SceneError
from glshade.files import read_regular_file
from glshade.scene.camera import (
    calibration,
    camera_from_matrix,
    camera_to_world,
    field_of_view,
    vec3,
)
from glshade.scene.model import Camera, Light

TRANSFORMS = "transforms.json"
INTRINSICS = ("fl_x", "fl_y", "cx", "cy", "w", "h")
#: Keys glshade reads (or writes) in a frame or at the top level; any other is carried over.
KNOWN: tuple[str, ...] = (
    *INTRINSICS,
    "camera_angle_x",
    "camera_angle_y",
    "transform_matrix",
    "file_path",
)
KNOWN += ("frames", "glshade", "mask_path", "depth_unit_scale_factor")
#: Lens distortion, which glshade does not render: not carried over.
DISTORTION = ("k1", "k2", "k3", "k4", "p1", "p2")


class PosesError(SceneError):
    """A poses file cannot be read: not JSON, or a field missing or wrong."""


@dataclass(frozen=True)
class Pose:
    """One view of a poses file.

    Attributes
    ----------
    camera : Camera
    size : (int, int)
        Image width and height in pixels.
    file_path : str or None
        The frame's ``file_path`` as written (relative to the file's folder).
    lights : tuple of Light, or None
        The lights of the frame when the file recorded them (glshade writes them).
    extra : dict
        The frame's other ``*_file_path`` entries (depth, normal, id, ...).
    samples : int or None
        The MSAA samples the frame was rendered with, when recorded.
    frame_keys : dict
        The frame's keys glshade does not read (e.g. ``colmap_im_id``), carried over into a
        transforms.json written from this pose.
    file_keys : dict
        The same for the file's top level (e.g. ``aabb_scale``, ``camera_model``; the same
        dict for every pose of one file). Distortion coefficients are left out: glshade
        renders none.
    """

    camera: Camera
    size: tuple[int, int]
    file_path: str | None = None
    lights: tuple[Light, ...] | None = None
    extra: dict = field(default_factory=dict)
    samples: int | None = None
    frame_keys: dict = field(default_factory=dict)
    file_keys: dict = field(default_factory=dict)


def intrinsics(camera: Camera, size: tuple[int, int]) -> dict:
    """``fl_x, fl_y, cx, cy, w, h`` (and ``camera_angle_x``) of a camera at ``size``.

    Perspective: ``fl_y = (h / 2) / tan(fov / 2)`` and ``fl_x = fl_y`` (the horizontal
    extent is the aspect ratio times the vertical one, so pixels are square); the principal
    point is the image centre. Orthographic: ``fl_x = fl_y = h / height``.
    """
    w, h = int(size[0]), int(size[1])
    if camera.calibrated:
        fx, fy, cx, cy = calibration(camera)
        out = {"fl_x": fx, "fl_y": fy, "cx": cx, "cy": cy}
        out.update(w=w, h=h, camera_angle_x=2.0 * math.atan(w / (2.0 * fx)))
        return out
    if camera.orthographic:
        fl = h / camera.height
    else:
        fl = (h / 2.0) / math.tan(math.radians(field_of_view(camera)) / 2.0)
    out = {"fl_x": fl, "fl_y": fl, "cx": w / 2.0, "cy": h / 2.0, "w": w, "h": h}
    if not camera.orthographic:
        out["camera_angle_x"] = 2.0 * math.atan(w / (2.0 * fl))
    return out


def _check_size(size: object) -> tuple[int, int]:
    try:
        if not isinstance(size, Iterable):
            raise TypeError(size)
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise SceneError(f"size = {size!r} must be (width, height) in pixels") from None
    if w < 1 or h < 1 or (w, h) != tuple(size):
        raise SceneError(f"size = {size!r} must be whole numbers of pixels >= 1")
    return w, h


#: OpenCV's camera axes (x right, y down, z forward) in OpenGL's (x right, y up, z back).
_FLIP = np.diag([1.0, -1.0, -1.0])


def from_opencv(K, R, t, size: tuple[int, int]) -> Camera:
    """The calibrated camera of an OpenCV pose.

    Parameters
    ----------
    K : (3, 3) array_like
        ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` in OpenCV's pixels, whose centres are at
        integers: the principal point becomes ``(cx + 0.5, cy + 0.5)`` in glshade's
        (SPEC §8). No skew.
    R : (3, 3) array_like
        World-to-camera rotation (``x_cam = R x_world + t``; camera x right, y down, z
        forward).
    t : (3,) array_like
        World-to-camera translation.
    size : (int, int)
        The image's width and height in pixels (the size the camera is rendered at).

    Returns
    -------
    Camera
        Perspective, ``fx, fy, cx, cy`` set, eye ``-R^T t``, looking along ``R``'s third
        row, up ``-R``'s second row.

    Raises
    ------
    SceneError
        A K with skew or not of that form, an R that is not a rotation, a bad size.
    """
    _check_size(size)
    k = np.asarray(K, dtype=np.float64)
    r = np.asarray(R, dtype=np.float64)
    tv = np.asarray(t, dtype=np.float64).reshape(-1)
    if k.shape != (3, 3) or not np.all(np.isfinite(k)):
        raise SceneError(f"K must be a 3x3 matrix of finite numbers, got shape {k.shape}")
    if k[0, 1] != 0.0 or k[1, 0] != 0.0 or k[2, 0] != 0.0 or k[2, 1] != 0.0 or k[2, 2] != 1.0:
        raise SceneError(
            f"K = {k.tolist()} must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)"
        )
    if (
        r.shape != (3, 3)
        or tv.shape != (3,)
        or not (np.isfinite(r).all() and np.isfinite(tv).all())
    ):
        raise SceneError("R must be a 3x3 rotation and t 3 numbers, all finite")
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
        raise SceneError("R is not a rotation (R R^T must be the identity, det R = 1)")
    eye = -r.T @ tv
    forward, up = r[2], -r[1]
    return Camera(
        eye=vec3(eye),
        target=vec3(eye + forward),
        up=vec3(up),
        fx=float(k[0, 0]),
        fy=float(k[1, 1]),
        cx=float(k[0, 2]) + 0.5,
        cy=float(k[1, 2]) + 0.5,
    )


def to_opencv(camera: Camera, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A perspective camera at ``size`` = (width, height) as OpenCV's ``(K, R, t)``.

    ``K`` (3, 3) float64 has OpenCV's integer pixel centres (``K[0, 2] = cx - 0.5``; a
    ``fov`` camera has ``fx = fy = (h / 2) / tan(fov / 2)`` and its centre at ``w / 2``);
    ``R`` (3, 3) and ``t`` (3,) float64 are world-to-camera with x right, y down, z
    forward, so that ``K (R X + t)`` projects a world point X. The inverse of
    :func:`from_opencv`.

    Raises
    ------
    SceneError
        An orthographic camera (OpenCV's pinhole model has no such camera).
    """
    w, h = _check_size(size)
    if camera.orthographic:
        raise SceneError("to_opencv: an orthographic camera has no pinhole matrix K")
    i = intrinsics(camera, (w, h))
    k = np.array([[i["fl_x"], 0.0, i["cx"] - 0.5], [0.0, i["fl_y"], i["cy"] - 0.5], [0, 0, 1.0]])
    c2w = camera_to_world(camera)
    r = _FLIP @ c2w[:3, :3].T
    t = -r @ c2w[:3, 3]
    return k, r, t


def _light_record(light: Light) -> dict:
    rec = asdict(light)
    if light.type != "spot":  # a spot light keeps both, and its cone
        rec.pop("position" if light.type == "directional" else "direction")
        for key in ("inner_angle", "outer_angle", "attenuation", "range"):
            rec.pop(key)
    elif light.range is None:
        rec.pop("range")
    return rec


def frame_record(
    camera: Camera,
    size: tuple[int, int],
    file_path: str | None,
    *,
    lights: Sequence[Light] | None = None,
    paths: dict[str, str] | None = None,
    extra: dict | None = None,
) -> dict:
    """One ``frames[]`` entry: intrinsics, ``file_path`` (the colour image; none without
    one), ``transform_matrix``, the other outputs' ``<name>_file_path`` (``mask_path`` for
    the mask, as nerfstudio names it) and the exact camera and lights under ``glshade``."""
    rec = intrinsics(camera, size)
    if file_path is not None:  # a dataset without colour images has none
        rec["file_path"] = file_path
    for name, path in (paths or {}).items():
        rec["mask_path" if name == "mask" else f"{name}_file_path"] = path
    rec["transform_matrix"] = camera_to_world(camera).tolist()
    cam = {k: v for k, v in asdict(camera).items() if v is not None}
    cam.pop("height" if not camera.orthographic else "fov", None)
    block: dict = {"camera": cam}
    if lights is not None:
        block["lights"] = [_light_record(li) for li in lights]
    if extra:
        block.update(extra)
    rec["glshade"] = block
    return rec


def transforms(frames: Sequence[dict], top: dict | None = None) -> dict:
    """The file's content: ``top`` (keys of the file to carry over, e.g. a poses file's
    ``aabb_scale``), each intrinsic that all frames share lifted to the top level (and
    removed from the frames; nerfstudio reads a frame's own value first), the lights when
    every frame has the same (world) lights, once, under the top-level ``glshade`` block,
    and the frames."""
    frames = [dict(f) for f in frames]
    shared: dict = {}
    for key in (*INTRINSICS, "camera_angle_x"):
        values = [f.get(key) for f in frames]
        if frames and values[0] is not None and all(v == values[0] for v in values):
            shared[key] = values[0]
            for f in frames:
                del f[key]
    blocks = [g if isinstance(g := f.get("glshade"), dict) else {} for f in frames]
    lights = [b.get("lights") for b in blocks]
    if frames and lights[0] is not None and all(li == lights[0] for li in lights):
        shared["glshade"] = {"lights": lights[0]}
        for f, b in zip(frames, blocks, strict=True):
            f["glshade"] = {k: v for k, v in b.items() if k != "lights"}
    out = {k: v for k, v in (top or {}).items() if k != "frames" and k not in shared}
    return {**out, **shared, "frames": frames}


def write_transforms(
    path: str | os.PathLike, frames: Sequence[dict], top: dict | None = None
) -> Path:
    """Write ``transforms.json`` atomically (a temporary file renamed into place); ``top``
    as :func:`transforms` takes it."""
    path = Path(path)
    text = json.dumps(transforms(frames, top), indent=2) + "\n"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
    except OSError as exc:
        raise GlshadeError(f"{path}: cannot write the poses file ({exc.strerror})") from None
    return path


def _number(where: str, value: object, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PosesError(f"{where} = {value!r} must be a number")
    x = float(value)
    if not math.isfinite(x) or (positive and not x > 0):
        raise PosesError(f"{where} = {value!r} must be a {'positive ' if positive else ''}number")
    return x


def _field(where: str, frame: dict, top: dict, key: str) -> object:
    if key in frame:
        return frame[key]
    if key in top:
        return top[key]
    raise PosesError(f"{where} lacks {key!r} (in the frame or at the top level)")


def _block_camera(where: str, frame: dict) -> Camera | None:
    """The exact camera of a glshade-written frame's ``glshade`` block, if it has one."""
    block = frame.get("glshade")
    if not (isinstance(block, dict) and isinstance(block.get("camera"), dict)):
        return None
    try:
        cam = dict(block["camera"])
        for k in ("eye", "target", "up"):
            if k in cam:
                cam[k] = tuple(cam[k])
        if any(k in cam for k in ("fx", "fy", "cx", "cy")):
            cam.setdefault("fov", None)
        return Camera(**cam)
    except (TypeError, SceneError) as exc:
        raise PosesError(f"{where}.glshade.camera: {exc}") from None


def _agrees(block: Camera, derived: Camera, m: np.ndarray, size: tuple[int, int]) -> bool:
    """Whether a frame's ``glshade`` camera is the one its standard fields describe (the
    same pose to 1e-9 of its scale, the same intrinsics to 1e-9): then it is used, exact."""
    if block.orthographic != derived.orthographic:
        return False
    c2w = camera_to_world(block)
    ref = camera_to_world(derived)
    scale = max(1.0, float(np.abs(m[:3, 3]).max()))
    if not np.allclose(c2w[:3, :3], ref[:3, :3], atol=1e-9):
        return False
    if not np.allclose(c2w[:3, 3], m[:3, 3], atol=1e-9 * scale, rtol=0.0):
        return False
    if derived.orthographic:
        return True
    a, b = intrinsics(block, size), intrinsics(derived, size)
    return all(math.isclose(a[k], b[k], rel_tol=1e-9, abs_tol=1e-9) for k in INTRINSICS[:4])


def _pose_camera(where: str, frame: dict, top: dict, size: tuple[int, int]) -> Camera:
    """A frame's camera: from ``transform_matrix`` and the intrinsics (the standard fields
    win), or the frame's exact ``glshade`` camera where it agrees with them."""
    block = _block_camera(where, frame)
    if "transform_matrix" not in frame and block is not None:
        return block
    matrix = _field(where, frame, {}, "transform_matrix")
    try:
        m = np.asarray(matrix, dtype=np.float64)
    except (TypeError, ValueError):
        raise PosesError(f"{where}.transform_matrix must be a 4x4 list of numbers") from None
    if m.shape != (4, 4):
        raise PosesError(f"{where}.transform_matrix must be 4x4, not shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise PosesError(f"{where}.transform_matrix holds a value that is not a finite number")
    w, h = size
    kw: dict = {}
    if block is not None and block.orthographic:
        kw = {"height": block.height}
    elif any(k in frame or k in top for k in ("fl_y", "fl_x")):
        fl_y = _number(
            f"{where}.fl_y",
            frame.get("fl_y", top.get("fl_y", frame.get("fl_x", top.get("fl_x")))),
            True,
        )
        fl_x = _number(f"{where}.fl_x", frame.get("fl_x", top.get("fl_x", fl_y)), True)
        centre = {}
        for key, mid in (("cx", w / 2.0), ("cy", h / 2.0)):
            given = key in frame or key in top
            centre[key] = (
                _number(f"{where}.{key}", _field(where, frame, top, key)) if given else mid
            )
        if fl_x == fl_y and centre["cx"] == w / 2.0 and centre["cy"] == h / 2.0:
            kw = {"fov": math.degrees(2.0 * math.atan(h / (2.0 * fl_y)))}
        else:
            kw = {"fov": None, "fx": fl_x, "fy": fl_y, **centre}
    elif "camera_angle_y" in frame or "camera_angle_y" in top:
        angle = _field(where, frame, top, "camera_angle_y")
        kw = {"fov": math.degrees(_number(f"{where}.camera_angle_y", angle, True))}
    elif "camera_angle_x" in frame or "camera_angle_x" in top:
        ax = _number(f"{where}.camera_angle_x", _field(where, frame, top, "camera_angle_x"), True)
        kw = {"fov": math.degrees(2.0 * math.atan(math.tan(ax / 2.0) * h / w))}
    else:
        raise PosesError(
            f"{where} lacks the focal length: give fl_y (pixels), camera_angle_y or "
            "camera_angle_x (radians)"
        )
    try:
        derived = camera_from_matrix(m, **kw)
    except SceneError as exc:
        raise PosesError(f"{where}: {exc}") from None
    if block is not None and _agrees(block, derived, m, size):
        return block
    return derived


def _pose_lights(where: str, frame: dict, top: dict) -> tuple[Light, ...] | None:
    """A frame's recorded lights: its own, else the file's (the top-level ``glshade``)."""
    block = frame.get("glshade")
    if not isinstance(block, dict) or "lights" not in block:
        block = top.get("glshade")
        where = where.split(": frames[")[0] + ": glshade"
    if not isinstance(block, dict) or "lights" not in block:
        return None
    try:
        out = []
        for rec in block["lights"]:
            rec = dict(rec)
            for k in ("direction", "position", "color"):
                if k in rec:
                    rec[k] = tuple(rec[k])
            out.append(Light(**rec))
        return tuple(out)
    except (TypeError, SceneError) as exc:
        raise PosesError(f"{where}.glshade.lights: {exc}") from None


def read_transforms(path: str | os.PathLike) -> list[Pose]:
    """The views of a ``transforms.json``, in file order.

    Raises
    ------
    PosesError
        The file is not valid JSON, has no ``frames`` list (or an empty one), or a frame
        lacks ``transform_matrix``, ``w``/``h`` or a focal length, or has values glshade
        cannot render (non-square pixels, an off-centre principal point).
    GlshadeError
        The file cannot be read.
    """
    path = Path(path)
    try:  # a regular file only: a FIFO or a device would block or never end
        text = read_regular_file(path, "poses file", PosesError).decode("utf-8")
    except PosesError as exc:
        raise PosesError(f"--poses {exc}") from None
    except UnicodeDecodeError as exc:
        raise PosesError(f"--poses {path}: cannot read it ({exc})") from None
    try:
        top = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PosesError(
            f"--poses {path}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from None
    if not isinstance(top, dict):
        raise PosesError(f"--poses {path}: the top level must be an object with 'frames'")
    frames = top.get("frames")
    if not isinstance(frames, list) or not frames:
        raise PosesError(f"--poses {path}: lacks a non-empty 'frames' list")
    file_keys = {k: v for k, v in top.items() if k not in KNOWN and k not in DISTORTION}
    poses = []
    for i, frame in enumerate(frames):
        where = f"--poses {path}: frames[{i}]"
        if not isinstance(frame, dict):
            raise PosesError(f"{where} must be an object")
        dims = []
        for key in ("w", "h"):
            v = _field(where, frame, top, key)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not math.isfinite(v)
                or v < 1
                or v != int(v)
            ):
                raise PosesError(f"{where}.{key} = {v!r} must be a whole number of pixels >= 1")
            dims.append(int(v))
        size = (dims[0], dims[1])
        camera = _pose_camera(where, frame, top, size)
        fp = frame.get("file_path")
        extra = {k: v for k, v in frame.items() if k.endswith("_file_path") or k == "mask_path"}
        g = frame.get("glshade")
        block = g if isinstance(g, dict) else {}
        samples = block.get("samples")
        if samples is not None and (
            isinstance(samples, bool) or not isinstance(samples, int) or samples < 0
        ):
            raise PosesError(f"{where}.glshade.samples = {samples!r} must be a whole number >= 0")
        fp = fp if isinstance(fp, str) else None
        keys = {k: v for k, v in frame.items() if k not in KNOWN and k not in extra}
        lights = _pose_lights(where, frame, top)
        poses.append(Pose(camera, size, fp, lights, extra, samples, keys, file_keys))
    return poses
