"""Timing: frame times (methods interleaved), relights and camera moves, medians."""

from __future__ import annotations

import statistics
import time
from dataclasses import replace

import numpy as np


def frame_times(renderer, prepared: list, rounds: int, frames: int) -> list[dict]:
    """Median frame time of each prepared scene, methods interleaved A B A B per round.

    One warm-up draw each, then per round each scene draws ``frames`` frames ending in
    ``ctx.finish()``; the sample is the mean frame time of that draw. Returns one dict per
    scene: ``frame_ms`` (median), ``frame_ms_min``, ``frame_ms_max``, ``samples``.
    """
    for p in prepared:
        renderer.draw(p, frames=1, finish=True)
    samples: list[list[float]] = [[] for _ in prepared]
    for _ in range(rounds):
        for i, p in enumerate(prepared):
            t = time.perf_counter()
            renderer.draw(p, frames=frames, finish=True)
            samples[i].append((time.perf_counter() - t) / frames * 1e3)
    return [
        {
            "frame_ms": statistics.median(s),
            "frame_ms_min": min(s),
            "frame_ms_max": max(s),
            "samples": len(s),
        }
        for s in samples
    ]


def relight_seconds(renderer, prepared, lights_a, lights_b, repeats: int) -> float:
    """Median time of :meth:`Renderer.relight` alternating two light sets (ends on a)."""
    ts = []
    for k in range(repeats):
        lights = lights_b if k % 2 == 0 else lights_a
        t = time.perf_counter()
        renderer.relight(prepared, lights)
        ts.append(time.perf_counter() - t)
    if repeats % 2 == 1:
        renderer.relight(prepared, lights_a)
    return statistics.median(ts)


def _turned(lights):
    """The same lights turned a little (a relight: same count and types)."""
    out = []
    for li in lights:
        d = np.asarray(li.direction, dtype=np.float64)
        rot = np.array([[0.96, -0.28, 0.0], [0.28, 0.96, 0.0], [0.0, 0.0, 1.0]])
        p = np.asarray(li.position, dtype=np.float64)
        out.append(replace(li, direction=tuple(rot @ d), position=tuple(rot @ p)))
    return tuple(out)


def camera_move_seconds(renderer, prepared, cameras, repeats: int) -> float:
    """Median time of :meth:`Renderer.set_camera` going round ``cameras`` (the GL work it
    queues included: each move ends in a finished draw, which is not timed)."""
    ts = []
    for k in range(repeats):
        t = time.perf_counter()
        renderer.set_camera(prepared, cameras[(k + 1) % len(cameras)])
        ts.append(time.perf_counter() - t)
        renderer.draw(prepared, finish=True)
    renderer.set_camera(prepared, cameras[0])
    return statistics.median(ts)
