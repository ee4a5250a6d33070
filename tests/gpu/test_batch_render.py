"""glshade batch: inputs, the sweep plan, turntable cameras, the three executors (this
process, a spawn pool, a real Dask LocalCluster), the manifest, resuming — and memory and
GL objects over many renders in one process."""

from __future__ import annotations

import argparse
import gc
import json
import os
from dataclasses import replace

import numpy as np
import pytest

import glshade
from glshade.imaging.image import to_uint8
from glshade.scene.model import Light
from glshade.testing import (
    GLObjectTracker,
    assert_image_close,
    image_uint8,
    renderer_cache_sizes,
    renderer_cached_objects,
    rss_bytes,
)
from glshade.tools import batch


def parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    batch.configure_parser(p)
    return p.parse_args(argv)


def manifest(path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


# --- rendering ---------------------------------------------------------------------------


def expected_png(renderer, job) -> np.ndarray:
    return to_uint8(renderer.render(batch.build_scene(job)).color)


def test_in_process_run_manifest_errors_and_resume(glshade_gl, inputs, tmp_path):
    out = tmp_path / "out"
    srcs = batch.expand_inputs([str(inputs), "builtin:zigzag", str(tmp_path / "nope.ply")])
    jobs = batch.plan(srcs, out, methods=["phong", "walia-singh"], size=(32, 32), samples=0)
    s = batch.run_jobs(jobs, workers=1, renderer=glshade_gl, progress=False)
    assert (s.planned, s.ok, s.failed, s.skipped) == (10, 6, 3, 0)
    rows = manifest(out / "manifest.jsonl")
    assert len(rows) == 9
    ok = [r for r in rows if r["status"] == "ok"]
    bad = [r for r in rows if r["status"] == "error"]
    assert sorted(os.path.basename(r["output"]) for r in ok) == [
        "scene_phong.png",
        "scene_walia-singh.png",
        "tetra_phong.png",
        "tetra_walia-singh.png",
        "zigzag_phong.png",
        "zigzag_walia-singh.png",
    ]
    assert [r["input"].endswith("nope.ply") for r in bad].count(True) == 1  # once, not per method
    broken = [r for r in bad if r["input"].endswith("broken.obj")]
    assert len(broken) == 2 and "uses vertex index 9" in broken[0]["error"]
    tetra = next(r for r in ok if r["output"].endswith("tetra_phong.png"))
    assert tetra["triangles"] == 4 and tetra["params"] == {
        "method": "phong",
        "size": [32, 32],
        "samples": 0,
    }
    assert tetra["render"] == {"method": "phong", "size": [32, 32], "samples": 0}
    assert tetra["seconds"] > 0 and tetra["worker"].endswith(f":{os.getpid()}")
    # the scene file keeps its camera, overrides take the method and size
    scene_row = next(r for r in ok if r["output"].endswith("scene_phong.png"))
    assert scene_row["render"]["size"] == [32, 32]
    # every image is exactly what a direct render of the same scene writes
    for job in jobs:
        if os.path.exists(job.output):
            assert_image_close(job.output, expected_png(glshade_gl, job), tol_8bit=0)

    mtimes = {r["output"]: os.stat(r["output"]).st_mtime_ns for r in ok}
    again = batch.run_jobs(jobs, workers=1, renderer=glshade_gl, progress=False)
    assert (again.ok, again.skipped, again.failed) == (0, 6, 3)
    assert {o: os.stat(o).st_mtime_ns for o in mtimes} == mtimes
    assert len(manifest(out / "manifest.jsonl")) == 9 + 3  # appended: the retried failures

    fresh = batch.run_jobs(jobs, workers=1, renderer=glshade_gl, progress=False, resume=False)
    assert (fresh.ok, fresh.skipped) == (6, 0)
    assert len(manifest(out / "manifest.jsonl")) == 9


def test_turntable_view_zero_is_the_auto_framed_render(glshade_gl, tmp_path):
    jobs = batch.plan(
        batch.expand_inputs(["builtin:sphere:segments=17,rings=5"]),
        tmp_path,
        turntable=6,
        size=(40, 40),
        samples=0,
    )
    batch.run_jobs(jobs, workers=1, renderer=glshade_gl, progress=False)
    plain = glshade.from_mesh(
        glshade.builtin("sphere", segments=17, rings=5), size=(40, 40), samples=0
    )
    assert_image_close(jobs[0].output, glshade_gl.render(plain), tol_8bit=1)
    # a sphere turning under lights that turn with it looks the same from every side,
    # up to the facets: the silhouette keeps its area
    areas = [int((image_uint8(j.output)[:, :, 3] == 255).sum()) for j in jobs]
    assert max(areas) - min(areas) < 0.06 * areas[0]


@pytest.mark.slow
def test_spawn_pool_cli_matches_in_process_render(glshade_gl, tmp_path):
    out = tmp_path / "pool"
    args = parse(
        [
            "builtin:zigzag",
            "builtin:sphere",
            "-o",
            str(out),
            "--methods",
            "phong,flat",
            "--turntable",
            "2",
            "--size",
            "24x24",
            "--samples",
            "0",
            "--workers",
            "2",
            "-q",
        ]
    )
    assert batch.run(args) == 0
    rows = manifest(out / "manifest.jsonl")
    assert len(rows) == 8 and all(r["status"] == "ok" for r in rows)
    # a pool of two: this process renders some chunks, a spawned one the others
    assert any(not r["worker"].endswith(f":{os.getpid()}") for r in rows)
    jobs = batch.plan(
        batch.expand_inputs(["builtin:zigzag", "builtin:sphere"]),
        out,
        methods=["phong", "flat"],
        turntable=2,
        size=(24, 24),
        samples=0,
    )
    for job in jobs:
        assert_image_close(job.output, expected_png(glshade_gl, job), tol_8bit=0)


@pytest.mark.slow
def test_dask_local_cluster_renders_the_same(glshade_gl, inputs, tmp_path):
    pytest.importorskip("distributed", reason="the glshade[distributed] extra is not installed")
    out = tmp_path / "dask"
    srcs = batch.expand_inputs(
        [str(inputs / "tetra.obj"), str(inputs / "broken.obj"), "builtin:torus"]
    )
    jobs = batch.plan(srcs, out, turntable=3, size=(24, 24), samples=4)
    s = batch.run_jobs(jobs, dask=True, workers=2, progress=False)
    assert (s.ok, s.failed) == (6, 3) and s.workers.startswith("dask LocalCluster")
    rows = manifest(out / "manifest.jsonl")
    assert all(not r["worker"].endswith(f":{os.getpid()}") for r in rows)
    for job in jobs:
        if job.source.stem != "broken":
            assert_image_close(job.output, expected_png(glshade_gl, job), tol_8bit=0)


# --- memory ------------------------------------------------------------------------------


def test_300_renders_leave_no_gl_objects_and_little_memory(glshade_gl):
    r = glshade_gl
    sphere = glshade.builtin("sphere", segments=17, rings=5)
    base = [
        glshade.from_mesh(mesh, size=(64, 64), samples=samples, method=method)
        for mesh in (glshade.builtin("zigzag"), sphere)
        for samples in (0, 4)
        for method in ("gouraud", "phong", "walia-singh")
    ]
    many = replace(base[-1], lights=tuple(Light(direction=(-1, -0.3 * i, -1)) for i in range(8)))
    scenes = [*base, many, base[-1].with_render(specular_lut=True)]
    for s in scenes:  # warm-up: every program compiled once (cached on purpose)
        r.render(s)
        r.render(s, explain=True)
    gc.collect()
    caches = renderer_cache_sizes(r)
    before = rss_bytes()
    with GLObjectTracker(r.ctx) as tracker:
        for i in range(300):
            r.render(scenes[i % len(scenes)], explain=i % 25 == 0)
        gc.collect()
        live = tracker.live_objects()
        created = tracker.created
    growth = rss_bytes() - before
    assert created >= 300 * 3  # it did count: every render makes a VBO, a VAO, ...
    cached = {id(o) for o in renderer_cached_objects(r)}
    assert [type(o).__name__ for o in live if id(o) not in cached] == []
    assert renderer_cache_sizes(r) == caches
    # a 64x64 result is 80 KB (colour + depth): keeping one per render would be 24 MB
    assert growth < 8 * 2**20, f"RSS grew {growth / 2**20:.1f} MB over 300 renders"


@pytest.mark.parametrize(
    ("rule", "pool", "probe"),
    [
        ((1, 0.0, 10**9), True, False),  # enough jobs: a pool at once
        ((10**6, 0.0, 10**9), True, True),  # fewer: a probe here, and the rest worth it
        ((10**6, 1e9, 10**9), False, True),  # a probe here, and the rest not worth it
        ((1, 0.0, 1), False, False),  # a first input of more triangles than a pool takes
    ],
)
def test_default_run_starts_a_pool_where_the_rule_says(
    glshade_gl, tmp_path, monkeypatch, rule, pool, probe
):
    from glshade.tools.batch import executors

    monkeypatch.setattr(executors, "POOL_RULE", rule)
    jobs = batch.plan(
        batch.expand_inputs(["builtin:sphere"]), tmp_path, turntable=12, size=(24, 24), samples=0
    )
    summary = batch.run_jobs(jobs, chunk_size=3, progress=False)  # workers: the default
    assert summary.ok == 12
    rows = {r["output"]: r for r in manifest(tmp_path / "manifest.jsonl")}
    here = [rows[j.output]["worker"].endswith(f":{os.getpid()}") for j in jobs]
    if probe:
        assert all(here[: executors.PROBE_JOBS])  # rendered here, to measure the pace
    if pool and len(os.sched_getaffinity(0)) > 1:
        assert summary.workers.endswith("spawn)") and any(here) and not all(here)
    else:
        assert summary.workers == "1 (in process)" and all(here)
    for job in jobs:
        assert_image_close(job.output, expected_png(glshade_gl, job), tol_8bit=0)
