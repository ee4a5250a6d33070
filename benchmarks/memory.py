"""Memory over many renders in one process: resident set size and live GL objects.

    python benchmarks/memory.py                  # 10 000 renders through Renderer.render
    python benchmarks/memory.py --mode worker    # the batch worker's path: scene, render, PNG
    python benchmarks/memory.py --renders 2000 --size 128 --json

One Renderer renders a fixed cycle of scenes (the five methods and the reference, on the
zigzag, the 136-triangle sphere and a torus, MSAA off and 4x, one scene with 8 lights that
takes the buffer-texture path, one with the specular lookup table, every 50th render with
``explain=True``). After a warm-up (one pass over the cycle fills the program cache), it
prints RSS before and after, the growth per 1000 renders, the GL objects created during
the run that are still alive (counted by :class:`glshade.testing.GLObjectTracker`, which
wraps the context's factory methods) and whether each of those is one the renderer caches
on purpose, plus the cache sizes before and after. Exit status 1 when growth reaches
``--limit-mb`` or a GL object leaked. tests/test_batch.py runs a 300-render version.
"""

from __future__ import annotations

import argparse
import gc
import json
import shutil
import sys
import tempfile
import time
from dataclasses import replace

import glshade
from glshade.scene.model import Light, Material, SceneMesh
from glshade.testing import (
    GLObjectTracker,
    renderer_cache_sizes,
    renderer_cached_objects,
    rss_bytes,
)


def scene_cycle(size: int) -> list:
    """The scenes rendered in turn (all at ``size`` x ``size``)."""
    meshes = [
        glshade.builtin("zigzag"),
        glshade.builtin("sphere", segments=17, rings=5),
        glshade.builtin("torus", segments=24, rings=12),
    ]
    scenes = []
    for mesh in meshes:
        for samples in (0, 4):
            for method in (*glshade.METHODS, "reference"):
                if method == "reference" and not mesh.analytic:
                    continue
                scenes.append(
                    glshade.from_mesh(mesh, size=(size, size), samples=samples, method=method)
                )
    base = glshade.from_mesh(meshes[1], size=(size, size), samples=0, method="walia-singh")
    many = tuple(Light(direction=(-1.0, -0.5 * i, -1.0)) for i in range(8))
    scenes.append(replace(base, lights=many))  # per-triangle data in a buffer texture
    scenes.append(base.with_render(specular_lut=True))
    shiny = SceneMesh(meshes[1], material=Material(shininess=200.0))
    scenes.append(replace(base, meshes=(shiny,)).with_render(specular_lut=True))
    return scenes


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--renders", type=int, default=10_000)
    ap.add_argument("--size", type=int, default=64, help="image side in pixels (default 64)")
    ap.add_argument("--mode", choices=("render", "worker"), default="render")
    ap.add_argument("--backend", choices=("auto", "egl", "osmesa"), default="auto")
    ap.add_argument("--limit-mb", type=float, default=20.0)
    ap.add_argument("--json", action="store_true", help="print one JSON object at the end")
    args = ap.parse_args(argv)

    from glshade.tools.batch import Job, Source, Worker

    scenes = scene_cycle(args.size)
    renderer = glshade.Renderer(args.backend)
    tmp = tempfile.mkdtemp(prefix="glshade-mem-")
    worker = Worker(args.backend, renderer)
    jobs = [
        Job(
            Source("builtin", "builtin:sphere", "sphere", builtin="sphere"),
            f"{tmp}/f{k % 8}.png",
            method=m,
            view=k,
            views=32,
            size=(args.size, args.size),
            samples=k % 2 * 4,
        )
        for k, m in enumerate(glshade.METHODS * 7)
    ]

    def one(i: int) -> None:
        if args.mode == "render":
            renderer.render(scenes[i % len(scenes)], explain=i % 50 == 0)
        else:
            rec = worker.run(jobs[i % len(jobs)])
            if rec["status"] != "ok":
                raise RuntimeError(rec["error"])

    rss0 = rss_bytes()
    warm = max(len(scenes), len(jobs))
    for i in range(warm):  # every variant compiled once: programs are cached on purpose
        one(i)
        if args.mode == "render":
            renderer.render(scenes[i % len(scenes)], explain=True)
    gc.collect()
    caches_before = renderer_cache_sizes(renderer)
    rss1 = rss_bytes()
    t0 = time.perf_counter()
    marks = []
    with GLObjectTracker(renderer.ctx) as tracker:
        for i in range(args.renders):
            one(warm + i)
            if (i + 1) % 1000 == 0 or i + 1 == args.renders:
                gc.collect()
                marks.append((i + 1, rss_bytes()))
        seconds = time.perf_counter() - t0
        gc.collect()
        live = tracker.live_objects()
        created = tracker.created
    rss2 = rss_bytes()
    cached = {id(o) for o in renderer_cached_objects(renderer)}
    if worker._prepared is not None:  # the worker keeps its last scene for the next view
        cached |= {id(o) for d in worker._prepared[1].draws for o in d.gl_objects()}
    leaked = [o for o in live if id(o) not in cached]
    caches_after = renderer_cache_sizes(renderer)
    growth = (rss2 - rss1) / 2**20
    per_1000 = growth / args.renders * 1000
    out = {
        "renderer": renderer.limits.renderer,
        "backend": renderer.backend,
        "mode": args.mode,
        "renders": args.renders,
        "size": args.size,
        "scenes_in_cycle": len(scenes) if args.mode == "render" else len(jobs),
        "rss_start_mb": round(rss0 / 2**20, 2),
        "rss_after_warmup_mb": round(rss1 / 2**20, 2),
        "rss_end_mb": round(rss2 / 2**20, 2),
        "growth_mb": round(growth, 3),
        "growth_per_1000_mb": round(per_1000, 4),
        "rss_marks_mb": [(n, round(b / 2**20, 2)) for n, b in marks],
        "gl_objects_created": created,
        "gl_objects_live": len(live),
        "gl_objects_leaked": len(leaked),
        "gl_leaked_by_type": sorted({type(o).__name__ for o in leaked}),
        "caches_before": caches_before,
        "caches_after": caches_after,
        "gl_error": renderer.ctx.error,
        "renders_per_second": round(args.renders / seconds, 1),
    }
    renderer.release()
    shutil.rmtree(tmp, ignore_errors=True)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{out['renderer']} ({out['backend']}), mode {args.mode}, {args.size}x{args.size}")
        print(f"RSS start            {out['rss_start_mb']:9.2f} MB")
        print(f"RSS after warm-up    {out['rss_after_warmup_mb']:9.2f} MB  ({warm} renders)")
        print(f"RSS after {args.renders:>6} more {out['rss_end_mb']:9.2f} MB")
        print(f"growth               {growth:9.3f} MB  ({per_1000:.4f} MB per 1000 renders)")
        print("RSS every 1000       " + " ".join(f"{b:.1f}" for _, b in out["rss_marks_mb"]))
        print(
            f"GL objects           {created} created, {len(live)} alive at the end, "
            f"{len(leaked)} of them not in the renderer's caches"
        )
        print(f"renderer caches      before {caches_before}  after {caches_after}")
        print(f"ctx.error            {out['gl_error']}")
        print(f"speed                {out['renders_per_second']} renders/s (not a benchmark)")
    ok = growth < args.limit_mb and not leaked and out["gl_error"] == "GL_NO_ERROR"
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
