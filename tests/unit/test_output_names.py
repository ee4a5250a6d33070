"""One line, never a traceback: what a user or the environment can do to the command line
(files where folders belong, full disks, closed streams, bad addresses, deep TOML), batch
output names that must not collide, and the --debug switch."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from glshade.errors import SceneError
from glshade.imaging.image import save_image
from glshade.tools import batch
from glshade.tools.batch.planning import output_stems

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


# --- output names --------------------------------------------------------------------------


def test_a_dedup_suffix_never_meets_an_input_named_like_it(tmp_path):
    for d in ("a", "b", "c"):
        (tmp_path / d).mkdir()
    (tmp_path / "a" / "x.obj").write_text(TRI)
    (tmp_path / "b" / "x-2.obj").write_text(TRI)
    (tmp_path / "c" / "x.obj").write_text(TRI)
    srcs = batch.expand_inputs(
        [str(tmp_path / d / n) for d, n in (("a", "x.obj"), ("b", "x-2.obj"), ("c", "x.obj"))]
    )
    names = [Path(j.output).name for j in batch.plan(srcs, tmp_path / "out")]
    assert names == ["x.png", "x-2.png", "x-3.png"]  # was x, x-2, x-2: one file, two "ok"


def test_output_stems_keep_every_output_apart():
    # case-folded (macOS, Windows), every sweep suffix, numbered repeats
    assert output_stems(["A", "a", "a", "a-2"], ["_phong", "_flat"], ".png") == [
        "A",
        "a-3",
        "a-4",
        "a-2",
    ]
    stems = output_stems(["s_phong", "s"], ["", "_phong"], ".png")  # s + _phong = s_phong
    names = {(st + sf).casefold() for st in stems for sf in ["", "_phong"]}
    assert len(names) == 4 and stems[0] == "s_phong"


def test_long_input_names_fit_the_file_system_and_stay_apart(tmp_path):
    long = "m" * 240
    stems = output_stems([long + "1", long + "2"], ["_walia-singh_l0_v000"], ".png")
    assert stems[0] != stems[1]
    for st in stems:
        assert len(os.fsencode(st + "_walia-singh_l0_v000.png")) <= 255 - 8


def test_a_repeated_method_is_refused(tmp_path):
    with pytest.raises(SceneError, match="--methods lists 'phong' twice"):
        batch.plan(batch.expand_inputs(["builtin:zigzag"]), tmp_path, methods=["phong", "phong"])


def test_a_file_name_near_255_bytes_is_written(tmp_path):
    import numpy as np

    name = "n" * 251 + ".png"  # 255 bytes: the temporary name must not be longer
    save_image(tmp_path / name, np.ones((2, 2, 4), np.float32))
    assert os.listdir(tmp_path) == [name]
