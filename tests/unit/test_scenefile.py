"""The TOML scene reader (SPEC §5): exact values, messages that name the key, no crashes."""

from __future__ import annotations

import math
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import glshade.scene.loader as sf
from glshade.errors import GlshadeError, MeshError, SceneError
from glshade.meshes.mesh import Mesh
from glshade.scene.loader import load_scene, parse_scene
from glshade.scene.model import Camera, Light, Material, RenderSettings, Scene

SPEC_EXAMPLE = """\
[render]
method = "walia-singh"        # flat | gouraud | phong | lee-jen | walia-singh
size = [512, 512]             # width, height
samples = 4                   # MSAA, 0 = off
background = [0, 0, 0, 0]
barycentrics = "perspective"  # or "screen"
cull = "none"                 # or "back"

[camera]                      # optional: omitted = auto-frame
projection = "perspective"    # or "orthographic"
eye = [0, 0, 4]
target = [0, 0, 0]
up = [0, 1, 0]
fov = 40                      # perspective
height = 2.5                  # orthographic

[[lights]]
type = "directional"          # or "point" (then: position = [x, y, z])
direction = [-1, -1, -1]
color = [1, 1, 1]
intensity = 1.0

[[meshes]]
file = "bunny.obj"            # any format trimesh reads, relative to this file
# or: builtin = "sphere", with its parameters (segments = 17, rings = 5)
normals = "mean"              # mean | area | angle
midpoints = "adaptive"        # adaptive | linear | quadratic
[meshes.material]
color = [0.8, 0.3, 0.2]
ambient = 0.1
diffuse = 0.7
specular = 0.5
shininess = 40
specular_color = [1, 1, 1]
"""

# --- a stand-in for glshade.meshes, so these tests check the reader alone -----------------

FAKE_PARAMS = {
    "zigzag": {},
    "sphere": {"segments": 17, "rings": 5, "radius": 1.0},
    "wave": {"amplitude": 0.3, "smooth": True, "kind": "sin"},
}


def _fake_builtin(name: str, params: dict) -> Mesh:
    p = {**FAKE_PARAMS[name], **params}
    if p.get("segments", 3) < 3:
        raise SceneError(f"{name}: segments = {p['segments']!r} must be >= 3")
    return Mesh(np.eye(3), [[0, 1, 2]], name=name, analytic={"params": p})


def _fake_load(path: Path) -> Mesh:
    if path.suffix != ".obj":
        raise MeshError(f"{path.name}: cannot read this mesh format")
    return Mesh(np.eye(3), [[0, 1, 2]], name=str(path))


def _patches():
    return (
        mock.patch.object(sf, "_builtin_names", lambda: tuple(FAKE_PARAMS)),
        mock.patch.object(sf, "_builtin_parameters", lambda n: dict(FAKE_PARAMS[n])),
        mock.patch.object(sf, "_make_builtin", _fake_builtin),
        mock.patch.object(sf, "_load_mesh_file", _fake_load),
    )


@pytest.fixture
def fake_meshes():
    patches = _patches()
    for p in patches:
        p.start()
    yield
    for p in patches:
        p.stop()


def _write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


SPHERE = {"meshes": [{"builtin": "sphere"}]}


# --- the SPEC example -------------------------------------------------------------------


def test_spec_example_parses_to_the_listed_values(tmp_path, fake_meshes):
    (tmp_path / "bunny.obj").write_text("")
    scene = load_scene(_write(tmp_path, SPEC_EXAMPLE))
    assert isinstance(scene, Scene)
    assert scene.render == RenderSettings(
        method="walia-singh",
        size=(512, 512),
        samples=4,
        background=(0.0, 0.0, 0.0, 0.0),
        barycentrics="perspective",
        cull="none",
    )
    assert scene.camera == Camera(
        projection="perspective",
        eye=(0.0, 0.0, 4.0),
        target=(0.0, 0.0, 0.0),
        up=(0.0, 1.0, 0.0),
        fov=40.0,
        height=2.5,
    )
    assert scene.camera.near is None and scene.camera.far is None
    assert scene.lights == (
        Light(type="directional", direction=(-1.0, -1.0, -1.0), color=(1, 1, 1), intensity=1.0),
    )
    (m,) = scene.meshes
    assert m.mesh.name == str(tmp_path / "bunny.obj")
    assert m.normals == "mean" and m.midpoints == "adaptive"
    assert m.material == Material(
        color=(0.8, 0.3, 0.2),
        ambient=0.1,
        diffuse=0.7,
        specular=0.5,
        shininess=40.0,
        specular_color=(1.0, 1.0, 1.0),
    )
    assert isinstance(m.material.shininess, float) and m.material.shininess == 40.0


def test_defaults_when_tables_are_omitted(fake_meshes):
    scene = parse_scene(SPHERE, ".")
    assert scene.render == RenderSettings()
    assert scene.camera is None
    assert scene.lights == (Light(),)
    assert scene.meshes[0].material == Material()


def test_explicit_empty_lights_means_no_light(fake_meshes):
    assert parse_scene({**SPHERE, "lights": []}, ".").lights == ()


def test_extras_and_point_light_and_orthographic(fake_meshes):
    data = {
        **SPHERE,
        "render": {
            "method": "phong",
            "size": [640, 360],
            "samples": 0,
            "highlight_culling": False,
            "diffuse_culling": False,
            "specular_lut": True,
            "lut_size": 256,
            "cull": "back",
            "barycentrics": "screen",
        },
        "camera": {"projection": "orthographic", "height": 3, "near": 0.5, "far": 20},
        "lights": [
            {"type": "point", "position": [1, 2, 3], "intensity": 2},
            {"direction": [0, 0, -1], "color": [1, 0.5, 0]},
        ],
    }
    scene = parse_scene(data, ".")
    r = scene.render
    assert (r.method, r.size, r.samples, r.cull, r.barycentrics) == (
        "phong",
        (640, 360),
        0,
        "back",
        "screen",
    )
    assert (r.highlight_culling, r.diffuse_culling, r.specular_lut, r.lut_size) == (
        False,
        False,
        True,
        256,
    )
    assert scene.camera.orthographic and scene.camera.height == 3.0
    assert (scene.camera.near, scene.camera.far) == (0.5, 20.0)
    point, directional = scene.lights
    assert point.type == "point" and point.position == (1.0, 2.0, 3.0)
    assert point.intensity == 2.0 and isinstance(point.intensity, float)
    assert directional.type == "directional" and directional.direction == (0.0, 0.0, -1.0)
    assert directional.color == (1.0, 0.5, 0.0)


def test_builtin_parameters_are_passed(fake_meshes):
    data = {"meshes": [{"builtin": "sphere", "segments": 9, "radius": 2, "normals": "angle"}]}
    (m,) = parse_scene(data, ".").meshes
    assert m.mesh.name == "sphere"
    assert m.mesh.analytic["params"] == {"segments": 9, "rings": 5, "radius": 2}
    assert m.normals == "angle"


def test_file_is_relative_to_the_scene_file(tmp_path, fake_meshes):
    sub = tmp_path / "scenes"
    (sub / "models").mkdir(parents=True)
    (sub / "models" / "a.obj").write_text("")
    (tmp_path / "b.obj").write_text("")
    text = f'[[meshes]]\nfile = "models/a.obj"\n[[meshes]]\nfile = {str(tmp_path / "b.obj")!r}\n'
    scene = load_scene(_write(sub, text))
    assert [m.mesh.name for m in scene.meshes] == [
        str(sub / "models" / "a.obj"),
        str(tmp_path / "b.obj"),
    ]


# --- messages ---------------------------------------------------------------------------

ERRORS = [
    # (changes to a valid scene, substrings the message must contain)
    ({"render": {"methd": "phong"}}, ["[render] unknown key 'methd'", "allowed: method, size"]),
    ({"render": {"method": "gourad"}}, ["[render] method = 'gourad'", "gouraud", "walia-singh"]),
    ({"render": {"size": [512.5, 10]}}, ["[render] size[0] = 512.5", "whole number"]),
    ({"render": {"size": 512}}, ["[render] size = 512", "list of 2"]),
    ({"render": {"size": [0, 10]}}, ["[render] size[0] = 0", ">= 1"]),
    ({"render": {"samples": True}}, ["[render] samples = True", "whole number"]),
    ({"render": {"samples": -1}}, ["[render] samples = -1", ">= 0"]),
    ({"render": {"samples": "4"}}, ["[render] samples = '4'", "whole number"]),
    ({"render": {"background": [0, 0, 0]}}, ["[render] background = [0, 0, 0]", "4 numbers"]),
    ({"render": {"specular_lut": 1}}, ["[render] specular_lut = 1", "true or false"]),
    ({"render": {"lut_size": 1}}, ["[render] lut_size = 1", "2 to 16384"]),
    ({"render": [1, 2]}, ["render = [1, 2]", "must be a table"]),
    ({"camera": {"fov": 180}}, ["[camera] fov = 180", "<= 179"]),
    ({"camera": {"fov": "wide"}}, ["[camera] fov = 'wide'", "must be a number"]),
    ({"camera": {"eye": [0, 0, 1, 2]}}, ["[camera] eye = [0, 0, 1, 2]", "3 numbers"]),
    ({"camera": {"eye": {"x": 1}}}, ["[camera] eye = {'x': 1}", "list of 3"]),
    ({"camera": {"near": 2, "far": 1}}, ["[camera] far = 1", "greater than near = 2"]),
    ({"camera": {"projection": "fisheye"}}, ["[camera] projection = 'fisheye'", "orthographic"]),
    ({"camera": {"zoom": 2}}, ["[camera] unknown key 'zoom'", "allowed: projection, eye"]),
    ({"lights": {"type": "point"}}, ["lights = {'type': 'point'}", "array of tables"]),
    ({"lights": [{"type": "area"}]}, ["[[lights]] #1 type = 'area'", "directional, point, spot"]),
    ({"lights": [{"type": "point"}]}, ["[[lights]] #1", "point light needs position"]),
    (
        {"lights": [{}, {"type": "point", "position": [0, 0, 1], "direction": [0, 0, -1]}]},
        ["[[lights]] #2 unknown key 'direction' for a point light", "allowed: type, position"],
    ),
    (
        {"lights": [{"position": [0, 0, 1]}]},
        ["[[lights]] #1 unknown key 'position' for a directional light", "direction"],
    ),
    ({"lights": [{"intensity": -0.5}]}, ["[[lights]] #1 intensity = -0.5", ">= 0"]),
    ({"lights": [{"intensity": True}]}, ["[[lights]] #1 intensity = True", "a number"]),
    ({"lights": [{"color": [1, 1, math.inf]}]}, ["[[lights]] #1 color[2] = inf", "finite"]),
    ({"lights": [{"direction": [0, 0, 0]}]}, ["[[lights]] #1 direction = [0.0, 0.0, 0.0]"]),
    ({"lights": ["sun"]}, ["[[lights]] #1 = 'sun'", "must be a table"]),
    (
        {"meshes": [{"builtin": "sphere"}, {"builtin": "sphere", "material": {"shininess": -1}}]},
        ["[[meshes]] #2 [meshes.material] shininess = -1 must be > 0"],
    ),
    (
        {"meshes": [{"builtin": "sphere", "material": {"colour": [1, 0, 0]}}]},
        ["[[meshes]] #1 [meshes.material] unknown key 'colour'", "allowed: color, ambient"],
    ),
    (
        {"meshes": [{"builtin": "sphere", "material": [1, 0, 0]}]},
        ["[[meshes]] #1 material = [1, 0, 0]", "must be a table"],
    ),
    ({"meshes": [{"builtin": "sphere", "normals": "max"}]}, ["#1 normals = 'max'", "angle"]),
    ({"meshes": [{"builtin": "sphere", "midpoints": 3}]}, ["#1 midpoints = 3", "a string"]),
    ({"meshes": [{"builtin": "cube"}]}, ["[[meshes]] #1 builtin = 'cube'", "zigzag, sphere"]),
    (
        {"meshes": [{"builtin": "sphere", "segmnts": 3}]},
        ["#1 unknown key 'segmnts' for builtin 'sphere'", "segments, rings, radius"],
    ),
    ({"meshes": [{"builtin": "sphere", "segments": 17.5}]}, ["segments = 17.5", "whole number"]),
    ({"meshes": [{"builtin": "sphere", "radius": "big"}]}, ["radius = 'big'", "a number"]),
    (
        {"meshes": [{"builtin": "sphere", "segments": 2}]},
        ["#1 (builtin 'sphere') segments = 2 must be >= 3"],
    ),
    ({"meshes": [{"builtin": "wave", "smooth": 1}]}, ["smooth = 1", "true or false"]),
    ({"meshes": [{"file": "a.obj", "builtin": "sphere"}]}, ["[[meshes]] #1 has both", "one"]),
    ({"meshes": [{"normals": "mean"}]}, ["[[meshes]] #1 needs file", "builtin"]),
    ({"meshes": [{"file": "missing.obj"}]}, ["#1 file = 'missing.obj'", "no such file"]),
    ({"meshes": [{"file": 3}]}, ["#1 file = 3", "path"]),
    ({"meshes": [{"file": "a.obj", "segments": 3}]}, ["#1 unknown key 'segments'", "file"]),
    ({"meshes": []}, ["meshes = []", "[[meshes]]"]),
    ({"meshes": {"builtin": "sphere"}}, ["meshes = {'builtin': 'sphere'}", "array of tables"]),
    ({"meshes": [5]}, ["[[meshes]] #1 = 5", "must be a table"]),
    ({"meshes": [{"builtin": "sphere"}], "materials": {}}, ["unknown key 'materials'", "render"]),
]


@pytest.mark.parametrize(("changes", "expected"), ERRORS, ids=[str(e[1][0]) for e in ERRORS])
def test_error_messages_name_key_and_value(tmp_path, fake_meshes, changes, expected):
    with pytest.raises(SceneError) as info:
        parse_scene({**SPHERE, **changes}, tmp_path, source="scene.toml")
    message = str(info.value)
    assert message.startswith("scene.toml: ")
    for part in expected:
        assert part in message, message


def test_missing_meshes_table(fake_meshes):
    with pytest.raises(SceneError, match=r"^s\.toml: the scene has no mesh; add a \[\[meshes\]\]"):
        parse_scene({"render": {}}, ".", source="s.toml")


def test_mesh_reader_error_is_labelled(tmp_path, fake_meshes):
    (tmp_path / "a.ply").write_text("")
    with pytest.raises(SceneError, match=r"\[\[meshes\]\] #1 file = 'a\.ply': a\.ply: cannot"):
        parse_scene({"meshes": [{"file": "a.ply"}]}, tmp_path, source="scene.toml")


def test_not_a_dict():
    with pytest.raises(SceneError, match="table of tables, not list"):
        parse_scene([1, 2], ".")  # type: ignore[arg-type]


# --- load_scene -------------------------------------------------------------------------


def test_load_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(SceneError, match="not found") as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_load_directory(tmp_path):
    with pytest.raises(SceneError) as info:
        load_scene(tmp_path)
    assert str(info.value) == f"{tmp_path}: is a directory, not a scene file"


def test_load_syntax_error_gives_line_and_column(tmp_path):
    path = _write(tmp_path, "[render]\nsamples = 4\nmethod = phong\n")
    with pytest.raises(SceneError, match=r"TOML syntax error: .*line 3, column 10") as info:
        load_scene(path)
    assert str(info.value).startswith(f"{path}: ")


def test_load_not_utf8(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_bytes(b'[render]\nmethod = "\xff"\n')
    with pytest.raises(SceneError, match="not UTF-8"):
        load_scene(path)


def test_load_error_is_prefixed_with_the_path(tmp_path, fake_meshes):
    path = _write(tmp_path, '[render]\nmethd = "phong"\n[[meshes]]\nbuiltin = "sphere"\n')
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(info.value).startswith(f"{path}: [render] unknown key 'methd'; allowed: method")


# --- fuzz: any dict gives a Scene or a GlshadeError -------------------------------------

ALL_KEYS = sorted(
    {
        *sf.TOP_KEYS,
        *sf.RENDER_KEYS,
        *sf.CAMERA_KEYS,
        *sf.MATERIAL_KEYS,
        *sf.LIGHT_KEYS["directional"],
        *sf.LIGHT_KEYS["point"],
        *sf.MESH_KEYS,
        *(k for p in FAKE_PARAMS.values() for k in p),
        "junk",
        "",
    }
)
WORDS = sorted(
    {
        "walia-singh",
        "phong",
        "flat",
        "screen",
        "back",
        "perspective",
        "orthographic",
        "directional",
        "point",
        "mean",
        "angle",
        "adaptive",
        "quadratic",
        "sphere",
        "zigzag",
        "wave",
        "a.obj",
        "missing.obj",
        "a.ply",
        "",
        "\x00",
        "..",
    }
)

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-3, max_value=600),
    st.integers(),
    st.sampled_from([10**400, -(10**400), 2**63]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-2, max_value=50),
    st.sampled_from(WORDS),
    st.text(max_size=5),
)
keys = st.one_of(st.sampled_from(ALL_KEYS), st.integers(0, 2), st.text(max_size=3))


def _vectors(n: int):
    return st.lists(
        st.one_of(st.integers(-2, 5), st.floats(-2, 5), scalars), min_size=n, max_size=n
    )


values = st.recursive(
    st.one_of(scalars, _vectors(2), _vectors(3), _vectors(4)),
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.tuples(inner, inner),
        st.dictionaries(keys, inner, max_size=5),
    ),
    max_leaves=12,
)


plausible = st.one_of(
    st.sampled_from(WORDS),
    st.integers(-1, 600),
    st.floats(-1, 50),
    st.booleans(),
    st.lists(st.one_of(st.integers(-2, 5), st.floats(-2, 5)), min_size=2, max_size=4),
)
# Mostly real keys with plausible values, so that the deep checks are reached too.
field_values = st.one_of(plausible, plausible, plausible, values)


def _table_of(names) -> st.SearchStrategy:
    names = st.sampled_from(sorted(names))
    good = st.dictionaries(names, field_values, max_size=5)
    return st.one_of(good, good, good, st.dictionaries(st.one_of(names, keys), values, max_size=5))


light_tables = st.one_of(
    _table_of(sf.LIGHT_KEYS["point"]),
    _table_of(sf.LIGHT_KEYS["directional"]),
    st.fixed_dictionaries({"type": st.just("point"), "position": field_values}),
)
mesh_tables = st.one_of(
    st.fixed_dictionaries(
        {"builtin": st.sampled_from(sorted(FAKE_PARAMS))},
        optional={
            "segments": field_values,
            "radius": field_values,
            "smooth": field_values,
            "material": _table_of(sf.MATERIAL_KEYS),
            "normals": field_values,
        },
    ),
    st.fixed_dictionaries(
        {"file": st.sampled_from(["a.obj", "a.ply", "missing.obj", "", "\x00x"])},
        optional={"material": _table_of(sf.MATERIAL_KEYS), "midpoints": field_values},
    ),
    _table_of(sf.MESH_KEYS),
    values,
)
scenes = st.one_of(
    st.fixed_dictionaries(
        {},
        optional={
            "render": st.one_of(_table_of(sf.RENDER_KEYS), _table_of(sf.RENDER_KEYS), values),
            "camera": st.one_of(_table_of(sf.CAMERA_KEYS), _table_of(sf.CAMERA_KEYS), values),
            "lights": st.one_of(st.lists(light_tables, max_size=3), values),
            "meshes": st.one_of(st.lists(mesh_tables, min_size=1, max_size=3), values),
        },
    ),
    st.dictionaries(keys, values, max_size=5),
)


@settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(data=scenes)
@pytest.mark.slow
def test_fuzz_parse_scene_returns_scene_or_glshade_error(tmp_path, data):
    (tmp_path / "a.obj").write_text("")
    (tmp_path / "a.ply").write_text("")
    patches = _patches()
    for p in patches:
        p.start()
    try:
        try:
            result = parse_scene(data, tmp_path, source="fuzz.toml")
        except GlshadeError as e:
            assert str(e).startswith("fuzz.toml: ")
        else:
            assert isinstance(result, Scene)
    finally:
        for p in patches:
            p.stop()


# --- with the real glshade.meshes -------------------------------------------------------


def test_real_builtin_sphere_is_the_papers_136_triangles():
    scene = parse_scene({"meshes": [{"builtin": "sphere", "segments": 17, "rings": 5}]}, ".")
    assert scene.meshes[0].mesh.faces.shape == (136, 3)


def test_real_builtin_zigzag_and_unknown_parameter():
    from glshade.meshes import BUILTINS, builtin_parameters

    assert parse_scene({"meshes": [{"builtin": "zigzag"}]}, ".").meshes[0].mesh.faces.shape == (
        8,
        3,
    )
    with pytest.raises(SceneError) as info:
        parse_scene({"meshes": [{"builtin": "sphere", "bogus": 1}]}, ".", source="s.toml")
    message = str(info.value)
    assert "s.toml: [[meshes]] #1 unknown key 'bogus'" in message
    for key in builtin_parameters("sphere"):
        assert key in message
    assert set(BUILTINS) >= {"zigzag", "sphere", "icosphere", "torus", "wave"}


def test_real_file_mesh_written_with_trimesh(tmp_path):
    import trimesh

    trimesh.creation.box().export(tmp_path / "box.obj")
    _write(tmp_path, '[[meshes]]\nfile = "box.obj"\n[meshes.material]\ncolor = [1, 0, 0]\n')
    scene = load_scene(tmp_path / "scene.toml")
    (m,) = scene.meshes
    assert m.mesh.faces.shape == (12, 3)
    assert np.allclose(m.mesh.bounds, [[-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]])
    assert m.material.color == (1.0, 0.0, 0.0)
