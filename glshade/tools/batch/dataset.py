"""A batch run with views as a dataset: each view's pose in the manifest, and the run's
``transforms.json`` (:mod:`glshade.scene.poses`) beside the images.

The worker that renders a view puts its ``transforms.json`` frame (intrinsics, ``file_path``
relative to the output folder, ``transform_matrix``, the exact camera and lights) into the
view's manifest record under ``frame``. After the run the parent writes ``transforms.json``
into the output folder from the last ``ok`` record of every planned view, in plan order, so
a resumed run lists the views of earlier runs too. A view that failed is left out.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

from glshade.scene.poses import TRANSFORMS, frame_record, write_transforms


def pose_record(job, scene, result) -> dict:
    """The ``frames[]`` entry of a rendered view (``job.view`` set)."""
    from glshade.imaging.outputs_io import files

    folder = Path(job.output).parent
    paths = {
        name: os.path.relpath(path, folder)
        for name, (path, _) in files(job.output, job.outputs).items()
        if name != "color"
    }
    return frame_record(
        result.frame.camera,
        scene.render.size,
        os.path.relpath(job.output, folder),
        lights=scene.lights,
        paths=paths,
        extra={
            "input": job.source.spec,
            "method": scene.render.method,
            "samples": scene.render.samples,
        },
    )


def write_poses(jobs: Sequence, manifest: str | os.PathLike) -> str | None:
    """Write ``transforms.json`` for the views among ``jobs``; its path, or None when the
    run has no views (or none rendered)."""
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
    frames = [
        last[j.output]["frame"]
        for j in views
        if last.get(j.output, {}).get("status") == "ok" and "frame" in last[j.output]
    ]
    if not frames:
        return None
    return str(write_transforms(Path(views[0].output).parent / TRANSFORMS, frames))
