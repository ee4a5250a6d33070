"""The scene of mesh files given on their own (``glshade render model.glb``): their parts,
and the lights and camera a glTF file carries (``KHR_lights_punctual``, ``cameras``) when
nothing else sets them.

glshade's point lights do not fall off with distance, glTF's do (inverse square, the
intensity in candela at 1 m); a file's point light is therefore given the intensity it has
at the centre of the scene's bounds (``intensity / d²``), which is what a surface there
receives from it. A spot light is a glshade spot light with the file's cone and
``attenuation = "inverse-square"``, as KHR_lights_punctual defines it. Directional lights
keep their intensity (lux). The first camera of the first file that has one is used.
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
    scene = Scene(meshes=items)
    lights, camera = file_lights_camera(items, entries, scene.bounds.mean(axis=0))
    changes: dict = {}
    if lights:
        changes["lights"] = tuple(lights)
    if camera is not None:
        changes["camera"] = camera
    return Scene(meshes=items, **changes) if changes else scene


def file_lights_camera(
    items: tuple[SceneMesh, ...],
    entries: list[dict],
    centre: np.ndarray,
    want_lights: bool = True,
    want_camera: bool = True,
) -> tuple[list[Light], Camera | None]:
    """The lights and the first camera of the glTF files of ``entries`` (dicts with
    ``file`` and any placement keys; a placed file contributes none), as read by
    :func:`glshade.meshes.load_meshes`; ``items[0]``'s report says what was used.
    ``centre`` is where a point light's intensity is taken (see the module notes)."""
    from glshade.meshes.io import file_scene as read_back

    lights: list[Light] = []
    camera = None
    used: list[str] = []
    notes: list[str] = []
    for entry in entries:
        got = read_back(entry["file"])
        if got is None or (not (want_lights and got.lights) and not (want_camera and got.cameras)):
            continue
        name = Path(entry["file"]).name
        if set(entry) - {"file"}:
            notes.append(f"{name}: its lights and cameras (the file is placed)")
            continue
        for li in got.lights if want_lights else ():
            lights.append(_light(li, centre))
        if want_lights and got.lights:
            used.append(f"{len(got.lights)} KHR_lights_punctual light(s) of {name} (none given)")
        if want_camera and camera is None and got.cameras:
            cam = got.cameras[0]
            camera = Camera(**{k: cam[k] for k in _CAMERA_KEYS if k in cam})
            used.append(f"camera {cam['name']} of {name} (none given)")
    report = items[0].mesh.report
    report["used"] = list(report.get("used", [])) + used
    report["ignored"] = list(report.get("ignored", [])) + notes
    return lights, camera


def _light(li: dict, centre: np.ndarray) -> Light:
    """A glshade :class:`Light` for a file's light dict (see the module notes)."""
    if li["type"] == "directional":
        return Light(
            "directional", direction=li["direction"], color=li["color"], intensity=li["intensity"]
        )
    if li["type"] == "spot":  # glTF's cone and inverse-square falloff, as the file means
        return Light(
            "spot",
            position=li["position"],
            direction=li["direction"],
            inner_angle=li["inner_angle"],
            outer_angle=li["outer_angle"],
            color=li["color"],
            intensity=li["intensity"],
            attenuation="inverse-square",
        )
    d2 = float(np.sum((np.asarray(li["position"]) - centre) ** 2))
    intensity = li["intensity"] / d2 if d2 > 0.0 else li["intensity"]
    return Light("point", position=li["position"], color=li["color"], intensity=intensity)


def scene_file_defaults(
    meshes: tuple[SceneMesh, ...],
    data: dict,
    base_dir: Path,
    lights: tuple[Light, ...],
    camera: Camera | None,
) -> tuple[tuple[Light, ...], Camera | None]:
    """A scene file's lights and camera: its own where it has ``[[lights]]`` / ``[camera]``,
    else those of its glTF files (``data`` is the parsed scene file, ``base_dir`` its
    folder; a ``[[meshes]]`` table with placement keys contributes none)."""
    place = ("translate", "rotate", "scale", "matrix")
    entries = [
        {"file": str(base_dir / t["file"]), **{k: t[k] for k in place if k in t}}
        for t in data.get("meshes", [])
        if isinstance(t, dict) and isinstance(t.get("file"), str)
    ]
    if not entries or not meshes:
        return lights, camera
    centre = Scene(meshes=meshes).bounds.mean(axis=0)
    got_lights, got_camera = file_lights_camera(
        meshes, entries, centre, "lights" not in data, "camera" not in data
    )
    if got_lights:
        lights = tuple(got_lights)
    if got_camera is not None:
        camera = got_camera
    return lights, camera
