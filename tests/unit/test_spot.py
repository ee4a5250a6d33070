"""Spot lights without GL: the cone of glTF's KHR_lights_punctual by hand, the checks of
the API, the scene file and the command line, the oracle on a plane under a spot light,
and the programs of scenes without a spot light (the same as before spot lights were).

The by-hand cone is written here from the KHR extension's reference implementation, never
through :mod:`glshade.scene.spot`."""

from __future__ import annotations

import argparse
import math
import re
import tomllib

import by_hand as bh
import numpy as np
import pytest

from glshade import Light, Material, cpu
from glshade.errors import SceneError
from glshade.gpu.preprocess import specialize
from glshade.gpu.shaders import program_sources
from glshade.methods import all_methods
from glshade.methods.variant import choose_variant, ordered_lights
from glshade.scene import camera as camera_mod
from glshade.scene import poses, spot
from glshade.scene.loader import parse_scene
from glshade.tools.args import parse_light

HEIGHT, INNER, OUTER = bh.SPOT_HEIGHT, bh.SPOT_INNER, bh.SPOT_OUTER
khr_factor, down_spot, plane_case = bh.khr_factor, bh.down_spot, bh.spot_plane


def test_the_cone_factor_is_the_khr_formula_at_given_angles():
    light = down_spot()
    angles = np.array([0.0, 10.0, 15.0, 20.0, 25.0, 30.0, 34.9, 35.0, 40.0, 80.0])
    p = np.stack([HEIGHT * np.tan(np.radians(angles)), np.zeros(10), np.zeros(10)], axis=1)
    got = spot.cone_factor(light, p)
    want = khr_factor(np.cos(np.radians(angles)))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    assert got[0] == got[1] == 1.0 and got[2] == pytest.approx(1.0)  # inside inner: full
    assert (got[7:] == 0.0).all() and 0.0 < got[6] < 1e-3  # outer and beyond: dark
    # halfway in cos between inner and outer, the factor is 1/4 (the square of 1/2)
    half = 0.5 * (math.cos(math.radians(INNER)) + math.cos(math.radians(OUTER)))
    q = np.array([[HEIGHT * math.tan(math.acos(half)), 0.0, 0.0]])
    assert spot.cone_factor(light, q)[0] == pytest.approx(0.25, abs=1e-12)


def test_the_cone_of_a_tiny_span_takes_gltfs_floor():
    light = Light("spot", position=(0, 0, 1), direction=(0, 0, -1), inner_angle=10.0,
                  outer_angle=10.01)  # fmt: skip
    scale, offset = spot.cone(10.0, 10.01)
    assert scale == 1000.0  # 1 / max(0.001, cos(10) - cos(10.01)): the floor
    assert offset == pytest.approx(-math.cos(math.radians(10.01)) * 1000.0)
    cd = np.cos(np.radians([5.0, 9.0, 10.0, 11.0]))
    p = np.stack([np.tan(np.radians([5.0, 9.0, 10.0, 11.0])), np.zeros(4), np.zeros(4)], axis=1)
    np.testing.assert_allclose(spot.cone_factor(light, p), khr_factor(cd, 10.0, 10.01))


def test_distance_falloff_is_inverse_square_times_the_range_window():
    light = down_spot(attenuation="inverse-square", range=4.0)
    p = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, -1.5], [0.0, 0.0, -3.0], [0.0, 0.0, HEIGHT]])
    d = np.array([1.0, 3.0, 4.5, 0.0])
    window = np.clip(1 - (d / 4.0) ** 4, 0, 1)
    want = np.where(d > 0, window / np.where(d > 0, d, 1) ** 2, 0.0)
    np.testing.assert_allclose(spot.distance_factor(light, p), want, rtol=1e-12)
    assert spot.distance_factor(down_spot(), p) == 1.0  # off by default
    near = spot.light_factor(down_spot(range=2.0), p)  # the window alone, no 1 / d^2
    np.testing.assert_allclose(near, [1 - (1 / 2) ** 4, 0.0, 0.0, 0.0])


@pytest.mark.parametrize(
    "kw, key",
    [
        ({"inner_angle": 20.0, "outer_angle": 20.0}, "light.inner_angle"),  # empty falloff
        ({"inner_angle": 30.0, "outer_angle": 20.0}, "light.inner_angle"),
        ({"outer_angle": 90.5}, "light.outer_angle"),
        ({"outer_angle": 0.0, "inner_angle": 0.0}, "light.outer_angle"),
        ({"inner_angle": -1.0}, "light.inner_angle"),
        ({"direction": (0.0, 0.0, 0.0)}, "light.direction"),  # no axis
        ({"attenuation": "linear"}, "light.attenuation"),
        ({"range": 0.0}, "light.range"),
        ({"outer_angle": float("nan")}, "light.outer_angle"),
    ],
)
def test_a_bad_spot_is_a_scene_error_naming_the_key(kw, key):
    args = {"position": (0, 0, 2), "direction": (0, 0, -1), "inner_angle": 10.0}
    args.update(kw)
    with pytest.raises(SceneError, match=key.replace(".", r"\.")):
        Light("spot", **args)


def test_the_falloff_keys_belong_to_spot_lights_only():
    with pytest.raises(SceneError, match="spot lights only"):
        Light("point", position=(0, 0, 2), attenuation="inverse-square")
    with pytest.raises(SceneError, match="spot lights only"):
        Light(range=3.0)
    assert Light("spot", outer_angle=90.0, inner_angle=89.0).outer_angle == 90.0


SPOT_TOML = """
[[lights]]
type = "spot"
position = [0, 0, 3]
direction = [0, 0, -1]
{extra}
[[meshes]]
builtin = "sphere"
"""


def test_the_scene_file_reads_a_spot_light():
    extra = 'inner_angle = 12\nouter_angle = 30\nintensity = 2\nattenuation = "inverse-square"\n'
    scene = parse_scene(tomllib.loads(SPOT_TOML.format(extra=extra)))
    (light,) = scene.lights
    assert (light.type, light.position, light.direction) == ("spot", (0, 0, 3), (0, 0, -1))
    assert (light.inner_angle, light.outer_angle, light.intensity) == (12.0, 30.0, 2.0)
    assert light.attenuation == "inverse-square" and light.range is None


@pytest.mark.parametrize(
    "extra, words",
    [
        ("inner_angle = 20\nouter_angle = 20", "[[lights]] #1 inner_angle = 20 must be smaller"),
        ("outer_angle = 91", "[[lights]] #1 outer_angle = 91 must be in (0, 90]"),
        ("inner_angle = 5", "a spot light needs outer_angle"),
        ("outer_angle = 30\ncone = 3", "unknown key 'cone'"),
        ('outer_angle = "wide"', "outer_angle"),
    ],
)
def test_a_bad_spot_in_the_scene_file_names_the_table_and_key(extra, words):
    with pytest.raises(SceneError) as info:
        parse_scene(tomllib.loads(SPOT_TOML.format(extra=extra)))
    assert words in str(info.value)


def test_a_point_light_may_not_take_a_cone_in_the_scene_file():
    text = '[[lights]]\ntype = "point"\nposition = [0, 0, 3]\nouter_angle = 30\n'
    with pytest.raises(SceneError, match="unknown key 'outer_angle'"):
        parse_scene(tomllib.loads(text))


def test_the_command_line_spot_syntax():
    light = parse_light("spot:0,0,3:0,0,-1:10,25:0.5")
    assert light == Light(
        "spot",
        position=(0, 0, 3),
        direction=(0, 0, -1),
        inner_angle=10.0,
        outer_angle=25.0,
        intensity=0.5,
    )
    assert parse_light("s:1,2,3:0,-1,0:0,40").intensity == 1.0
    for bad, words in [
        ("spot:0,0,3:0,0,-1", "spot:X,Y,Z:DX,DY,DZ:INNER,OUTER[:I]"),
        ("spot:0,0,3:0,0,-1:20", "INNER,OUTER"),
        ("spot:0,0,3:0,0,0:5,20", "light.direction"),
        ("spot:0,0,3:0,0,-1:20,20", "light.inner_angle"),
    ]:
        with pytest.raises(argparse.ArgumentTypeError, match=words.replace("[", r"\[")):
            parse_light(bad)


def test_spot_lights_come_last_in_the_shaders_order():
    s, p, d = down_spot(), Light("point", position=(1, 1, 1)), Light()
    assert ordered_lights((s, p, d, s)) == (d, p, s, s)


def test_a_turned_spot_turns_its_axis_and_a_pose_record_keeps_its_cone():
    light = down_spot()
    rot = camera_mod.rotation(np.array([0.0, 1.0, 0.0]), math.radians(90.0))
    (moved,) = camera_mod.orbit_lights((light,), rot, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(moved.direction, rot @ np.array(light.direction), atol=1e-12)
    np.testing.assert_allclose(moved.position, rot @ np.array(light.position), atol=1e-12)
    rec = poses._light_record(light)
    assert rec["inner_angle"] == INNER and rec["outer_angle"] == OUTER
    assert "position" in rec and "direction" in rec and "range" not in rec
    assert "outer_angle" not in poses._light_record(Light())
    ranged = down_spot(range=5.0, attenuation="inverse-square")
    for li in (light, ranged):  # read back as transforms.json's reader does
        assert Light(**poses._light_record(li)) == li


# -- the oracle under a spot light ------------------------------------------------------------
@pytest.mark.parametrize("method", ["phong", "lee-jen", "walia-singh"])
def test_the_oracle_lights_exactly_the_cone_of_a_spot_light(method):
    scene, expected, angle, inside, ambient = plane_case(method)
    got = cpu.render(scene).color[..., :3]
    dark = inside & (angle > OUTER)
    lit = inside & (angle < OUTER)
    assert dark.sum() > 100 and (inside & (angle < INNER)).sum() > 50
    np.testing.assert_array_equal(got[dark], np.broadcast_to(ambient, got[dark].shape))
    assert (got[lit] > ambient).all()
    # the plane's normal is exact everywhere: N.L = cd per pixel, or walia-singh's B_d of
    # the keypoint cosines times the cone factor at the pixel
    np.testing.assert_allclose(got[inside], expected[inside], rtol=0, atol=1e-12)


# -- without a spot light, the programs of before ------------------------------------------------
def _variant(method, lights, specular=0.5, controls="cpu"):
    scene, *_ = plane_case(method.name)
    scene = scene.with_render(controls=controls)
    mat = Material(specular=specular)
    frame = camera_mod.resolve(scene.camera, scene.bounds, (48, 48), scene.points)
    return choose_variant(scene.render, lights, mat, frame, method=method, triangles=1)


@pytest.mark.parametrize("method", all_methods(), ids=lambda m: m.name)
def test_a_scene_without_spot_lights_compiles_no_spot_code(method):
    lights = (Light(), Light("point", position=(1, 2, 3)))
    for controls in ("cpu", "gpu"):
        v = _variant(method, lights, controls=controls)
        assert "N_SPOT" not in v.defines and v.n_spot == 0
        text = "".join(specialize(s) for s in program_sources("shade.glsl", v.defines).values())
        code = re.sub(r"//.*", "", text)  # the comments may speak of spot lights
        assert not re.search(r"spot|light_factor", code, re.IGNORECASE)
    v = _variant(method, (*lights, down_spot()))
    assert v.defines["N_SPOT"] == 1 and v.n_spot == 1 and v.n_point == 1
    text = specialize(program_sources("shade.glsl", v.defines)["fragment_shader"])
    assert "uniform vec3 u_spot_pos[1];" in text and "light_factor(" in text
    assert "1 spot light(s)" in " ".join(v.effects)


def test_walia_singh_takes_the_position_per_pixel_only_with_a_spot_light():
    ws = next(m for m in all_methods() if m.name == "walia-singh")
    assert not _variant(ws, (Light(),)).needs_position
    assert not _variant(ws, (Light("point", position=(0, 0, 2)),)).needs_position
    assert _variant(ws, (down_spot(),)).needs_position
