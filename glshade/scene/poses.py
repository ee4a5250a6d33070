"""Camera poses in ``transforms.json`` (the instant-ngp / nerfstudio convention, SPEC §7).

A file holds the intrinsics ``fl_x, fl_y, cx, cy, w, h`` (pixels; at the top level when
every frame shares them, else in each frame) and ``frames``, each with ``file_path`` (the
colour image, relative to the file's folder) and ``transform_matrix``: the 4x4
camera-to-world matrix in OpenGL camera axes (x right, y up, looking down -z). Frames
glshade writes also carry ``depth_file_path``, ``normal_file_path``, ``id_file_path``, ...
for the other outputs, and a ``glshade`` block with the exact camera (eye, target, up, fov
or height) and lights, so that re-rendering the file reproduces the images bit for bit: a
camera rebuilt from the matrix and ``fl_y`` alone can differ from the original in the last
bits of the view matrix.

A file written elsewhere needs only the standard fields: the camera is rebuilt from
``transform_matrix`` and the vertical field of view ``2 atan(h / (2 fl_y))`` (or
``camera_angle_y`` / ``camera_angle_x``). glshade's cameras have square pixels and a
centred principal point; a file whose ``fl_x, fl_y, cx, cy`` say otherwise is refused
rather than rendered with a shifted image. An orthographic camera writes ``fl_x = fl_y``
as pixels per world unit (and ``glshade.camera.height``); no NeRF tool reads that model.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from glshade.errors import GlshadeError, SceneError
from glshade.files import read_regular_file
from glshade.scene.camera import camera_from_matrix, camera_to_world
from glshade.scene.model import Camera, Light

TRANSFORMS = "transforms.json"
INTRINSICS = ("fl_x", "fl_y", "cx", "cy", "w", "h")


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
    """

    camera: Camera
    size: tuple[int, int]
    file_path: str | None = None
    lights: tuple[Light, ...] | None = None
    extra: dict = field(default_factory=dict)
    samples: int | None = None


def intrinsics(camera: Camera, size: tuple[int, int]) -> dict:
    """``fl_x, fl_y, cx, cy, w, h`` (and ``camera_angle_x``) of a camera at ``size``.

    Perspective: ``fl_y = (h / 2) / tan(fov / 2)`` and ``fl_x = fl_y`` (the horizontal
    extent is the aspect ratio times the vertical one, so pixels are square); the principal
    point is the image centre. Orthographic: ``fl_x = fl_y = h / height``.
    """
    w, h = int(size[0]), int(size[1])
    if camera.orthographic:
        fl = h / camera.height
    else:
        fl = (h / 2.0) / math.tan(math.radians(camera.fov) / 2.0)
    out = {"fl_x": fl, "fl_y": fl, "cx": w / 2.0, "cy": h / 2.0, "w": w, "h": h}
    if not camera.orthographic:
        out["camera_angle_x"] = 2.0 * math.atan(w / (2.0 * fl))
    return out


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
    file_path: str,
    *,
    lights: Sequence[Light] | None = None,
    paths: dict[str, str] | None = None,
    extra: dict | None = None,
) -> dict:
    """One ``frames[]`` entry: intrinsics, ``file_path``, ``transform_matrix``, the other
    outputs' ``<name>_file_path`` and the exact camera and lights under ``glshade``."""
    rec = intrinsics(camera, size)
    rec["file_path"] = file_path
    for name, path in (paths or {}).items():
        rec[f"{name}_file_path"] = path
    rec["transform_matrix"] = camera_to_world(camera).tolist()
    cam = {k: v for k, v in asdict(camera).items() if v is not None}
    cam.pop("height" if not camera.orthographic else "fov")
    block: dict = {"camera": cam}
    if lights is not None:
        block["lights"] = [_light_record(li) for li in lights]
    if extra:
        block.update(extra)
    rec["glshade"] = block
    return rec


def transforms(frames: Sequence[dict]) -> dict:
    """The file's content: each intrinsic that all frames share lifted to the top level
    (and removed from the frames; nerfstudio reads a frame's own value first), and the
    frames."""
    frames = [dict(f) for f in frames]
    shared = {}
    for key in (*INTRINSICS, "camera_angle_x"):
        values = [f.get(key) for f in frames]
        if frames and values[0] is not None and all(v == values[0] for v in values):
            shared[key] = values[0]
            for f in frames:
                del f[key]
    return {**shared, "frames": frames}


def write_transforms(path: str | os.PathLike, frames: Sequence[dict]) -> Path:
    """Write ``transforms.json`` atomically (a temporary file renamed into place)."""
    path = Path(path)
    text = json.dumps(transforms(frames), indent=2) + "\n"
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


def _pose_camera(where: str, frame: dict, top: dict, size: tuple[int, int]) -> Camera:
    block = frame.get("glshade")
    if isinstance(block, dict) and isinstance(block.get("camera"), dict):
        try:
            cam = dict(block["camera"])
            for k in ("eye", "target", "up"):
                if k in cam:
                    cam[k] = tuple(cam[k])
            return Camera(**cam)
        except (TypeError, SceneError) as exc:
            raise PosesError(f"{where}.glshade.camera: {exc}") from None
    matrix = _field(where, frame, {}, "transform_matrix")
    try:
        m = np.asarray(matrix, dtype=np.float64)
    except (TypeError, ValueError):
        raise PosesError(f"{where}.transform_matrix must be a 4x4 list of numbers") from None
    if m.shape != (4, 4):
        raise PosesError(f"{where}.transform_matrix must be 4x4, not shape {m.shape}")
    w, h = size
    if any(k in frame or k in top for k in ("fl_y", "fl_x")):
        fl_y = _number(
            f"{where}.fl_y",
            frame.get("fl_y", top.get("fl_y", frame.get("fl_x", top.get("fl_x")))),
            True,
        )
        fl_x = _number(f"{where}.fl_x", frame.get("fl_x", top.get("fl_x", fl_y)), True)
        if abs(fl_x - fl_y) > 1e-6 * fl_y:
            raise PosesError(
                f"{where}: fl_x = {fl_x:g} and fl_y = {fl_y:g} differ; glshade renders "
                "square pixels"
            )
        for key, centre in (("cx", w / 2.0), ("cy", h / 2.0)):
            if key in frame or key in top:
                c = _number(f"{where}.{key}", _field(where, frame, top, key))
                if abs(c - centre) > 1e-3:
                    raise PosesError(
                        f"{where}: {key} = {c:g} is not the image centre {centre:g}; "
                        "glshade renders a centred principal point"
                    )
        fov = math.degrees(2.0 * math.atan(h / (2.0 * fl_y)))
    elif "camera_angle_y" in frame or "camera_angle_y" in top:
        fov = math.degrees(
            _number(f"{where}.camera_angle_y", _field(where, frame, top, "camera_angle_y"), True)
        )
    elif "camera_angle_x" in frame or "camera_angle_x" in top:
        ax = _number(f"{where}.camera_angle_x", _field(where, frame, top, "camera_angle_x"), True)
        fov = math.degrees(2.0 * math.atan(math.tan(ax / 2.0) * h / w))
    else:
        raise PosesError(
            f"{where} lacks the focal length: give fl_y (pixels), camera_angle_y or "
            "camera_angle_x (radians)"
        )
    try:
        return camera_from_matrix(m, fov=fov)
    except SceneError as exc:
        raise PosesError(f"{where}.transform_matrix: {exc}") from None


def _pose_lights(where: str, frame: dict) -> tuple[Light, ...] | None:
    block = frame.get("glshade")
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
    poses = []
    for i, frame in enumerate(frames):
        where = f"--poses {path}: frames[{i}]"
        if not isinstance(frame, dict):
            raise PosesError(f"{where} must be an object")
        size = []
        for key in ("w", "h"):
            v = _field(where, frame, top, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or v < 1 or v != int(v):
                raise PosesError(f"{where}.{key} = {v!r} must be a whole number of pixels >= 1")
            size.append(int(v))
        size = (size[0], size[1])
        camera = _pose_camera(where, frame, top, size)
        fp = frame.get("file_path")
        extra = {k: v for k, v in frame.items() if k.endswith("_file_path")}
        block = frame.get("glshade") if isinstance(frame.get("glshade"), dict) else {}
        samples = block.get("samples")
        if samples is not None and (
            isinstance(samples, bool) or not isinstance(samples, int) or samples < 0
        ):
            raise PosesError(f"{where}.glshade.samples = {samples!r} must be a whole number >= 0")
        fp = fp if isinstance(fp, str) else None
        poses.append(Pose(camera, size, fp, _pose_lights(where, frame), extra, samples))
    return poses
