"""A batch's depth encoding, settled before the first view renders.

A 16-bit depth PNG holds ``round(depth x scale)`` up to 65535. Whether a batch's depths fit
is known before anything renders: no surface point is farther from a camera than the
scene's bounding sphere reaches, so the largest z-depth of a view is at most
``(c - eye) . forward + r`` and its largest ray length ``|c - eye| + r`` (centre c,
radius r). :func:`settle_depth_scale` takes the largest over every view of the batch and
either refuses a ``--depth-scale`` that cannot hold it (naming the scale that would) or,
for ``--depth-scale auto``, picks the largest round scale that holds it. The scale goes to
transforms.json as nerfstudio's ``depth_unit_scale_factor`` (its inverse: world units per
PNG step).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from glshade.errors import GlshadeError, SceneError
from glshade.tools.batch.scenes import build_scene, load_source

#: The largest value of a 16-bit PNG.
PNG16_TOP = 65535
#: ``Job.depth_scale`` of ``--depth-scale auto`` until it is settled.
AUTO = "auto"


def png_depths(job) -> tuple[str, ...]:
    """The outputs of ``job`` that are written as a scaled 16-bit PNG (depth, distance)."""
    from glshade.imaging.outputs_io import files

    if job.source.kind == "invalid":
        return ()
    try:
        plan = files(job.output, job.outputs)
    except SceneError:
        return ()
    return tuple(n for n in ("depth", "distance") if plan.get(n, (None, ""))[1] == "png16")


def farthest(scene, names: Sequence[str]) -> float:
    """The largest value any pixel of ``names`` ("depth": z-depth, "distance": ray length)
    can take in a render of ``scene``: the bounding sphere's far side from its camera."""
    from glshade.scene import camera as camera_mod

    centre, radius = camera_mod.bounding_sphere(scene.bounds, scene.points)
    cam = scene.camera
    if cam is None:
        w, h = scene.render.size
        cam = camera_mod.auto_camera(scene.bounds, w / h, points=scene.points)
    v = centre - np.asarray(cam.eye, dtype=np.float64)
    top = float(np.dot(v, cam.forward)) + radius
    if "distance" in names and not cam.orthographic:
        top = max(top, float(np.linalg.norm(v)) + radius)
    return max(top, 0.0)


def round_scale(limit: float) -> float:
    """The largest number of the form d x 10^k (d = 1, 2 or 5) not above ``limit``."""
    k = math.floor(math.log10(limit))
    for d in (5.0, 2.0, 1.0):
        if d * 10.0**k <= limit:
            return d * 10.0**k
    return 10.0 ** (k - 1) * 5.0  # pragma: no cover - limit just below a power of ten


def settle_depth_scale(jobs: Sequence) -> list:
    """``jobs`` with their depth scale settled: checked against the batch's depth range, or
    chosen from it (``auto``).

    Raises
    ------
    SceneError
        A given ``--depth-scale`` at which the farthest depth of some view would pass
        65535: the message names the farthest depth and the largest scale that fits.
    """

    wanted = [(j, png_depths(j)) for j in jobs]
    wanted = [(j, names) for j, names in wanted if names]
    auto = [j for j in jobs if j.depth_scale == AUTO]
    if not wanted:
        # nothing is written as a scaled PNG: any number will do for the .npy files
        return [replace(j, depth_scale=1000.0) if j.depth_scale == AUTO else j for j in jobs]
    bases: dict = {}
    top, where = 0.0, None
    for j, names in wanted:
        key = (j.source.kind, j.source.path, j.source.builtin, j.source.params)
        if key not in bases:
            try:
                bases[key] = load_source(j.source)
            except GlshadeError:  # the job reports its own failure when it runs
                bases[key] = None
        if bases[key] is None:
            continue
        try:
            far = farthest(build_scene(j, bases[key]), names)
        except GlshadeError:
            continue
        if far > top:
            top, where = far, j
    if where is None:
        return list(jobs)
    fit = PNG16_TOP / top if top > 0 else 1e6
    if auto:
        scale = round_scale(fit)
        return [replace(j, depth_scale=scale) if j.depth_scale == AUTO else j for j in jobs]
    for j, _ in wanted:
        if top * j.depth_scale > PNG16_TOP:
            raise SceneError(
                f"--depth-scale {j.depth_scale:g}: the depths of this batch reach "
                f"{top:.6g} (the scene's bounding sphere seen from {where.output}), "
                f"{top * j.depth_scale:.0f} in a 16-bit PNG whose top is {PNG16_TOP}; use "
                f"--depth-scale {round_scale(fit):g} (or up to {fit:.6g}), --depth-scale auto, "
                "or depth:npy"
            )
    return list(jobs)
