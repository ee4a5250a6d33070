"""batch as a dataset generator that vision pipelines can trust: one lighting for every
view, the depth encoding chosen before the first view, a folder whose inputs are never
overwritten and whose transforms.json always matches its manifest."""

from __future__ import annotations

import json

import numpy as np
import pytest

from glshade.scene.model import Light
from glshade.scene.poses import read_transforms
from glshade.tools import batch

SPHERE = "builtin:sphere:segments=24,rings=8"


def _run(out, renderer, **kw):
    kw.setdefault("size", (40, 30))
    kw.setdefault("samples", 0)
    jobs = batch.plan(batch.expand_inputs([kw.pop("spec", SPHERE)]), out, **kw)
    return jobs, batch.run_jobs(jobs, workers=1, progress=False, renderer=renderer)


@pytest.mark.parametrize("kind", [{"views": 5}, {"turntable": 4}])
def test_lights_are_identical_across_frames_by_default(glshade_gl, tmp_path, kind):
    lights = ("directional:-1,-0.5,-1+point:2,3,1:0.5",)
    jobs, s = _run(tmp_path, glshade_gl, light_sets=lights, **kind)
    assert s.failed == 0
    want = batch.parse_light_set(lights[0])
    seen = [batch.build_scene(j).lights for j in jobs]
    assert all(li == want for li in seen)
    # transforms.json records them once, at the top, in world coordinates
    doc = json.loads((tmp_path / "transforms.json").read_text())
    assert [Light(**{k: tuple(v) if isinstance(v, list) else v for k, v in rec.items()})
            for rec in doc["glshade"]["lights"]] == list(want)  # fmt: skip
    assert all("lights" not in f["glshade"] for f in doc["frames"])
    assert all(p.lights == want for p in read_transforms(tmp_path / "transforms.json"))
    # the cameras did move
    assert len({f["transform_matrix"][0][3] for f in doc["frames"]}) == len(jobs)


def test_light_frame_camera_stays_an_option(tmp_path):
    jobs = batch.plan(batch.expand_inputs([SPHERE]), tmp_path, views=3, light_frame="camera")
    dirs = [batch.build_scene(j).lights[0].direction for j in jobs]
    assert not np.allclose(dirs[0], dirs[1])
