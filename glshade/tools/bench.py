"""``glshade bench``: what accuracy costs in time, measured side by side.

Every method renders the same scenes with the same triangles; the error is taken against
the ``reference`` method (exact analytic normals on the same triangles, so only shading
error counts, never silhouette), the time is the GPU frame time of a fill-bound target
(large size, several frames per sample, ``ctx.finish()``, warm-up, median of rounds, the
methods interleaved A B A B in one process so that machine drift cancels), plus the numpy
setup and relight times. Sweeps: tessellation, number of lights, options (culling, LUT,
barycentrics, light and camera kinds, the specializations of the variant system),
resolution, setup throughput at 1M triangles, and the share of pixels needing highlight
work.

Outputs (``-o DIR``): ``bench.json`` (everything), ``bench.csv`` (one row per
measurement), ``summary.md``, plots ``bench-*.png`` (matplotlib, the optional extra
``glshade[bench]``) and error heat maps in ``errors/``.

Module import is light (no matplotlib, no GL): the CLI imports it at start.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import platform
import statistics
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from glshade.errors import GlshadeError
from glshade.imaging import metrics

SWEEPS = ("tessellation", "lights", "options", "resolution", "setup", "highlights")
BENCH_METHODS = ("flat", "gouraud", "phong", "lee-jen", "walia-singh", "reference")
PER_PIXEL = ("phong", "lee-jen", "walia-singh")
TARGETS = (1.0 / 255.0, 4.0 / 255.0)


@dataclass(frozen=True)
class Config:
    """Sizes of one bench run (``--quick`` or full)."""

    size: int
    rounds: int
    frames: int
    sphere_levels: tuple[int, ...]  # UV sphere segments (rings = segments // 2)
    wave_levels: tuple[int, ...]  # wave resolution (2 r^2 triangles)
    mid_sphere: int
    lights: tuple[int, ...]
    resolutions: tuple[int, ...]
    setup_segments: int  # sphere(segments, segments // 2 + 1): 2 s (s // 2) triangles
    setup_repeats: int
    relight_repeats: int


FULL = Config(
    size=1024,
    rounds=5,
    frames=3,
    sphere_levels=(8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 362),
    wave_levels=(4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 181, 256),
    mid_sphere=96,
    lights=(1, 2, 4, 8),
    resolutions=(128, 256, 512, 1024),
    setup_segments=1000,
    setup_repeats=5,
    relight_repeats=9,
)
QUICK = Config(
    size=128,
    rounds=2,
    frames=1,
    sphere_levels=(8, 16, 32),
    wave_levels=(4, 8, 16),
    mid_sphere=16,
    lights=(1, 2, 4, 8),
    resolutions=(64, 128),
    setup_segments=100,
    setup_repeats=1,
    relight_repeats=2,
)


# -- CLI ---------------------------------------------------------------------------------
def configure_parser(parser: argparse.ArgumentParser) -> None:
    """Add the ``glshade bench`` flags to ``parser``."""
    parser.description = (
        "Measure error and time of every shading method side by side on the same "
        "scenes; write JSON, CSV, a Markdown summary and plots."
    )
    parser.add_argument("-o", "--output", default="bench-out", help="output directory")
    parser.add_argument(
        "--quick", action="store_true", help="small sweeps for CI / smoke runs (< 1 min)"
    )
    parser.add_argument("--backend", default="auto", choices=("auto", "egl", "osmesa"))
    parser.add_argument(
        "--size", type=int, default=None, help="square render size for timing (default 1024)"
    )
    parser.add_argument(
        "--rounds", type=int, default=None, help="timed rounds per measurement (median)"
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the matplotlib plots")
    parser.add_argument(
        "--only",
        default=None,
        metavar="SWEEP[,SWEEP]",
        help=f"run only these sweeps: {', '.join(SWEEPS)}",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _config(args: argparse.Namespace) -> Config:
    cfg = QUICK if getattr(args, "quick", False) else FULL
    if getattr(args, "size", None) is not None:
        if args.size < 16:
            raise GlshadeError(f"--size {args.size} must be at least 16 pixels")
        cfg = replace(cfg, size=int(args.size))
    if getattr(args, "rounds", None) is not None:
        if args.rounds < 1:
            raise GlshadeError(f"--rounds {args.rounds} must be at least 1")
        cfg = replace(cfg, rounds=int(args.rounds))
    return cfg


def _sweeps(only: str | None) -> tuple[str, ...]:
    if not only:
        return SWEEPS
    names = tuple(s.strip() for s in only.split(",") if s.strip())
    bad = [s for s in names if s not in SWEEPS]
    if bad or not names:
        raise GlshadeError(
            f"--only {only!r}: unknown sweep(s) {bad}; choose from: {', '.join(SWEEPS)}"
        )
    return names


def run(args: argparse.Namespace) -> int:
    """Run the bench with parsed arguments; returns the exit status (0)."""
    from glshade.gpu.renderer import Renderer

    cfg = _config(args)
    sweeps = _sweeps(getattr(args, "only", None))
    out = Path(getattr(args, "output", "bench-out"))
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with Renderer(getattr(args, "backend", "auto")) as r:
        bench = Bench(r, cfg, out, progress=not getattr(args, "no_progress", False))
        results = bench.run(sweeps)
    results["meta"]["wall_seconds"] = time.perf_counter() - t0
    write_outputs(results, out, plots=not getattr(args, "no_plots", False))
    write_heatmaps(bench, out)
    print(f"glshade bench: wrote {out}/bench.json, bench.csv, summary.md")
    return 0


# -- scenes ------------------------------------------------------------------------------
def _cameras():
    from glshade.scene.model import Camera

    return {
        "sphere": Camera("perspective", eye=(0.0, 0.0, 3.2), fov=40.0),
        "sphere-ortho": Camera("orthographic", eye=(0.0, 0.0, 3.2), height=2.2),
        "wave": Camera("perspective", eye=(0.0, -2.1, 2.3), fov=42.0, up=(0.0, 0.0, 1.0)),
        "torus": Camera("perspective", eye=(0.0, 2.2, 2.4), fov=42.0),
        "icosphere": Camera("perspective", eye=(0.0, 0.0, 3.2), fov=40.0),
    }


KEY_LIGHT = (-1.0, -1.0, -1.0)


def _lights(n: int, intensity: float | None = None):
    """n directional lights spread over the front hemisphere (total intensity 1)."""
    from glshade.scene.model import Light

    if n == 1:
        return (Light(direction=KEY_LIGHT, intensity=intensity or 1.0),)
    out = []
    for i in range(n):
        a = 2.0 * math.pi * i / n + 0.3
        d = (-math.cos(a), -math.sin(a), -1.2)
        out.append(Light(direction=d, intensity=intensity or 1.0 / n))
    return tuple(out)


def _mesh(surface: str, level: int):
    from glshade.meshes import builtin

    if surface == "sphere":
        return builtin("sphere", segments=level, rings=max(2, level // 2))
    if surface == "wave":
        return builtin("wave", resolution=level, amplitude=0.25, frequency=3.0)
    if surface == "torus":
        return builtin("torus", segments=level, rings=max(3, level // 2))
    if surface == "icosphere":
        return builtin("icosphere", level=level)
    raise ValueError(surface)


def scene_for(mesh, method: str, size: int, camera, lights, material=None, **render):
    """A one-mesh bench scene shaded at pixel centres (``samples = 0``)."""
    from glshade.scene.model import Material, RenderSettings, Scene, SceneMesh

    mat = material if material is not None else Material()
    settings = RenderSettings(method=method, size=(size, size), samples=0, **render)
    return Scene((SceneMesh(mesh, material=mat),), tuple(lights), camera, settings)


# -- timing ------------------------------------------------------------------------------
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


# -- the bench ---------------------------------------------------------------------------
class Bench:
    """One bench run on one renderer; :meth:`run` returns the results dict."""

    def __init__(self, renderer, cfg: Config, out: Path, progress: bool = True) -> None:
        self.r = renderer
        self.cfg = cfg
        self.out = out
        self.progress_enabled = progress
        self.cams = _cameras()
        self.heatmaps: dict[str, list] = {}

    def _steps(self, sweeps) -> int:
        c = self.cfg
        n = {
            "tessellation": len(c.sphere_levels) + len(c.wave_levels),
            "lights": len(c.lights),
            "options": len(self._option_pairs()),
            "resolution": len(c.resolutions),
            "setup": 4,
            "highlights": len(self._highlight_cases()),
        }
        return 1 + sum(n[s] for s in sweeps)

    def run(self, sweeps) -> dict:
        from glshade.tools.progress import Progress

        r = self.r
        results: dict = {"meta": self._meta(sweeps)}
        with Progress(self._steps(sweeps), "bench", enabled=self.progress_enabled) as bar:
            self.bar = bar
            self._base = self._baseline()
            results["meta"]["baseline_frame_ms"] = self._base
            bar.update(label="baseline")
            for sweep in sweeps:
                results[sweep] = getattr(self, f"sweep_{sweep}")()
        self.bar = None
        if "tessellation" in results:
            results["headline"] = headline(results["tessellation"])
        results["meta"]["renderer_limits"] = {
            k: v for k, v in r.limits.items() if isinstance(v, (int, float, str))
        }
        return results

    def _meta(self, sweeps) -> dict:
        c = self.cfg
        return {
            "glshade_bench": 1,
            "renderer": self.r.limits.get("renderer", "?"),
            "backend": self.r.backend,
            "cpu_count": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "machine": f"{self.r.limits.get('renderer', '?')}, {os.cpu_count()} cores",
            "config": {k: getattr(c, k) for k in c.__dataclass_fields__},
            "sweeps": list(sweeps),
            "methods": list(BENCH_METHODS),
        }

    def _baseline(self) -> float:
        """Frame time with nothing on screen (clear + draw call): the fixed cost."""
        from glshade.meshes import builtin
        from glshade.scene.model import Camera

        away = Camera("perspective", eye=(0.0, 0.0, 5.0), target=(0.0, 0.0, 10.0))
        scene = scene_for(builtin("zigzag"), "flat", self.cfg.size, away, _lights(1))
        with self.r.prepare(scene) as p:
            return frame_times(self.r, [p], self.cfg.rounds, self.cfg.frames)[0]["frame_ms"]

    # .. one measurement: every method on one geometry ...................................
    def measure(
        self,
        mesh,
        camera,
        lights,
        methods=BENCH_METHODS,
        size: int | None = None,
        material=None,
        overrides: dict | None = None,
        heatmap_key: str | None = None,
        relight: bool = True,
        **render,
    ) -> list[dict]:
        """Prepare every method on the same mesh, time them interleaved, read the images
        and compare each against ``reference``; one row per method."""
        size = size or self.cfg.size
        r = self.r
        methods = list(methods)
        if "reference" not in methods:
            methods.append("reference")
        prepared = []
        try:
            for m in methods:
                scene = scene_for(mesh, m, size, camera, lights, material, **render)
                ov = overrides if (overrides and m != "reference") else None
                prepared.append(r.prepare(scene, variant_overrides=ov))
            times = frame_times(r, prepared, self.cfg.rounds, self.cfg.frames)
            images = []
            for p in prepared:
                r.draw(p, frames=1, finish=True)
                images.append(r.read(p).color)
            ref = images[methods.index("reference")]
            rows = []
            for m, p, t, img in zip(methods, prepared, times, images, strict=True):
                err, emap = metrics.compare(img, ref)
                d = p.draws[0]
                row = {
                    "method": m,
                    "triangles": p.triangles,
                    "size": size,
                    "lights": len(lights),
                    **t,
                    "setup_s": p.setup_seconds,
                    "setup_ns_per_tri": p.setup_seconds / p.triangles * 1e9,
                    **{f"err_{k}": v for k, v in err.items()},
                    "tri_texture": bool(d.variant.texture),
                    "bytes_per_tri": int(sum(d.layout.values())),
                }
                if relight and m != "reference":
                    s = relight_seconds(
                        r, p, tuple(lights), _turned(lights), self.cfg.relight_repeats
                    )
                    row["relight_s"] = s
                    row["relight_ns_per_tri"] = s / p.triangles * 1e9
                rows.append(row)
                if heatmap_key is not None:
                    k = max(1, size // 256)
                    self.heatmaps.setdefault(heatmap_key, []).append(
                        (m, emap[::k, ::k].copy(), img[::k, ::k].copy())
                    )
        finally:
            for p in prepared:
                p.release()
        base = self._baseline_ms
        by = {row["method"]: row for row in rows}
        for row in rows:
            row["net_ms"] = max(row["frame_ms"] - base, 0.0)
            for other in ("phong", "lee-jen"):
                if other in by:
                    key = other.replace("-", "_")
                    row[f"ratio_{key}"] = row["frame_ms"] / by[other]["frame_ms"]
                    o = by[other]["frame_ms"] - base
                    row[f"net_ratio_{key}"] = row["net_ms"] / o if o > 0 else float("nan")
        return rows

    @property
    def _baseline_ms(self) -> float:
        if not hasattr(self, "_base"):
            self._base = self._baseline()
        return self._base

    # .. sweeps ..........................................................................
    def sweep_tessellation(self) -> list[dict]:
        rows = []
        c = self.cfg
        for surface, levels in (("sphere", c.sphere_levels), ("wave", c.wave_levels)):
            mid = levels[len(levels) // 2]
            for level in levels:
                key = f"{surface}-{level}" if level == mid else None
                got = self.measure(
                    _mesh(surface, level), self.cams[surface], _lights(1), heatmap_key=key
                )
                for row in got:
                    row.update(surface=surface, level=level)
                rows += got
                self.bar.update(label=f"tessellation {surface} {level}")
        return rows

    def sweep_lights(self) -> list[dict]:
        rows = []
        mesh = _mesh("sphere", self.cfg.mid_sphere)
        for n in self.cfg.lights:
            got = self.measure(mesh, self.cams["sphere"], _lights(n))
            for row in got:
                row.update(surface="sphere", level=self.cfg.mid_sphere)
            rows += got
            self.bar.update(label=f"lights {n}")
        return rows

    def _option_pairs(self) -> list[tuple]:
        """(option, variant name, methods, render kwargs, overrides, camera, lights, matte)."""
        from glshade.scene.model import Light

        point = (Light("point", position=(3.0, 3.0, 4.0)),)
        cam, ortho = "sphere", "sphere-ortho"
        L = None
        pp = PER_PIXEL
        w = ("walia-singh",)
        return [
            ("highlight culling", "on", w, {}, None, cam, L, False),
            ("highlight culling", "off", w, {"highlight_culling": False}, None, cam, L, False),
            ("specular", "pow", pp, {}, None, cam, L, False),
            ("specular", "lut", pp, {"specular_lut": True}, None, cam, L, False),
            ("barycentrics", "perspective", pp, {}, None, cam, L, False),
            ("barycentrics", "screen", pp, {"barycentrics": "screen"}, None, cam, L, False),
            ("light", "directional", pp, {}, None, cam, L, False),
            ("light", "point", pp, {}, None, cam, point, False),
            ("camera", "orthographic", pp, {}, None, ortho, L, False),
            ("camera", "perspective", pp, {}, None, cam, L, False),
            # issue 5: what each specialization saves (forced off with variant_overrides)
            ("spec: matte material", "matte compiled", pp, {}, None, cam, L, True),
            ("spec: matte material", "specular forced", pp, {}, {"specular": True}, cam, L, True),
            ("spec: orthographic viewer", "constant V", pp, {}, None, ortho, L, False),
            (
                "spec: orthographic viewer",
                "per-pixel V forced",
                pp,
                {},
                {"finite_viewer": True},
                ortho,
                L,
                False,
            ),
            ("spec: culling", "culling compiled", w, {}, None, cam, L, False),
            (
                "spec: culling",
                "no culling forced",
                w,
                {},
                {"highlight_cull": False, "diffuse_cull": False},
                cam,
                L,
                False,
            ),
            ("spec: lut", "pow", w, {}, None, cam, L, False),
            ("spec: lut", "lut forced", w, {}, {"lut": True}, cam, L, False),
        ]

    def sweep_options(self) -> list[dict]:
        """Option pairs on the mid sphere; each pair's two variants timed interleaved."""
        from glshade.scene.model import Material

        mesh = _mesh("sphere", self.cfg.mid_sphere)
        matte = Material(specular=0.0)
        rows: list[dict] = []
        pairs = self._option_pairs()
        groups: dict[str, list] = {}
        for p in pairs:
            groups.setdefault(p[0], []).append(p)
        for option, variants in groups.items():
            # interleave the variants of one option: prepare all, time together
            preps, meta, refs = [], [], {}
            try:
                for _, name, methods, render, ov, cam, lights, is_matte in variants:
                    lights = lights or _lights(1)
                    material = matte if is_matte else None
                    for m in methods:
                        sc = scene_for(
                            mesh, m, self.cfg.size, self.cams[cam], lights, material, **render
                        )
                        preps.append(self.r.prepare(sc, variant_overrides=ov))
                        meta.append((name, m, cam, lights, material, render))
                times = frame_times(self.r, preps, self.cfg.rounds, self.cfg.frames)
                for p, (name, m, cam, lights, material, _render), t in zip(
                    preps, meta, times, strict=True
                ):
                    key = (cam, lights, material is not None)
                    if key not in refs:
                        sc = scene_for(
                            mesh, "reference", self.cfg.size, self.cams[cam], lights, material
                        )
                        refs[key] = self.r.render(sc).color
                    self.r.draw(p, frames=1, finish=True)
                    err, _ = metrics.compare(self.r.read(p).color, refs[key])
                    rows.append(
                        {
                            "option": option,
                            "variant": name,
                            "method": m,
                            "triangles": p.triangles,
                            "size": self.cfg.size,
                            **t,
                            "net_ms": max(t["frame_ms"] - self._baseline_ms, 0.0),
                            "setup_s": p.setup_seconds,
                            **{f"err_{k}": v for k, v in err.items()},
                            "effects": p.draws[0].variant.effects,
                        }
                    )
            finally:
                for p in preps:
                    p.release()
            for _ in variants:
                self.bar.update(label=f"options {option}")
        # time saved: first variant of each option against the second, per method
        for option, variants in groups.items():
            a, b = variants[0][1], variants[1][1]
            for row in rows:
                if row["option"] == option and row["variant"] == b:
                    ref = next(
                        x
                        for x in rows
                        if x["option"] == option
                        and x["variant"] == a
                        and x["method"] == row["method"]
                    )
                    row["ms_vs_first"] = row["frame_ms"] - ref["frame_ms"]
                    row["ratio_vs_first"] = row["frame_ms"] / ref["frame_ms"]
        return rows

    def sweep_resolution(self) -> list[dict]:
        rows = []
        mesh = _mesh("sphere", self.cfg.mid_sphere)
        methods = ("gouraud", "phong", "lee-jen", "walia-singh")
        for s in self.cfg.resolutions:
            got = self.measure(
                mesh, self.cams["sphere"], _lights(1), methods, size=s, relight=False
            )
            for row in got:
                row.update(surface="sphere", level=self.cfg.mid_sphere)
                px = row["err_pixels"]
                row["covered_pixels"] = px
                row["ns_per_pixel"] = row["frame_ms"] * 1e6 / px if px else float("nan")
            rows += got
            self.bar.update(label=f"resolution {s}")
        return rows

    def sweep_setup(self) -> list[dict]:
        """Numpy setup and relight throughput (and peak traced memory) on a big sphere."""
        rows = []
        for m, cam in (
            ("phong", "sphere"),
            ("lee-jen", "sphere"),
            ("walia-singh", "sphere"),
            ("walia-singh", "sphere-ortho"),
        ):
            rows.append(self._setup_row(m, cam))
            self.bar.update(label=f"setup {m}")
        return rows

    def _setup_row(self, method: str, cam: str = "sphere") -> dict:
        import tracemalloc

        from glshade.geometry import parallel
        from glshade.geometry import prepare as setup

        s = self.cfg.setup_segments
        mesh = _mesh("sphere", s) if s != 1000 else _mesh_million()
        scene = scene_for(mesh, method, 64, self.cams[cam], _lights(1))
        item = scene.meshes[0]
        plan = setup.plan_scene(scene, self.r.limits)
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
        for _ in range(self.cfg.setup_repeats):
            t = time.perf_counter()
            got = numpy_setup()
            ts.append(time.perf_counter() - t)
            del got  # freeing the result is not part of the setup: after the clock stops
        rs = []
        if relights:
            for k in range(self.cfg.relight_repeats):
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
        with self.r.prepare(scene) as p:
            prep_s = time.perf_counter() - t
            gl_relight = relight_seconds(
                self.r, p, tuple(scene.lights), _turned(scene.lights), self.cfg.relight_repeats
            )
        setup_s = statistics.median(ts)
        relight_s = statistics.median(rs) if rs else None
        return {
            "method": method,
            "camera": self.cams[cam].projection,
            "triangles": m,
            "threads": parallel.threads(),
            "relight_applies": relights,
            "numpy_setup_s": setup_s,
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

    def _highlight_cases(self) -> list[tuple[str, object, str]]:
        from glshade.meshes import builtin

        q = self.cfg.mid_sphere
        return [
            ("sphere (paper, 136)", builtin("sphere"), "sphere"),
            (f"sphere {q}", _mesh("sphere", q), "sphere"),
            ("icosphere 3", builtin("icosphere", level=3), "icosphere"),
            ("torus", builtin("torus"), "torus"),
            ("wave 32", _mesh("wave", 32), "wave"),
        ]

    def sweep_highlights(self) -> list[dict]:
        """Share of covered pixels whose triangle's highlight work was culled."""
        rows = []
        for name, mesh, cam in self._highlight_cases():
            for shin in (10.0, 40.0, 200.0):
                from glshade.scene.model import Material

                sc = scene_for(
                    mesh,
                    "walia-singh",
                    self.cfg.size,
                    self.cams[cam],
                    _lights(1),
                    Material(shininess=shin),
                )
                res = self.r.render(sc, explain=True)
                px = res.info["pixels"]
                culled = res.info["draws"][0]["culled_triangles"]
                rows.append(
                    {
                        "mesh": name,
                        "shininess": shin,
                        "triangles": res.info["draws"][0]["triangles"],
                        "covered_pixels": px["covered"],
                        "highlight_culled_pixels": px["highlight_culled"][0],
                        "diffuse_culled_pixels": px["diffuse_culled"][0],
                        "highlight_work_pixels": 1.0 - px["highlight_culled"][0],
                        "highlight_culled_triangles": culled.get("highlight_culled", [0.0])[0],
                    }
                )
            self.bar.update(label=f"highlights {name}")
        return rows


def _mesh_million():
    """The 1M-triangle sphere of the setup sweep: 1000 segments x 501 rings."""
    from glshade.meshes import builtin

    return builtin("sphere", segments=1000, rings=501)


# -- analysis ----------------------------------------------------------------------------
def headline(rows: list[dict], targets=TARGETS) -> list[dict]:
    """Per surface, target RMSE and method: the fewest triangles of the sweep that reach
    the target, and the frame time there (None when no level does)."""
    out = []
    surfaces = sorted({r["surface"] for r in rows})
    for surface in surfaces:
        for target in targets:
            for m in BENCH_METHODS:
                if m == "reference":
                    continue
                got = sorted(
                    (r for r in rows if r["surface"] == surface and r["method"] == m),
                    key=lambda r: r["triangles"],
                )
                hit = next((r for r in got if r["err_rmse"] <= target), None)
                out.append(
                    {
                        "surface": surface,
                        "target_rmse": target,
                        "target_steps": round(target * 255),
                        "method": m,
                        "triangles": hit["triangles"] if hit else None,
                        "frame_ms": hit["frame_ms"] if hit else None,
                        "setup_s": hit["setup_s"] if hit else None,
                    }
                )
    return out


def _fit(x, y) -> tuple[float, float]:
    """Least-squares line y = a + b x."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan"), float("nan")
    b, a = np.polyfit(x, y, 1)
    return float(a), float(b)


def _fit_sentence(rows, methods, x: str, digits: int, label: str) -> list[str]:
    """Summary lines: each method's marginal frame time per unit of ``x`` (the slope of a
    least-squares line through its rows, in ns), after ``label``."""
    fits = []
    for m in methods:
        got = [r for r in rows if r["method"] == m]
        if len(got) > 1:
            _, b = _fit([r[x] for r in got], [r["frame_ms"] for r in got])
            fits.append(f"{m} {b * 1e6:.{digits}f} ns")
    if not fits:
        return []
    return ["", f"{label}: " + ", ".join(fits) + "."]


# -- outputs -----------------------------------------------------------------------------
def _clean(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def write_outputs(results: dict, out: Path, plots: bool = True) -> None:
    """bench.json, bench.csv, summary.md, heat maps and (optionally) the plots."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(_clean(results), indent=1) + "\n")
    rows = []
    for sweep in (*SWEEPS, "headline"):
        for row in results.get(sweep, []):
            flat = {"sweep": sweep}
            for k, v in row.items():
                flat[k] = "; ".join(v) if isinstance(v, list) else v
            rows.append(flat)
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    with open(out / "bench.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for row in rows:
            w.writerow({k: _clean(v) for k, v in row.items()})
    (out / "summary.md").write_text(summary_markdown(results))
    if plots:
        write_plots(results, out)


def _ms(x) -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.2f}"


def _us(x) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x * 1e6:.0f}"


def _e(x) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x * 255:.2f}"


def summary_markdown(results: dict) -> str:
    meta = results["meta"]
    lines = [
        "# glshade bench",
        "",
        f"Machine: **{meta['machine']}** ({meta['platform']}, numpy {meta['numpy']}).  ",
        f"Render size {meta['config']['size']}², samples 0, median of "
        f"{meta['config']['rounds']} rounds x {meta['config']['frames']} frames, methods "
        f"interleaved. Fixed cost per frame (clear, nothing drawn): "
        f"{meta.get('baseline_frame_ms', float('nan')):.2f} ms. Errors are in 8-bit steps "
        "(x 255, linear intensity) against the `reference` method on the same triangles.",
        "",
    ]
    tess = results.get("tessellation")
    if tess:
        lines += ["## Headline: what it takes to reach a target error", ""]
        lines += [
            "| surface | target RMSE | method | triangles | frame ms |",
            "| --- | --- | --- | ---: | ---: |",
        ]
        for h in results["headline"]:
            lines.append(
                f"| {h['surface']} | {h['target_steps']}/255 | {h['method']} | "
                f"{h['triangles'] if h['triangles'] is not None else 'not reached'} | "
                f"{_ms(h['frame_ms'])} |"
            )
        lines += ["", "## Tessellation sweep", ""]
        lines += [
            "| surface | triangles | method | frame ms | / phong | / lee-jen | RMSE | max | p99 "
            "| > 1/255 | setup µs | relight µs |",
            "| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        ]
        for r in tess:
            lines.append(
                f"| {r['surface']} | {r['triangles']} | {r['method']} | {r['frame_ms']:.2f} | "
                f"{r.get('ratio_phong', float('nan')):.2f} | "
                f"{r.get('ratio_lee_jen', float('nan')):.2f} | {_e(r['err_rmse'])} | "
                f"{_e(r['err_max'])} | {_e(r['err_p99'])} | {r['err_over_step']:.1%} | "
                f"{r['setup_s'] * 1e6:.0f} | {_us(r.get('relight_s'))} |"
            )
        ws = [r for r in tess if r["method"] == "walia-singh"]
        if ws:
            raw = [r["ratio_lee_jen"] for r in ws]
            net = [r["net_ratio_lee_jen"] for r in ws if math.isfinite(r["net_ratio_lee_jen"])]
            big = [
                r["ratio_lee_jen"]
                for r in ws
                if r["triangles"] >= 0.5 * max(x["triangles"] for x in ws)
            ]
            lines += [
                "",
                f"walia-singh / lee-jen frame time over the sweep: median "
                f"{statistics.median(raw):.2f} (range {min(raw):.2f}–{max(raw):.2f}); after "
                f"subtracting the fixed frame cost: median "
                f"{statistics.median(net) if net else float('nan'):.2f}; at the densest "
                f"levels {statistics.median(big):.2f}. The paper's operation count predicts "
                "about 0.6 of Lee–Jen's per-pixel work.",
            ]
        sphere = [r for r in tess if r["surface"] == "sphere"]
        lines += _fit_sentence(
            sphere,
            BENCH_METHODS,
            "triangles",
            0,
            "Frame time per extra triangle (sphere, linear fit)",
        )
    lt = results.get("lights")
    if lt:
        lines += ["", "## Number of lights (mid sphere)", ""]
        lines += [
            "| lights | method | frame ms | / phong | RMSE | per-triangle data |",
            "| ---: | --- | ---: | ---: | ---: | --- |",
        ]
        for r in lt:
            lines.append(
                f"| {r['lights']} | {r['method']} | {r['frame_ms']:.2f} | "
                f"{r.get('ratio_phong', float('nan')):.2f} | {_e(r['err_rmse'])} | "
                f"{'texture' if r['tri_texture'] else 'attributes'} ({r['bytes_per_tri']} B/tri) |"
            )
        cross = crossover(lt)
        lines += ["", cross]
    op = results.get("options")
    if op:
        lines += ["", "## Options and specializations (mid sphere)", ""]
        lines += [
            "| option | variant | method | frame ms | vs first | RMSE |",
            "| --- | --- | --- | ---: | ---: | ---: |",
        ]
        for r in op:
            vs = f"{r['ratio_vs_first']:.3f}" if "ratio_vs_first" in r else ""
            lines.append(
                f"| {r['option']} | {r['variant']} | {r['method']} | {r['frame_ms']:.2f} | {vs} | "
                f"{_e(r['err_rmse'])} |"
            )
    rs = results.get("resolution")
    if rs:
        lines += ["", "## Resolution (mid sphere)", ""]
        lines += [
            "| size | method | frame ms | covered px | ns / covered px |",
            "| ---: | --- | ---: | ---: | ---: |",
        ]
        for r in rs:
            lines.append(
                f"| {r['size']} | {r['method']} | {r['frame_ms']:.2f} | {r['covered_pixels']} | "
                f"{r['ns_per_pixel']:.2f} |"
            )
        methods = ("gouraud", "phong", "lee-jen", "walia-singh", "reference")
        lines += _fit_sentence(
            rs, methods, "covered_pixels", 2, "Frame time per extra covered pixel (linear fit)"
        )
    su = results.get("setup")
    if su:
        lines += ["", "## Numpy setup throughput and memory", ""]
        lines += [
            "| method | camera | triangles | setup M tri/s | relight M tri/s | peak B/tri "
            "| upload B/tri | prepare (with GL upload) M tri/s | relight (with upload) M tri/s |",
            "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        ]
        for r in su:
            applies = r.get("relight_applies", True)
            rel = f"{r['relight_tri_per_s'] / 1e6:.2f}" if applies else "— (uniforms only)"
            grel = f"{r['gl_relight_tri_per_s'] / 1e6:.2f}" if applies else "— (uniforms only)"
            lines.append(
                f"| {r['method']} | {r.get('camera', 'perspective')} | {r['triangles']} | "
                f"{r['setup_tri_per_s'] / 1e6:.2f} | {rel} | {r['peak_bytes_per_tri']:.0f} | "
                f"{r['upload_bytes_per_tri']:.0f} | {r['prepare_tri_per_s'] / 1e6:.2f} | "
                f"{grel} |"
            )
        lines += ["", "Targets on the 2-core machine: setup ≥ 2 M tri/s, relight ≥ 20 M tri/s."]
    hl = results.get("highlights")
    if hl:
        lines += ["", "## Pixels that need highlight work (walia-singh, one light)", ""]
        lines += [
            "| mesh | shininess | triangles | highlight culled (pixels) | highlight work (pixels) "
            "| diffuse culled (pixels) | highlight culled (triangles) |",
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
        ]
        for r in hl:
            lines.append(
                f"| {r['mesh']} | {r['shininess']:g} | {r['triangles']} | "
                f"{r['highlight_culled_pixels']:.1%} | {r['highlight_work_pixels']:.1%} | "
                f"{r['diffuse_culled_pixels']:.1%} | {r['highlight_culled_triangles']:.1%} |"
            )
        lines += [
            "",
            "Highlight work = covered pixels whose triangle's highlight was not culled (an upper "
            "bound: pixels of diffuse-culled or unlit triangles skip it too). The paper "
            "estimates 10 %.",
        ]
    lines.append("")
    return "\n".join(lines)


def crossover(rows: list[dict]) -> str:
    """Where walia-singh's frame time crosses phong's and lee-jen's as lights are added."""
    parts = []
    for other in ("phong", "lee-jen"):
        key = f"ratio_{other.replace('-', '_')}"
        seq = [(r["lights"], r[key]) for r in rows if r["method"] == "walia-singh" and key in r]
        seq.sort()
        if not seq:
            continue
        desc = ", ".join(f"{n}: {x:.2f}" for n, x in seq)
        slower = [n for n, x in seq if x > 1.0]
        if not slower:
            verdict = "walia-singh stays faster at every light count"
        elif len(slower) == len(seq):
            verdict = "walia-singh is slower at every light count"
        else:
            verdict = f"walia-singh becomes slower from {slower[0]} lights"
        parts.append(f"walia-singh / {other} by lights ({desc}): {verdict}.")
    return " ".join(parts)


_COLORS = {
    "flat": "#999999",
    "gouraud": "#1f77b4",
    "phong": "#2ca02c",
    "lee-jen": "#d62728",
    "walia-singh": "#9467bd",
    "reference": "#000000",
}


def _method_lines(ax, rows: list[dict], order: str, xkey: str) -> None:
    """One frame-time curve per method over ``rows``, sorted by ``order``."""
    for m in BENCH_METHODS:
        got = sorted((r for r in rows if r["method"] == m), key=lambda r: r[order])
        if got:
            x = [r[xkey] for r in got]
            y = [r["frame_ms"] for r in got]
            ax.plot(x, y, "o-", ms=3, color=_COLORS[m], label=m)


def write_plots(results: dict, out: Path) -> list[Path]:
    """The bench plots (needs matplotlib: ``pip install glshade[bench]``) and heat maps."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise GlshadeError(
            "the bench plots need matplotlib: pip install 'glshade[bench]' (or pass --no-plots)"
        ) from exc
    written = []
    tess = results.get("tessellation") or []
    surfaces = sorted({r["surface"] for r in tess})
    floor = 0.02 / 255

    def axes_err(ax):
        for t in TARGETS:
            ax.axhline(t, color="#bbbbbb", lw=0.8, ls="--")
            ax.text(
                ax.get_xlim()[0], t, f" {round(t * 255)}/255", va="bottom", fontsize=7, color="#888"
            )
        ax.set_yscale("log")
        ax.grid(True, which="major", alpha=0.3)

    for kind, xkey, xlabel in (
        ("error-time", "frame_ms", "GPU frame time (ms)"),
        ("error-triangles", "triangles", "triangles"),
    ):
        if not surfaces:
            break
        fig, axs = plt.subplots(1, len(surfaces), figsize=(5.2 * len(surfaces), 3.9), squeeze=False)
        for ax, surface in zip(axs[0], surfaces, strict=True):
            for m in BENCH_METHODS:
                if m == "reference":
                    continue
                got = sorted(
                    (r for r in tess if r["surface"] == surface and r["method"] == m),
                    key=lambda r: r["triangles"],
                )
                x = [r[xkey] for r in got]
                y = [max(r["err_rmse"], floor) for r in got]
                ax.plot(x, y, "o-", ms=3, lw=1.3, color=_COLORS[m], label=m)
            ax.set_xscale("log")
            if kind == "error-time":  # a decade or less: plain numbers, no crowded 3x10^1
                ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
                ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.set_xlabel(xlabel)
            ax.set_ylabel("RMSE vs reference (linear)")
            ax.set_title(f"{surface}: error vs {'time' if kind == 'error-time' else 'triangles'}")
            axes_err(ax)
        axs[0][0].legend(fontsize=8)
        fig.suptitle(results["meta"]["machine"], fontsize=8)
        fig.tight_layout()
        p = out / f"bench-{kind}.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        written.append(p)
    lt = results.get("lights") or []
    if lt:
        fig, ax = plt.subplots(figsize=(5.2, 3.9))
        _method_lines(ax, lt, "lights", "lights")
        ax.set_xscale("log", base=2)
        ax.set_xticks([r["lights"] for r in lt if r["method"] == "phong"])
        ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.set_xlabel("directional lights")
        ax.set_ylabel("GPU frame time (ms)")
        ax.set_title(f"cost vs lights ({lt[0]['triangles']} triangles, {lt[0]['size']}²)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        p = out / "bench-lights.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        written.append(p)
    rs = results.get("resolution") or []
    if rs:
        fig, ax = plt.subplots(figsize=(5.2, 3.9))
        _method_lines(ax, rs, "size", "covered_pixels")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("covered pixels")
        ax.set_ylabel("GPU frame time (ms)")
        ax.set_title("cost vs resolution")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        p = out / "bench-resolution.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        written.append(p)
    return written


def write_heatmaps(bench: Bench, out: Path) -> list[Path]:
    """Error heat maps (vmax 8/255) of the mid tessellation levels, one grid per surface."""
    from glshade.imaging.image import grid, heatmap, save_png

    written = []
    (out / "errors").mkdir(parents=True, exist_ok=True)
    for key, items in bench.heatmaps.items():
        images, labels = [], []
        for m, emap, img in items:
            if m == "reference":
                continue
            valid = np.isfinite(emap)
            images += [img, heatmap(np.where(valid, emap, 0.0), vmax=8 / 255, mask=valid)]
            labels += [m, f"{m} error (0-8/255)"]
        p = out / "errors" / f"{key}.png"
        save_png(p, grid(images, labels, ncols=4))
        written.append(p)
    return written
