"""A batch job's scene: its input loaded (:func:`load_source`) and its sweep point applied
(:func:`build_scene`).

The workers render these scenes; the depth range and the dataset folder build the same
scenes without rendering, so they live here, apart from the workers.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import replace
from typing import TYPE_CHECKING

from glshade.errors import SceneError
from glshade.scene.model import RenderChanges, Scene, SceneMesh
from glshade.tools.batch.planning import Job, Source

if TYPE_CHECKING:
    from glshade.scene.lens import Camera


#: The render settings a batch gives a mesh file or builtin (a scene file keeps its own):
#: walia-singh's control values where they measured faster for a dataset's many views
#: (:data:`glshade.methods.variant.AUTO_GPU_RULE`), since a view is then uniforms only.
MESH_CONTROLS = "auto"

#: And its face culling: back faces only where that cannot change a pixel (a closed,
#: outward-wound mesh seen from outside, :func:`glshade.gpu.bind.face_cull`).
MESH_CULL = "auto"


def load_source(src: Source) -> Scene:
    """The Scene an input describes, before the job's overrides (a mesh file or builtin
    with ``controls`` :data:`MESH_CONTROLS` and ``cull`` :data:`MESH_CULL`)."""
    from glshade.meshes import builtin, load_mesh
    from glshade.scene.loader import load_scene

    if src.kind == "invalid":
        raise SceneError(src.error)
    if src.kind == "builtin":
        assert src.builtin is not None, "a builtin source has its name"
        mesh = builtin(src.builtin, **dict(src.params))
    else:
        assert src.path is not None, f"a {src.kind} source has its path"
        if src.kind == "scene":
            return load_scene(src.path)
        mesh = load_mesh(src.path)
    return Scene(meshes=(SceneMesh(mesh),)).with_render(controls=MESH_CONTROLS, cull=MESH_CULL)


def build_scene(job: Job, base: Scene | None = None) -> Scene:
    """The Scene of one job: its source with the sweep point applied.

    ``base`` is the source's Scene when already loaded (the worker caches them).
    """
    from glshade.scene import camera as camera_mod

    scene = base if base is not None else load_source(job.source)
    changes: RenderChanges = {}
    if job.method is not None:
        changes["method"] = job.method
    if job.samples is not None:
        changes["samples"] = job.samples
    if job.controls is not None:
        changes["controls"] = job.controls
    if job.cull is not None:
        changes["cull"] = job.cull
    if job.size is not None:
        changes["size"] = (job.size[0], job.size[1])
    if job.shadow_map_size is not None:
        changes["shadow_map_size"] = job.shadow_map_size
    if job.ground:
        changes["ground"] = True
    if changes:
        scene = scene.with_render(**changes)
    if job.lights is not None:
        scene = replace(scene, lights=tuple(job.lights))
    if job.shadows:  # every light, also those a pose or a light set brings
        scene = replace(scene, lights=tuple(replace(li, shadows=True) for li in scene.lights))
    if job.view_mode == "poses":
        assert job.pose is not None, "a poses view has its pose"
        lights = scene.lights
        if job.lights is None and job.pose.lights is not None:
            lights = job.pose.lights
            if job.shadows:
                lights = tuple(replace(li, shadows=True) for li in lights)
        return replace(scene, camera=job.pose.camera, lights=lights)
    if job.intrinsics is not None:
        from glshade.tools.camera_options import with_intrinsics

        cam = scene.camera if scene.camera is not None else auto_camera(scene)
        scene = replace(scene, camera=with_intrinsics(cam, job.intrinsics))
    if job.view is not None or job.elevation is not None:
        cam = scene.camera if scene.camera is not None else auto_camera(scene)
        if job.view_mode == "sphere":
            assert job.views is not None and job.band is not None and job.view is not None, (
                "a sphere view has its index, count and band"
            )
            moved = camera_mod.sphere_view(cam, job.views, job.band, job.view)
            rot = camera_mod.rotation_between(cam, moved)
        else:
            azimuth = 0.0
            if job.view is not None:
                assert job.views is not None, "a turntable view knows how many views there are"
                azimuth = 360.0 * job.view / job.views
            moved, rot = camera_mod.orbit(cam, azimuth, job.elevation)
        lights = scene.lights
        if job.light_frame == "camera":
            lights = camera_mod.orbit_lights(lights, rot, moved.target)
        scene = replace(scene, camera=moved, lights=lights)
    return scene


#: The auto-framed cameras of the last few loaded scenes, by (meshes, aspect): framing
#: reads every vertex (bounds, bounding sphere), which for a 235k-triangle mesh cost more
#: than the PNG write of a 256x256 view, and every view of one input frames it the same.
_AUTO_CAMERAS: OrderedDict[tuple, tuple[tuple, Camera]] = OrderedDict()
_AUTO_LOCK = threading.Lock()


def auto_camera(scene: Scene) -> Camera:
    """:func:`glshade.scene.camera.auto_camera` of ``scene`` at its render aspect, found
    once per set of placed meshes (a loaded input's views share it: the worker keeps the
    input's Scene, and a sweep point replaces its settings, not its ``SceneMesh``
    objects)."""
    from glshade.scene import camera as camera_mod

    w, h = scene.render.size
    meshes = tuple(scene.meshes)
    key = (*map(id, meshes), w / h)
    with _AUTO_LOCK:
        hit = _AUTO_CAMERAS.get(key)
        # the same objects, not new ones at reused addresses
        if hit is not None and all(a is b for a, b in zip(hit[0], meshes, strict=True)):
            _AUTO_CAMERAS.move_to_end(key)
            return hit[1]
    cam = camera_mod.auto_camera(scene.bounds, w / h, points=scene.points)
    with _AUTO_LOCK:
        _AUTO_CAMERAS[key] = (meshes, cam)
        while len(_AUTO_CAMERAS) > 4:
            _AUTO_CAMERAS.popitem(last=False)
    return cam
