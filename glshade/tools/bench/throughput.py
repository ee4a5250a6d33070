"""The throughput sweeps: the numpy setup and relight on a big mesh (``setup``,
``mesh-setup``), and walia-singh's control values in numpy or on the GPU (``controls``)."""

from __future__ import annotations

import statistics
import time

from glshade.tools.bench.config import _lights, _mesh, _mesh_million, scene_for
from glshade.tools.bench.timing import _turned, camera_move_seconds, frame_times, relight_seconds


def setup_row(bench, method: str, cam: str | None = "sphere", mesh=None) -> dict:
    """One row of the setup sweep: numpy setup and relight throughput, peak traced memory,
    and the whole prepare and relight through the renderer, of ``method`` on the big
    sphere (or ``mesh``)."""
    import tracemalloc

    from glshade.geometry import parallel, setup

    if mesh is None:
        s = bench.cfg.setup_segments
        mesh = _mesh("sphere", s) if s != 1000 else _mesh_million()
    camera = None if cam is None else bench.cams[cam]
    scene = scene_for(mesh, method, 64, camera, _lights(1))
    item = scene.meshes[0]
    plan = setup.plan_scene(scene, bench.r.limits)
    draw = plan.draws[0]
    variant, frame, offset, lights = draw.variant, plan.frame, plan.offset, plan.lights
    relights = draw.method.relights  # the others' per-triangle data ignore the lights

    def numpy_setup():
        """Everything prepare does before the GL calls (:func:`setup.setup_draw`):
        normals, keypoints, per-triangle data written into the float32 upload
        arrays, per-corner geometry records."""
        arrays = setup.setup_draw(plan, draw)
        return arrays.geom, arrays.staging, arrays.cache, arrays.nbytes

    def numpy_relight(geom, staging, cache, lit):
        setup.shading(
            variant,
            geom,
            lit,
            item.material,
            frame,
            offset,
            out=staging.views,
            cache=cache,
            scale=plan.scale,
        )

    geom, staging, cache, nbytes = numpy_setup()  # warm-up (first touch of the memory)
    m = geom.count
    ts = []
    for _ in range(bench.cfg.setup_repeats):
        t = time.perf_counter()
        got = numpy_setup()
        ts.append(time.perf_counter() - t)
        del got  # freeing the result is not part of the setup: after the clock stops
    rs = []
    if relights:
        for k in range(bench.cfg.relight_repeats):
            lit = _turned(lights) if k % 2 == 0 else lights
            t = time.perf_counter()
            numpy_relight(geom, staging, cache, lit)
            rs.append(time.perf_counter() - t)
    del geom, staging, cache
    tracemalloc.start()
    try:
        numpy_setup()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # the whole prepare (numpy + GL upload) and relight through the renderer
    t = time.perf_counter()
    with bench.r.prepare(scene) as p:
        prep_s = time.perf_counter() - t
        gl_relight = relight_seconds(
            bench.r, p, tuple(scene.lights), _turned(scene.lights), bench.cfg.relight_repeats
        )
    setup_s = statistics.median(ts)
    relight_s = statistics.median(rs) if rs else None
    return {
        "method": method,
        "camera": "auto" if cam is None else bench.cams[cam].projection,
        "triangles": m,
        "threads": parallel.threads(),
        "relight_applies": relights,
        "numpy_setup_s": setup_s,
        "numpy_setup_s_min": min(ts),
        "numpy_setup_s_max": max(ts),
        "setup_tri_per_s": m / setup_s,
        "numpy_relight_s": relight_s,
        "relight_tri_per_s": m / relight_s if relight_s else None,
        "peak_bytes": peak,
        "peak_bytes_per_tri": peak / m,
        "upload_bytes_per_tri": nbytes / m,
        "prepare_s": prep_s,
        "prepare_tri_per_s": m / prep_s,
        "gl_relight_s": gl_relight,
        "gl_relight_tri_per_s": m / gl_relight,
    }


def sweep_controls(bench) -> list[dict]:
    """walia-singh's control values in numpy (``controls = "cpu"``) and in the vertex stage
    (``"gpu"``) on the setup sweep's sphere (1M triangles in the full run), perspective,
    specular, culling on: upload bytes, prepare, relight and camera-move times, and the
    frame time, the two settings interleaved, at each of ``controls_lights`` lights."""
    from glshade.scene.model import Camera

    if "walia-singh" not in bench.methods:
        return []
    c = bench.cfg
    s = c.setup_segments
    mesh = _mesh("sphere", s) if s != 1000 else _mesh_million()
    cams = [bench.cams["sphere"], Camera("perspective", eye=(1.6, 1.2, 2.6), fov=40.0)]
    rows = []
    for n in c.controls_lights:
        lights = _lights(n)
        prepared, timed = [], []
        try:
            for controls in ("cpu", "gpu"):
                scene = scene_for(mesh, "walia-singh", c.size, cams[0], lights, controls=controls)
                t = time.perf_counter()
                p = bench.r.prepare(scene)
                prep_s = time.perf_counter() - t
                prepared.append(p)
                upload = p.stats().draws[0].upload_bytes  # buffers and textures
                relight = relight_seconds(bench.r, p, lights, _turned(lights), c.relight_repeats)
                move = camera_move_seconds(bench.r, p, cams, c.relight_repeats)
                timed.append((controls, p, prep_s, upload, relight, move))
            frames = frame_times(bench.r, prepared, c.rounds, c.frames)
            for (controls, p, prep_s, upload, relight, move), f in zip(timed, frames, strict=True):
                d = p.stats().draws[0]
                rows.append(
                    {
                        "method": "walia-singh",
                        "controls": controls,
                        "lights": n,
                        "triangles": d.triangles,
                        "size": c.size,
                        "where": d.controls,
                        "upload_bytes": upload,
                        "upload_bytes_per_tri": upload / d.triangles,
                        "prepare_s": prep_s,
                        "relight_s": relight,
                        "camera_move_s": move,
                        **f,
                    }
                )
            rows[-1]["frame_ratio_cpu"] = rows[-1]["frame_ms"] / rows[-2]["frame_ms"]
        finally:
            for p in prepared:
                p.release()
        bench.step(f"controls {n} lights")
    return rows
