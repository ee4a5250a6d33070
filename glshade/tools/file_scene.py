"""The scene of mesh files given on their own (``glshade render model.glb``): their parts,
and the lights and camera a glTF file carries (``KHR_lights_punctual``, ``cameras``) when
nothing else sets them.

glshade's point lights do not fall off with distance, glTF's do (inverse square, the
intensity in candela at 1 m); a file's point or spot light is therefore given the
intensity it has at the centre of the scene's bounds (``intensity / d²``), which is what
a surface there receives from it. Directional lights keep their intensity (lux). A spot
light becomes a point light at its position (glshade draws no cone yet): the part's
report says so. The first camera of the first file that has one is used.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glshade.scene.model import Camera, Light, Scene, SceneMesh

_CAMERA_KEYS = ("projection", "eye", "target", "up", "fov", "height", "near", "far")


def file_scene(items: tuple[SceneMesh, ...], entries: list[dict]) -> Scene:
    """A :class:`Scene` of ``items`` (the parts of the files of ``entries``, the CLI's
    ``--mesh`` list) with the files' lights and camera where they have them (not for a
    file that is placed with ``--translate`` / ``--rotate`` / ``--scale``)."""
    from glshade.meshes.io import file_scene as read_back

    scene = Scene(meshes=items)
    lights: list[Light] = []
    camera = None
    notes: list[str] = []
    centre = scene.bounds.mean(axis=0)
    for entry in entries:
        got = read_back(entry["file"])
        if got is None or (not got.lights and not got.cameras):
            continue
        name = Path(entry["file"]).name
        if set(entry) - {"file"}:
            notes.append(f"{name}: lights and cameras (the file is placed by the command line)")
            continue
        for li in got.lights:
            lights.append(_light(li, centre))
            if li["type"] == "spot":
                notes.append(f"{name}: spot light {li['name']} drawn as a point light (no cone)")
        if camera is None and got.cameras:
            cam = got.cameras[0]
            camera = Camera(**{k: cam[k] for k in _CAMERA_KEYS if k in cam})
            used = f"camera {cam['name']} of {name} (the command line sets none)"
            items[0].mesh.report.setdefault("used", []).append(used)
        if got.lights:
            used = f"{len(got.lights)} KHR_lights_punctual light(s) of {name} (none given)"
            items[0].mesh.report.setdefault("used", []).append(used)
    for note in notes:
        items[0].mesh.report.setdefault("ignored", []).append(note)
    changes = {}
    if lights:
        changes["lights"] = tuple(lights)
    if camera is not None:
        changes["camera"] = camera
    return Scene(meshes=items, **changes) if changes else scene


def _light(li: dict, centre: np.ndarray) -> Light:
    """A glshade :class:`Light` for a file's light dict (see the module notes)."""
    if li["type"] == "directional":
        return Light(
            "directional", direction=li["direction"], color=li["color"], intensity=li["intensity"]
        )
    d2 = float(np.sum((np.asarray(li["position"]) - centre) ** 2))
    intensity = li["intensity"] / d2 if d2 > 0.0 else li["intensity"]
    return Light("point", position=li["position"], color=li["color"], intensity=intensity)
