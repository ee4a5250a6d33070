"""Measuring: the bench's scenes, timing and sweeps (no output files here).

Every method renders the same scenes with the same triangles; the error is taken against
``reference`` (exact analytic normals on the same triangles, so only shading error
counts, never silhouette) or, on a user's mesh (``--mesh``), against ``--against``. The
time is the GPU frame time of a fill-bound target (large size, several frames per sample,
``ctx.finish()``, warm-up, median of rounds, the methods interleaved A B A B in one
process so that machine drift cancels), plus the numpy setup and relight times.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from glshade.imaging import metrics
from glshade.methods import registry

SWEEPS = ("tessellation", "lights", "options", "resolution", "setup", "highlights", "controls")
#: the sweeps of ``--mesh FILE``: that mesh's frame time, errors and relight per method, and
#: its numpy setup throughput
MESH_SWEEPS = ("mesh", "mesh-setup")
#: the methods the option pairs compare (the per-pixel ones of SPEC §3)
PER_PIXEL = ("phong", "lee-jen", "walia-singh")
#: the setup sweep's rows when ``--methods`` is not given: (method, camera)
DEFAULT_SETUP_ROWS = (
    ("phong", "sphere"),
    ("lee-jen", "sphere"),
    ("walia-singh", "sphere"),
    ("walia-singh", "sphere-ortho"),
)
TARGETS = (1.0 / 255.0, 4.0 / 255.0)


def default_methods() -> tuple[str, ...]:
    """Every registered method (built-in first, then entry points and run-time ones)."""
    return registry.method_names()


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
    controls_lights: tuple[int, ...] = (1, 4, 16)  # the controls sweep's light counts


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
    controls_lights=(1, 4),
)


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

    def __init__(
        self,
        renderer,
        cfg: Config,
        out: Path,
        progress: bool = True,
        methods: tuple[str, ...] | None = None,
        mesh=None,
        against: str | None = None,
    ) -> None:
        self.r = renderer
        self.cfg = cfg
        self.out = out
        self.progress_enabled = progress
        self.cams = _cameras()
        self.heatmaps: dict[str, list] = {}
        self.chosen = methods is not None  # --methods given: the setup rows follow it
        self.methods = tuple(methods) if methods is not None else default_methods()
        self.mesh = mesh  # --mesh FILE
        self.against = against or "lee-jen"

    def _steps(self, sweeps) -> int:
        c = self.cfg
        n = {
            "tessellation": len(c.sphere_levels) + len(c.wave_levels),
            "lights": len(c.lights),
            "options": len(self._option_pairs()),
            "resolution": len(c.resolutions),
            "setup": len(self._setup_cases()),
            "highlights": len(self._highlight_cases()) if "walia-singh" in self.methods else 0,
            "controls": len(c.controls_lights) if "walia-singh" in self.methods else 0,
            "mesh": 1,
            "mesh-setup": len(self._mesh_methods()),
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
                results[sweep] = getattr(self, f"sweep_{sweep.replace('-', '_')}")()
        self.bar = None
        results["meta"]["renderer_limits"] = {
            k: v for k, v in r.limits.as_dict().items() if isinstance(v, (int, float, str))
        }
        return results

    def _meta(self, sweeps) -> dict:
        c = self.cfg
        return {
            "glshade_bench": 1,
            "renderer": self.r.limits.renderer or "?",
            "backend": self.r.backend,
            "cpu_count": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "machine": f"{self.r.limits.renderer or '?'}, {os.cpu_count()} cores",
            "config": {k: getattr(c, k) for k in c.__dataclass_fields__},
            "sweeps": list(sweeps),
            "methods": list(self.methods),
            "mesh": None if self.mesh is None else self.mesh.name,
            "against": self.against if self.mesh is not None else "reference",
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
        methods=None,
        size: int | None = None,
        material=None,
        overrides: dict | None = None,
        heatmap_key: str | None = None,
        relight: bool = True,
        against: str = "reference",
        **render,
    ) -> list[dict]:
        """Prepare every method on the same mesh, time them interleaved, read the images
        and compare each against ``against`` (rendered too when not among them); one row
        per method."""
        size = size or self.cfg.size
        r = self.r
        methods = list(self.methods if methods is None else methods)
        if against not in methods:
            methods.append(against)
        prepared = []
        try:
            for m in methods:
                scene = scene_for(mesh, m, size, camera, lights, material, **render)
                ov = overrides if (overrides and m != against) else None
                prepared.append(r.prepare(scene, variant_overrides=ov))
            times = frame_times(r, prepared, self.cfg.rounds, self.cfg.frames)
            images = []
            for p in prepared:
                r.draw(p, frames=1, finish=True)
                images.append(r.read(p).color)
            ref = images[methods.index(against)]
            rows = []
            for m, p, t, img in zip(methods, prepared, times, images, strict=True):
                err, emap = metrics.compare(img, ref)
                d = p.draws[0]
                row = {
                    "method": m,
                    "against": against,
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
                if relight and m != against:
                    s = relight_seconds(
                        r, p, tuple(lights), _turned(lights), self.cfg.relight_repeats
                    )
                    row["relight_s"] = s
                    row["relight_ns_per_tri"] = s / p.triangles * 1e9
                rows.append(row)
                if heatmap_key is not None and m != against:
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
        # from the point light's place at the sphere: the falloff (4-10 degrees) crosses it
        spot = (Light("spot", position=(3.0, 3.0, 4.0), direction=(-3.0, -3.0, -4.0),
                      inner_angle=4.0, outer_angle=10.0),)  # fmt: skip
        cam, ortho = "sphere", "sphere-ortho"
        L = None
        pp = tuple(m for m in PER_PIXEL if m in self.methods)
        w = tuple(m for m in ("walia-singh",) if m in self.methods)
        pairs = [
            ("highlight culling", "on", w, {}, None, cam, L, False),
            ("highlight culling", "off", w, {"highlight_culling": False}, None, cam, L, False),
            ("specular", "pow", pp, {}, None, cam, L, False),
            ("specular", "lut", pp, {"specular_lut": True}, None, cam, L, False),
            ("barycentrics", "perspective", pp, {}, None, cam, L, False),
            ("barycentrics", "screen", pp, {"barycentrics": "screen"}, None, cam, L, False),
            ("light", "directional", pp, {}, None, cam, L, False),
            ("light", "point", pp, {}, None, cam, point, False),
            ("light", "spot", pp, {}, None, cam, spot, False),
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
        return [p for p in pairs if p[2]]  # the options of the methods measured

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
        methods = [m for m in self.methods if m not in ("flat", "reference")]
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
        for m, cam in self._setup_cases():
            rows.append(self._setup_row(m, cam))
            self.bar.update(label=f"setup {m}")
        return rows

    def _setup_cases(self) -> list[tuple[str, str]]:
        """(method, camera) rows of the setup sweep: phong, lee-jen and walia-singh (both
        cameras) by default — the other built-ins and hybrid/schlick share phong's setup;
        with ``--methods`` every method named but ``reference``, walia-singh with both."""
        if not self.chosen:
            return [c for c in DEFAULT_SETUP_ROWS if c[0] in self.methods]
        out = []
        for m in self.methods:
            if m == "reference":
                continue
            out.append((m, "sphere"))
            if m == "walia-singh":
                out.append((m, "sphere-ortho"))
        return out

    def _mesh_methods(self) -> list[str]:
        """The methods measured on ``--mesh`` (``reference`` only on an analytic one)."""
        if self.mesh is None:
            return []
        exact = bool(self.mesh.analytic.get("kind"))
        return [m for m in self.methods if m != "reference" or exact]

    def sweep_mesh(self) -> list[dict]:
        """``--mesh FILE``: every method on the user's mesh, auto-framed, one light: frame
        time, setup, relight and the error against ``--against``."""
        rows = self.measure(
            self.mesh,
            None,
            _lights(1),
            self._mesh_methods(),
            heatmap_key="mesh",
            against=self.against,
        )
        for row in rows:
            row.update(surface=self.mesh.name)
        self.bar.update(label="mesh")
        return rows

    def sweep_mesh_setup(self) -> list[dict]:
        """``--mesh FILE``: the numpy setup and relight throughput on the user's mesh."""
        rows = []
        for m in self._mesh_methods():
            rows.append(self._setup_row(m, None, self.mesh))
            self.bar.update(label=f"mesh setup {m}")
        return rows

    def _setup_row(self, method: str, cam: str | None = "sphere", mesh=None) -> dict:
        import tracemalloc

        from glshade.geometry import parallel, setup

        if mesh is None:
            s = self.cfg.setup_segments
            mesh = _mesh("sphere", s) if s != 1000 else _mesh_million()
        camera = None if cam is None else self.cams[cam]
        scene = scene_for(mesh, method, 64, camera, _lights(1))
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
            "camera": "auto" if cam is None else self.cams[cam].projection,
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

    def sweep_controls(self) -> list[dict]:
        """See :func:`sweep_controls`."""
        return sweep_controls(self)

    def sweep_highlights(self) -> list[dict]:
        """Share of covered pixels whose triangle's highlight work was culled (walia-singh's
        culling: only when it is measured)."""
        rows = []
        if "walia-singh" not in self.methods:
            return rows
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
                d = p.draws[0]
                upload = d.geometry_vbo.size + d.staging.nbytes  # buffers and textures
                relight = relight_seconds(bench.r, p, lights, _turned(lights), c.relight_repeats)
                move = camera_move_seconds(bench.r, p, cams, c.relight_repeats)
                timed.append((controls, p, prep_s, upload, relight, move))
            frames = frame_times(bench.r, prepared, c.rounds, c.frames)
            for (controls, p, prep_s, upload, relight, move), f in zip(timed, frames, strict=True):
                d = p.draws[0]
                rows.append(
                    {
                        "method": "walia-singh",
                        "controls": controls,
                        "lights": n,
                        "triangles": d.geom.count,
                        "size": c.size,
                        "where": "per pixel"
                        if d.variant.per_pixel
                        else "vertex stage"
                        if d.variant.gpu_controls
                        else "numpy",
                        "upload_bytes": upload,
                        "upload_bytes_per_tri": upload / d.geom.count,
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
        bench.bar.update(label=f"controls {n} lights")
    return rows


def _mesh_million():
    """The 1M-triangle sphere of the setup sweep: 1000 segments x 501 rings."""
    from glshade.meshes import builtin

    return builtin("sphere", segments=1000, rings=501)
