"""Spot lights on the command line: ``--light spot:...`` renders and ``--explain`` names
the spot light; a bad cone is argparse's refusal naming the key; ``batch --lights`` sets
take spot lights too."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import cli
from PIL import Image

from glshade.errors import SceneError
from glshade.tools.batch import parse_light_set


def test_render_takes_a_spot_light_and_explain_names_it(tmp_path):
    out = tmp_path / "spot.png"
    p = cli(
        "render", "--builtin", "zigzag", "-o", out, "--size", "32x32", "--samples", "0",
        "--light", "spot:0,0,4:0,0,-1:5,12", "--explain",
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "1 spot light(s)" in p.stdout
    rgb = np.asarray(Image.open(out))[..., :3].astype(int)
    # a 12-degree cone from 4 units up lights a disc of radius ~0.85 of the 4 x 2 zigzag:
    # the centre is lit, the corners are not
    assert rgb[16, 16].sum() > rgb[2, 2].sum() + 30


def test_a_bad_spot_light_is_an_argument_error_naming_the_key(tmp_path):
    p = cli(
        "render", "--builtin", "zigzag", "-o", tmp_path / "x.png", "--size", "8x8",
        "--light", "spot:0,0,4:0,0,-1:12,12",
    )  # fmt: skip
    # argparse's refusal of a bad option value, as for any --light: usage, then one line
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    last = p.stderr.strip().splitlines()[-1]
    assert "argument --light: light 'spot:0,0,4:0,0,-1:12,12'" in last
    assert "light.inner_angle = 12 must be smaller than light.outer_angle = 12" in last


def test_batch_light_sets_take_spot_lights():
    lights = parse_light_set("directional:0,0,-1+spot:0,0,3:0,-1,-1:10,30:0.5")
    assert [li.type for li in lights] == ["directional", "spot"]
    assert lights[1].outer_angle == 30.0 and lights[1].intensity == 0.5
    with pytest.raises(SceneError, match="outer_angle"):
        parse_light_set("spot:0,0,3:0,0,-1:10,95")
