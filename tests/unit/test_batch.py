"""glshade batch: inputs, the sweep plan, turntable cameras, the three executors (this
process, a spawn pool, a real Dask LocalCluster), the manifest, resuming — and memory and
GL objects over many renders in one process."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from glshade.errors import BackendError, SceneError
from glshade.gpu import context
from glshade.scene.model import Camera
from glshade.tools import batch

# --- inputs and plan ---------------------------------------------------------------------


def test_expand_inputs_kinds_order_and_bad_inputs(inputs, tmp_path):
    srcs = batch.expand_inputs(
        [
            str(inputs),
            str(inputs / "**" / "*.obj"),
            "builtin:sphere:segments=17,rings=5",
            "builtin:cube",
            str(tmp_path / "missing.obj"),
            str(tmp_path / "empty"),
            str(tmp_path / "*.stl"),
        ]
    )
    got = [(s.kind, s.stem) for s in srcs]
    assert got == [
        ("mesh", "broken"),  # directory: sorted, mesh and scene files only, top level
        ("scene", "scene"),
        ("mesh", "tetra"),
        ("mesh", "broken"),  # recursive glob
        ("mesh", "deep"),
        ("mesh", "tetra"),
        ("builtin", "sphere_segments17_rings5"),
        ("invalid", "cube"),
        ("invalid", "missing"),
        ("invalid", "empty"),
        ("invalid", "glob"),
    ]
    assert srcs[6].params == (("segments", 17), ("rings", 5))
    assert "not a builtin mesh" in srcs[7].error
    assert srcs[8].error.endswith("missing.obj: no such file")
    assert "no mesh or scene files" in srcs[9].error
    assert "matches no files" in srcs[10].error
    deep = batch.expand_inputs([str(inputs)], recursive=True)
    assert [s.stem for s in deep] == ["broken", "scene", "deep", "tetra"]


def test_plan_every_combination_named_apart(tmp_path):
    srcs = batch.expand_inputs(["builtin:zigzag", "builtin:sphere", "builtin:zigzag"])
    jobs = batch.plan(
        srcs,
        tmp_path,
        methods=["phong", "flat"],
        light_sets=["directional:0,0,-1", "point:1,2,3:0.5+dir:-1,-1,-1"],
        turntable=3,
        size=(32, 16),
        samples=0,
    )
    assert len(jobs) == 3 * 2 * 2 * 3
    assert len({j.output for j in jobs}) == len(jobs)
    names = [os.path.basename(j.output) for j in jobs]
    assert names[:4] == [
        "zigzag_phong_l0_v000.png",
        "zigzag_phong_l0_v001.png",
        "zigzag_phong_l0_v002.png",
        "zigzag_phong_l1_v000.png",
    ]
    assert names[-1] == "zigzag-2_flat_l1_v002.png"  # a repeated stem is told apart
    j = jobs[4]
    assert j.params == {
        "method": "phong",
        "light_set": 1,
        "lights": "point:1,2,3:0.5+dir:-1,-1,-1",
        "view": 1,
        "views": 3,
        "azimuth": 120.0,
        "light_frame": "world",
        "size": [32, 16],
        "samples": 0,
    }
    assert [li.type for li in j.lights] == ["point", "directional"]
    assert j.lights[0].position == (1.0, 2.0, 3.0) and j.lights[0].intensity == 0.5
    plain = batch.plan(srcs[:1], tmp_path)
    assert [os.path.basename(j.output) for j in plain] == ["zigzag.png"]


@pytest.mark.parametrize(
    ("views", "first", "last"),
    [
        (1, "v000", "v000"),
        (1000, "v000", "v999"),
        (1001, "v0000", "v1000"),
        (12345, "v00000", "v12344"),
    ],
)
def test_view_numbers_are_padded_so_the_names_sort_in_view_order(tmp_path, views, first, last):
    jobs = batch.plan(batch.expand_inputs(["builtin:sphere"]), tmp_path, views=views, size=(8, 8))
    names = [os.path.basename(j.output) for j in jobs]
    assert names[0] == f"sphere_{first}.png" and names[-1] == f"sphere_{last}.png"
    assert names == sorted(names) and len(set(map(len, names))) == 1
    assert [j.view for j in jobs] == list(range(views))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"methods": ["phong", "gooroud"]}, "'gooroud' is not a method"),
        ({"light_sets": ["sun:1,2,3"]}, "--lights 'sun:1,2,3'"),
        ({"turntable": 0}, "--turntable 0"),
        ({"elevation": 95.0}, "--elevation"),
        ({"size": (0, 4)}, "render.size[0] = 0"),
        ({"fmt": "jpg"}, "--format 'jpg'"),
    ],
)
def test_plan_rejects_bad_options(tmp_path, kwargs, message):
    with pytest.raises(SceneError) as info:
        batch.plan(batch.expand_inputs(["builtin:zigzag"]), tmp_path, **kwargs)
    assert message in str(info.value)


def test_orbit_turns_about_the_up_axis_and_sets_elevation():
    cam = Camera(eye=(1.0, 2.0, 5.0), target=(1.0, 0.0, 1.0), up=(0.0, 0.0, 1.0))
    v0 = np.subtract(cam.eye, cam.target)
    for azimuth in (0.0, 90.0, 225.0):
        moved, rot = batch.orbit(cam, azimuth)
        v = np.subtract(moved.eye, moved.target)
        assert moved.target == cam.target and moved.up == cam.up
        assert np.linalg.norm(v) == pytest.approx(np.linalg.norm(v0))
        assert v[2] == pytest.approx(v0[2])  # height along up is kept
        turn = math.degrees(math.atan2(v[1], v[0]) - math.atan2(v0[1], v0[0])) % 360.0
        assert turn == pytest.approx(azimuth % 360.0, abs=1e-9)
        assert np.allclose(rot @ v0, v)
    high, _ = batch.orbit(cam, 0.0, elevation_deg=30.0)
    v = np.subtract(high.eye, high.target)
    assert math.degrees(math.asin(v[2] / np.linalg.norm(v))) == pytest.approx(30.0)
    assert np.linalg.norm(v) == pytest.approx(np.linalg.norm(v0))


def test_turntable_lights_follow_the_camera_or_stay(tmp_path):
    src = batch.expand_inputs(["builtin:sphere"])
    for frame, follows in (("camera", True), ("world", False)):
        jobs = batch.plan(src, tmp_path, turntable=4, light_frame=frame, size=(16, 16))
        first, quarter = (batch.build_scene(j) for j in jobs[:2])
        for s in (first, quarter):
            assert s.camera is not None
        eye0 = np.subtract(first.camera.eye, first.camera.target)
        eye1 = np.subtract(quarter.camera.eye, quarter.camera.target)
        assert np.dot(eye0, eye1) == pytest.approx(0.0, abs=1e-9)  # 90 degrees apart
        d0 = np.asarray(first.lights[0].direction)
        d1 = np.asarray(quarter.lights[0].direction)
        if follows:  # same angle to the eye in every view
            assert np.dot(d1, eye1) == pytest.approx(np.dot(d0, eye0))
            assert not np.allclose(d0, d1)
        else:
            assert np.allclose(d0, d1)


def test_no_gl_stops_the_run_with_the_reason(monkeypatch, tmp_path):
    def no_context(*args, **kwargs):
        raise RuntimeError("simulated: no EGL display")

    # the context module, not the renderer's name for its function: a pytester run in
    # this session (tests/unit/test_testing.py) drops and re-imports glshade.gpu.renderer,
    # while glshade.gpu.context stays the one module every copy looks up at call time
    monkeypatch.setattr(context, "_create", no_context)
    jobs = batch.plan(batch.expand_inputs(["builtin:zigzag"]), tmp_path, turntable=2)
    with pytest.raises(BackendError, match="simulated: no EGL display"):
        batch.run_jobs(jobs, workers=1, progress=False)
    assert not any(os.path.exists(j.output) for j in jobs)


@pytest.mark.parametrize("cull", [None, "none", "back", "auto"])
def test_cull_reaches_the_jobs_their_scenes_and_the_manifest(tmp_path, cull):
    from glshade.tools.batch.scenes import MESH_CULL, build_scene

    jobs = batch.plan(batch.expand_inputs(["builtin:sphere"]), tmp_path, turntable=2, cull=cull)
    assert all(j.cull == cull for j in jobs)
    assert ("cull" in jobs[0].params) == (cull is not None)
    # a builtin or mesh file renders with MESH_CULL unless the option says otherwise
    assert build_scene(jobs[0]).render.cull == (cull or MESH_CULL) and MESH_CULL == "auto"


def test_an_unknown_cull_is_refused_by_name(tmp_path):
    with pytest.raises(SceneError, match="cull"):
        batch.plan(batch.expand_inputs(["builtin:sphere"]), tmp_path, cull="front")


@pytest.mark.parametrize(("jobs", "workers"), [(200, 2), (1000, 4), (37, 2), (5, 3)])
def test_default_chunks_shrink_at_the_tail(jobs, workers):
    """The default chunking (guided): chunks of the default size while work is plentiful,
    then none larger than the jobs left over twice the workers; every job once, in order."""
    from glshade.tools.batch import runner

    size = runner._chunk_size(jobs, workers)
    chunks = runner._chunks(list(range(jobs)), size, workers)
    assert [j for c in chunks for j in c] == list(range(jobs))
    left = jobs
    for c in chunks:
        assert 1 <= len(c) == min(size, math.ceil(left / (2 * workers)))
        left -= len(c)
    assert len(chunks[-1]) == 1
    sizes = [len(c) for c in chunks]
    assert sizes == sorted(sizes, reverse=True)


def test_a_chunk_size_given_is_kept_to_the_end():
    from glshade.tools.batch import runner

    assert [len(c) for c in runner._chunks(list(range(10)), 3)] == [3, 3, 3, 1]
