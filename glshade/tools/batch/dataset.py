"""A batch run with views as a dataset: each view's pose in the manifest, and the run's
``transforms.json`` (:mod:`glshade.scene.poses`) beside the images.

Every ``ok`` manifest record of a view carries its ``transforms.json`` frame under
``frame`` (intrinsics, ``file_path`` relative to the output folder when there is a colour
image, ``depth_file_path``, ``mask_path``, ... for the other outputs, ``transform_matrix``,
the exact camera and lights): the worker that renders the view puts it there, and the
runner builds it for an output it finds on disk or one written before a stop
(:class:`Frames`). After the run the parent writes ``transforms.json`` from the last ``ok``
record of every planned view, in plan order, so a resumed run lists the views of earlier
runs too; a view that failed is left out. The keys of a ``--poses`` file that glshade does
not read (``aabb_scale``, ``camera_model``, a frame's ``colmap_im_id``, ...) are carried
over, and a 16-bit depth PNG's scale is written as nerfstudio's ``depth_unit_scale_factor``
(metres per step for a scene in metres).
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

from glshade.errors import GlshadeError
from glshade.scene.poses import TRANSFORMS, frame_record, write_transforms
from glshade.tools.batch.scenes import build_scene, load_source


def pose_record(job, scene) -> dict:
    """The ``frames[]`` entry of a view (``job.view`` set) rendered from ``scene``."""
    folder = Path(job.output).parent
    plan = job.files
    paths = {
        name: os.path.relpath(path, folder) for name, (path, _) in plan.items() if name != "color"
    }
    colour = os.path.relpath(plan["color"][0], folder) if "color" in plan else None
    rec = frame_record(
        scene.camera,
        scene.render.size,
        colour,
        lights=scene.lights,
        paths=paths,
        extra={
            "input": job.source.spec,
            "method": scene.render.method,
            "samples": scene.render.samples,
        },
    )
    if job.pose is not None and job.pose.frame_keys:
        rec = {**job.pose.frame_keys, **rec}
    return rec


class Frames:
    """The frames of views rendered in another process or run, built here from their jobs
    (the scene of each input loaded once)."""

    def __init__(self) -> None:
        self._bases: dict = {}

    def of(self, job) -> dict | None:
        """The ``frames[]`` entry of ``job``'s view (None for a job without a view, or one
        whose input no longer loads)."""

        if job.view is None or job.source.kind == "invalid":
            return None
        src = job.source
        key = (src.kind, src.path, src.builtin, src.params)
        if key not in self._bases:
            try:
                self._bases[key] = load_source(src)
            except GlshadeError:
                self._bases[key] = None
        if self._bases[key] is None:
            return None
        try:
            return pose_record(job, build_scene(job, self._bases[key]))
        except GlshadeError:
            return None

    def add(self, rec: dict, job) -> dict:
        """``rec`` with its frame, when it is an ``ok`` record of a view that lacks one."""
        if rec.get("status") == "ok" and "frame" not in rec and job.view is not None:
            frame = self.of(job)
            if frame is not None:
                rec = {**rec, "frame": frame}
        return rec


def _top_keys(jobs: Sequence) -> dict:
    """Top-level keys of the written file: those a ``--poses`` file carried, and the
    16-bit depth PNGs' ``depth_unit_scale_factor``."""
    from glshade.tools.batch.depthrange import png_depths

    top: dict = {}
    for j in jobs:
        if j.pose is not None:
            top.update(j.pose.file_keys)
            break
    for j in jobs:
        if "depth" in png_depths(j) and isinstance(j.depth_scale, float):
            top["depth_unit_scale_factor"] = 1.0 / j.depth_scale
            break
    return top


def write_poses(
    jobs: Sequence, manifest: str | os.PathLike, frames: Frames | None = None
) -> str | None:
    """Write ``transforms.json`` for the views among ``jobs`` from the manifest's last
    ``ok`` record of each (a record without a frame gets one from ``frames``); its path, or
    None when the run has no views (or none rendered)."""
    views = [j for j in jobs if j.view is not None and j.source.kind != "invalid"]
    if not views:
        return None
    last: dict = {}
    if not os.path.isfile(manifest):  # /dev/null, a FIFO: nothing to read (or no end)
        return None
    try:
        with open(manifest, encoding="utf-8") as fh:
            for line in fh:
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:  # a line cut short by a crash
                    continue
                if isinstance(rec, dict) and rec.get("output"):
                    last[rec["output"]] = rec
    except FileNotFoundError:
        return None
    frames = frames or Frames()
    out = []
    for j in views:
        rec = last.get(j.output, {})
        if rec.get("status") != "ok":
            continue
        rec = frames.add(rec, j)
        if "frame" in rec:
            out.append(rec["frame"])
    if not out:
        return None
    folder = Path(views[0].output).parent
    return str(write_transforms(folder / TRANSFORMS, out, _top_keys(jobs)))
