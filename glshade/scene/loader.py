"""Read a scene file (TOML, SPEC §5) into a :class:`~glshade.scene.model.Scene`.

The reader checks every key and the type of every value itself, then lets the dataclasses of
:mod:`glshade.scene.model` check ranges. Every problem raises :class:`~glshade.errors.SceneError`
with one message of the form::

    <source>: <table> <key> = <value> <what is wrong and what is allowed>

for example ``scene.toml: [[meshes]] #2 [meshes.material] shininess = -1 must be > 0`` or
``scene.toml: [render] unknown key 'methd'; allowed: method, size, ...``. ``<table>`` is
``[render]``, ``[camera]``, ``[[lights]] #i`` or ``[[meshes]] #i`` (counted from 1) and
``[[meshes]] #i [meshes.material]``. Nothing but a :class:`~glshade.errors.GlshadeError`
leaves :func:`load_scene` or :func:`parse_scene`, whatever the input.

Choices the SPEC leaves open:

- No ``[[lights]]`` means the default single :class:`~glshade.scene.model.Light`; ``lights = []``
  means no light at all (ambient only).
- A light's ``type`` defaults to ``"directional"``. A point light must give ``position``
  and may not give ``direction``; a directional light may not give ``position``; a spot
  light must give ``position``, ``direction`` and ``outer_angle`` (``inner_angle``
  defaults to 0, glTF's).
- ``[camera]`` accepts both ``fov`` and ``height`` whatever the projection (the SPEC's own
  example lists both); the one the projection does not use is ignored.
- Integers are accepted where a number is expected; floats are rejected where a whole
  number is (``size``, ``samples``, ``lut_size``, integer builtin parameters); booleans are
  never numbers.
- ``file`` is relative to the scene file's directory (``base_dir`` for
  :func:`parse_scene`); an absolute path is used as is.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any, TypeGuard

from glshade.errors import GlshadeError, SceneError
from glshade.files import read_regular_file
from glshade.meshes.mesh import Mesh
from glshade.scene.lighting import LIGHT_TYPES
from glshade.scene.model import (
    Camera,
    Light,
    Material,
    RenderSettings,
    Scene,
    SceneMesh,
)

__all__ = ["load_scene", "parse_scene"]

TOP_KEYS = ("render", "camera", "lights", "meshes", "strict", "allow_outside")
RENDER_KEYS = tuple(f.name for f in fields(RenderSettings))
CAMERA_KEYS = tuple(f.name for f in fields(Camera))
MATERIAL_KEYS = tuple(f.name for f in fields(Material))
LIGHT_KEYS = {
    "directional": ("type", "direction", "color", "intensity", "shadows"),
    "point": ("type", "position", "color", "intensity", "shadows"),
    "spot": (
        "type",
        "position",
        "direction",
        "inner_angle",
        "outer_angle",
        "color",
        "intensity",
        "attenuation",
        "range",
        "shadows",
    ),
}
MESH_KEYS = (
    "file",
    "builtin",
    "normals",
    "midpoints",
    "material",
    "crease_angle",
    "weld",
    "orient",
    "translate",
    "rotate",
    "scale",
    "matrix",
)
#: The keys of a ``[[meshes]]`` table passed to SceneMesh as they are (after type checks).
MESH_OPTIONS = MESH_KEYS[2:4] + MESH_KEYS[5:]


# --- checks of single values --------------------------------------------------------------
# Each takes the full key path ("[render] size") for its message and returns the value.


def _is_number(value: object) -> TypeGuard[int | float]:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number(where: str, value: object) -> float | int:
    if not _is_number(value):
        raise SceneError(f"{where} = {value!r} must be a number")
    try:
        finite = math.isfinite(float(value))
    except OverflowError:
        finite = False
    if not finite:
        raise SceneError(f"{where} = {value!r} must be a finite number")
    return value


def _whole(where: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SceneError(f"{where} = {value!r} must be a whole number")
    return value


def _text(where: str, value: object) -> str:
    if not isinstance(value, str):
        raise SceneError(f"{where} = {value!r} must be a string")
    return value


def _flag(where: str, value: object) -> bool:
    if not isinstance(value, bool):
        raise SceneError(f"{where} = {value!r} must be true or false")
    return value


def _list_of(n: int, item: Callable[[str, object], Any], what: str) -> Callable[[str, object], Any]:
    def check(where: str, value: object) -> tuple:
        if not isinstance(value, (list, tuple)):
            raise SceneError(f"{where} = {value!r} must be a list of {n} {what}")
        if len(value) != n:
            raise SceneError(f"{where} = {list(value)!r} must have {n} {what}, not {len(value)}")
        return tuple(item(f"{where}[{i}]", x) for i, x in enumerate(value))

    return check


_vec3 = _list_of(3, _number, "numbers")


def _weld(where: str, value: object) -> float | str:
    if isinstance(value, str):
        return value  # "exact", or SceneMesh names what is allowed
    if not _is_number(value):
        raise SceneError(f'{where} = {value!r} must be "exact" or a number (e.g. 1e-6)')
    return _number(where, value)


def _scale(where: str, value: object) -> float | tuple:
    if isinstance(value, (list, tuple)):
        return _vec3(where, value)
    if not _is_number(value):
        raise SceneError(f"{where} = {value!r} must be a number or a list of 3 numbers")
    return _number(where, value)


#: How each key's value is type-checked before the dataclass checks its range.
CHECKS: dict[str, dict[str, Callable[[str, object], Any]]] = {
    "render": {
        "method": _text,
        "size": _list_of(2, _whole, "whole numbers [width, height]"),
        "samples": _whole,
        "background": _list_of(4, _number, "numbers [r, g, b, a]"),
        "barycentrics": _text,
        "cull": _text,
        "controls": _text,
        "highlight_culling": _flag,
        "diffuse_culling": _flag,
        "specular_lut": _flag,
        "lut_size": _whole,
        "shadow_map_size": _whole,
        "ground": _flag,
    },
    "camera": {
        "projection": _text,
        "eye": _vec3,
        "target": _vec3,
        "up": _vec3,
        "fov": _number,
        "height": _number,
        "near": _number,
        "far": _number,
        "fx": _number,
        "fy": _number,
        "cx": _number,
        "cy": _number,
    },
    "light": {
        "type": _text,
        "direction": _vec3,
        "position": _vec3,
        "color": _vec3,
        "intensity": _number,
        "inner_angle": _number,
        "outer_angle": _number,
        "attenuation": _text,
        "range": _number,
        "shadows": _flag,
    },
    "material": {
        "color": _vec3,
        "ambient": _number,
        "diffuse": _number,
        "specular": _number,
        "shininess": _number,
        "specular_color": _vec3,
    },
    "meshes": {
        "file": _text,
        "builtin": _text,
        "normals": _text,
        "midpoints": _text,
        "crease_angle": _number,
        "weld": _weld,
        "orient": _flag,
        "translate": _vec3,
        "rotate": _list_of(4, _number, "numbers [ax, ay, az, degrees]"),
        "scale": _scale,
        "matrix": _list_of(4, _list_of(4, _number, "numbers"), "rows of 4 numbers"),
    },
}


# --- tables ------------------------------------------------------------------------------


class _Context:
    """Where in the file we are, for messages."""

    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, table: str, message: str) -> SceneError:
        where = f"{table} " if table else ""
        return SceneError(f"{self.source}: {where}{message}")


def _table(ctx: _Context, parent: str, name: str, value: object) -> Mapping:
    if not isinstance(value, Mapping):
        raise ctx.error(parent, f"{name} = {value!r} must be a table ([{name}])")
    return value


def _check_keys(
    ctx: _Context, table: str, data: Mapping, allowed: tuple[str, ...], what: str = ""
) -> None:
    for key in data:
        if key not in allowed:
            raise ctx.error(table, f"unknown key {key!r}{what}; allowed: {', '.join(allowed)}")


def _typed(ctx: _Context, table: str, data: Mapping, kind: str) -> dict[str, Any]:
    """Type-check each value of ``data`` (already known keys) and return them as kwargs."""
    checks = CHECKS[kind]
    out = {}
    for key, value in data.items():
        if key in checks:
            try:
                out[key] = checks[key](key, value)
            except SceneError as e:
                raise ctx.error(table, str(e)) from None
    return out


def _build(ctx: _Context, table: str, prefix: str, make: Callable[..., Any], **kwargs: Any):
    """Construct a dataclass, re-labelling its ``prefix.key`` messages with ``table``."""
    try:
        return make(**kwargs)
    except SceneError as e:
        message = str(e)
        if message.startswith(prefix + "."):
            message = message[len(prefix) + 1 :]
        message = message.replace(f" {prefix}.", " ")
        raise ctx.error(table, message) from None


def _render(ctx: _Context, value: object) -> RenderSettings:
    data = _table(ctx, "", "render", value)
    _check_keys(ctx, "[render]", data, RENDER_KEYS)
    kwargs = _typed(ctx, "[render]", data, "render")
    return _build(ctx, "[render]", "render", RenderSettings, **kwargs)


def _camera(ctx: _Context, value: object) -> Camera:
    data = _table(ctx, "", "camera", value)
    _check_keys(ctx, "[camera]", data, CAMERA_KEYS)
    kwargs = _typed(ctx, "[camera]", data, "camera")
    return _build(ctx, "[camera]", "camera", Camera, **kwargs)


def _light(ctx: _Context, table: str, value: object) -> Light:
    if not isinstance(value, Mapping):
        raise ctx.error(table, f"= {value!r} must be a table with type, direction, ...")
    kind = value.get("type", "directional")
    if not isinstance(kind, str) or kind not in LIGHT_TYPES:
        raise ctx.error(
            table, f"type = {kind!r} is not allowed; use one of: {', '.join(LIGHT_TYPES)}"
        )
    _check_keys(ctx, table, value, LIGHT_KEYS[kind], f" for a {kind} light")
    if kind == "point" and "position" not in value:
        raise ctx.error(table, "a point light needs position = [x, y, z]")
    if kind == "spot":
        for key in ("position", "direction", "outer_angle"):
            if key not in value:
                raise ctx.error(
                    table,
                    f"a spot light needs {key} (position = [x, y, z], direction = [dx, dy, "
                    "dz] where it shines, outer_angle = degrees from the axis)",
                )
    kwargs = _typed(ctx, table, value, "light")
    return _build(ctx, table, "light", Light, **kwargs)


def _lights(ctx: _Context, value: object) -> tuple[Light, ...]:
    if not isinstance(value, list):
        raise ctx.error(
            "",
            f"lights = {value!r} must be an array of tables ([[lights]]), "
            "or lights = [] for no light",
        )
    return tuple(_light(ctx, f"[[lights]] #{i + 1}", v) for i, v in enumerate(value))


def _material(ctx: _Context, table: str, value: object) -> Material:
    if not isinstance(value, Mapping):
        raise ctx.error(table, f"material = {value!r} must be a table ([meshes.material])")
    table = f"{table} [meshes.material]"
    _check_keys(ctx, table, value, MATERIAL_KEYS)
    kwargs = _typed(ctx, table, value, "material")
    return _build(ctx, table, "material", Material, **kwargs)


# --- meshes: the only part that calls other modules -----------------------------------------
# Kept behind these three small functions so tests can replace them.


def _builtin_names() -> tuple[str, ...]:
    from glshade.meshes import BUILTINS

    return tuple(BUILTINS)


def _builtin_parameters(name: str) -> dict[str, Any]:
    from glshade.meshes import builtin_parameters

    return dict(builtin_parameters(name))


def _make_builtin(name: str, params: dict[str, Any]) -> Mesh:
    from glshade.meshes import builtin

    return builtin(name, **params)


def _load_mesh_file(path: Path) -> Mesh | list[Mesh]:
    """The parts of a mesh file: one per glTF node or OBJ material group."""
    from glshade.meshes import load_meshes

    return load_meshes(path)


def _param_check(default: object) -> Callable[[str, object], Any]:
    """The type check for a builtin parameter, from the type of its default."""
    if isinstance(default, bool):
        return _flag
    if isinstance(default, int):
        return _whole
    if isinstance(default, float):
        return _number
    if isinstance(default, str):
        return _text
    if isinstance(default, (tuple, list)):
        return _list_of(len(default), _number, "numbers")
    return lambda where, value: value


def _mesh_geometry(ctx: _Context, table: str, data: Mapping, base_dir: Path) -> Mesh | list[Mesh]:
    """The Mesh (or a file's parts) of one ``[[meshes]]`` table (``file`` or ``builtin``)."""
    has_file, has_builtin = "file" in data, "builtin" in data
    if has_file and has_builtin:
        raise ctx.error(
            table,
            f"has both file = {data['file']!r} and builtin = {data['builtin']!r}; give exactly one",
        )
    if not has_file and not has_builtin:
        raise ctx.error(
            table,
            'needs file = "path" (relative to the scene file) or '
            f'builtin = "name" (one of: {", ".join(_builtin_names())})',
        )
    if has_file:
        _check_keys(ctx, table, data, MESH_KEYS[:1] + MESH_KEYS[2:])
        name = data["file"]
        if not isinstance(name, str) or not name.strip():
            raise ctx.error(table, f"file = {name!r} must be a path to a mesh file")
        try:
            path = base_dir / name
            found = path.is_file()
        except (OSError, ValueError):  # e.g. an embedded NUL byte
            found = False
        if not found:
            raise ctx.error(
                table, f"file = {name!r}: no such file ({(base_dir / name).absolute()!s})"
            )
        try:
            return _load_mesh_file(path)
        except GlshadeError as e:
            raise ctx.error(table, f"file = {name!r}: {e}") from None

    name = data["builtin"]
    names = _builtin_names()
    if not isinstance(name, str) or name not in names:
        raise ctx.error(table, f"builtin = {name!r} is not allowed; use one of: {', '.join(names)}")
    defaults = _builtin_parameters(name)
    allowed = (*MESH_KEYS[1:], *defaults)
    _check_keys(ctx, table, data, allowed, f" for builtin {name!r}")
    params = {}
    for key, default in defaults.items():
        if key in data:
            try:
                params[key] = _param_check(default)(key, data[key])
            except SceneError as e:
                raise ctx.error(table, f"(builtin {name!r}) {e}") from None
    try:
        return _make_builtin(name, params)
    except GlshadeError as e:
        message = str(e)
        if message.startswith(f"{name}: "):
            message = message[len(name) + 2 :]
        raise ctx.error(table, f"(builtin {name!r}) {message}") from None


def _mesh(ctx: _Context, table: str, value: object, base_dir: Path) -> tuple[SceneMesh, ...]:
    """The scene meshes of one ``[[meshes]]`` table: one, or one per part of a file (each
    with the file's material keys, overridden by the table's ``[meshes.material]``)."""
    if not isinstance(value, Mapping):
        raise ctx.error(table, f"= {value!r} must be a table with file or builtin, ...")
    got = _mesh_geometry(ctx, table, value, base_dir)
    parts = got if isinstance(got, list) else [got]
    kwargs = _typed(ctx, table, {k: value[k] for k in MESH_OPTIONS if k in value}, "meshes")
    scene_keys: dict = {}
    if "material" in value:
        _material(ctx, table, value["material"])  # checked once, with the table's name
        scene_keys = _typed(ctx, f"{table} [meshes.material]", value["material"], "material")
    out = []
    for part in parts:
        material = _material(ctx, table, {**part.material, **scene_keys})
        out.append(_build(ctx, table, "meshes", SceneMesh, mesh=part, material=material, **kwargs))
    return tuple(out)


def _meshes(ctx: _Context, value: object, base_dir: Path) -> tuple[SceneMesh, ...]:
    if not isinstance(value, list):
        raise ctx.error("", f"meshes = {value!r} must be an array of tables ([[meshes]])")
    if not value:
        raise ctx.error("", "meshes = [] has no mesh; add a [[meshes]] table")
    return tuple(
        item
        for i, v in enumerate(value)
        for item in _mesh(ctx, f"[[meshes]] #{i + 1}", v, base_dir)
    )


# --- public ------------------------------------------------------------------------------


def parse_scene(
    data: Mapping[str, Any], base_dir: str | Path = ".", *, source: str = "<scene>"
) -> Scene:
    """Build a :class:`~glshade.scene.model.Scene` from the dict of a parsed scene file.

    Parameters
    ----------
    data : mapping
        What ``tomllib`` returns for a SPEC §5 scene file: tables ``render``, ``camera``,
        ``lights`` (a list of tables), ``meshes`` (a non-empty list of tables).
    base_dir : str or Path
        The directory that ``file`` keys are relative to.
    source : str
        What to call the input in messages, normally the scene file's path.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        For an unknown key, a value of the wrong type or out of range, or a mesh that cannot
        be made; the message starts with ``source`` and the table and key.

    See Also
    --------
    load_scene : read and parse a scene file.

    Examples
    --------
    >>> import glshade
    >>> scene = glshade.parse_scene(
    ...     {"render": {"method": "phong"}, "meshes": [{"builtin": "sphere", "rings": 5}]}
    ... )
    >>> scene.render.method, len(scene.meshes[0].mesh.faces), scene.camera is None
    ('phong', 136, True)
    >>> glshade.parse_scene({"render": {"size": [0, 4]}, "meshes": [{"builtin": "sphere"}]})
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: <scene>: [render] size[0] = 0 must be a whole number >= 1
    """
    ctx = _Context(source)
    if not isinstance(data, Mapping):
        raise ctx.error("", f"a scene must be a table of tables, not {type(data).__name__}")
    _check_keys(ctx, "", data, TOP_KEYS, " at the top level")
    try:
        base = Path(base_dir)
    except TypeError:
        raise ctx.error("", f"base_dir = {base_dir!r} must be a path") from None
    render = _render(ctx, data.get("render", {}))
    camera = _camera(ctx, data["camera"]) if "camera" in data else None
    lights = _lights(ctx, data["lights"]) if "lights" in data else (Light(),)
    if "meshes" not in data:
        raise ctx.error("", "the scene has no mesh; add a [[meshes]] table with file or builtin")
    # strict / allow_outside: what a mesh file's unusable references do (docs/files.md)
    policy = {k: _flag(f"{k}", data[k]) for k in ("strict", "allow_outside") if k in data}
    from glshade.meshes.policy import active

    with active(policy.get("strict"), policy.get("allow_outside")):
        meshes = _meshes(ctx, data["meshes"], base)
    if "lights" not in data or "camera" not in data:  # a glTF's own, where the scene has none
        from glshade.tools.file_scene import scene_file_defaults

        lights, camera = scene_file_defaults(meshes, dict(data), base, lights, camera)
    return _build(
        ctx, "", "scene", Scene, meshes=meshes, lights=lights, camera=camera, render=render
    )


def load_scene(path: str | Path) -> Scene:
    """Read a TOML scene file (SPEC §5; docs/scenes.md describes every key).

    Parameters
    ----------
    path : str or Path
        The scene file; mesh ``file`` keys are relative to its directory.

    Returns
    -------
    Scene
        The meshes (read and placed), lights, camera (None: framed automatically) and
        render settings the file describes, with defaults for what it leaves out.

    Raises
    ------
    SceneError
        If the file is missing, is a directory, is not UTF-8 TOML (the message gives
        tomllib's line and column), describes an invalid scene (see :func:`parse_scene`), or
        names a mesh file that cannot be read (the message names the mesh's table and file).

    See Also
    --------
    parse_scene : the same from an already parsed dict.

    Examples
    --------
    >>> import glshade
    >>> scene = glshade.load_scene("examples/bunny.toml")
    >>> scene.render.method, scene.render.size, [light.type for light in scene.lights]
    ('walia-singh', (640, 480), ['directional', 'point'])
    >>> len(scene.meshes[0].mesh.faces)
    3674
    >>> glshade.load_scene("missing.toml")
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: missing.toml: scene file not found
    """
    path = Path(path)
    if path.is_dir():
        raise SceneError(f"{path}: is a directory, not a scene file")
    if not os.path.lexists(path):
        raise SceneError(f"{path}: scene file not found")
    text = read_regular_file(path, "scene file", SceneError)  # no FIFO, device, link loop
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise SceneError(f"{path}: not UTF-8 text (byte {e.start}); a scene file is TOML") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{path}: TOML syntax error: {e}") from None
    except RecursionError:  # tomllib recurses once per nested array or inline table
        raise SceneError(
            f"{path}: the TOML nests arrays or tables too deeply for the parser (a scene "
            "file needs a few levels at most)"
        ) from None
    return parse_scene(data, path.parent, source=str(path))
