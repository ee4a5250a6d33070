"""Measuring: the bench's scenes, timing and sweeps (no output files here).

Every method renders the same scenes with the same triangles; the error is taken against
``reference`` (exact analytic normals on the same triangles, so only shading error
counts, never silhouette) or, on a user's mesh (``--mesh``), against ``--against``. The
time is the GPU frame time of a fill-bound target (large size, several frames per sample,
``ctx.finish()``, warm-up, median of rounds, the methods interleaved A B A B in one
process so that machine drift cancels), plus the numpy setup and relight times.
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import glshade.tools.bench.shadows as shadows
from glshade.imaging import metrics
from glshade.methods.registry import reference_for
from glshade.tools.bench.config import (
    DEFAULT_SETUP_ROWS,
    FULL,
    MESH_SWEEPS,
    PER_PIXEL,
    QUICK,
    SWEEPS,
    TARGETS,
    Config,
    _cameras,
    _lights,
    _mesh,
    default_methods,
    scene_for,
)
from glshade.tools.bench.floor import sweep_floor
from glshade.tools.bench.throughput import setup_row, sweep_controls
from glshade.tools.bench.timing import _turned, frame_times, relight_seconds

if TYPE_CHECKING:
    from glshade.tools.progress import Progress

__all__ = [
    "FULL",
    "MESH_SWEEPS",
    "QUICK",
    "SWEEPS",
    "TARGETS",
    "Bench",
    "Config",
    "default_methods",
    "scene_for",
]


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
        #: the progress bar while :meth:`run` runs (the sweeps advance it with :meth:`step`)
        self.bar: Progress | None = None
        self.cams = _cameras()
        self.heatmaps: dict[str, list] = {}
        self.chosen = methods is not None  # --methods given: the setup rows follow it
        self.methods = tuple(methods) if methods is not None else default_methods()
        self.mesh = mesh  # --mesh FILE
        self.against = against or "lee-jen"
        #: methods asked for (or registered) that a sweep cannot measure, and why
        self.skipped: dict[str, str] = {}
        exact = mesh is None or bool(mesh.analytic.get("kind"))
        if not exact and "reference" in self.methods:
            why = (
                "the exact normals of an analytic builtin surface; a mesh file has none, so "
                "the mesh sweeps measure the others against --against"
            )
            if self.chosen:
                from glshade.errors import GlshadeError

                raise GlshadeError(
                    f"--methods reference with --mesh {mesh.name}: reference needs {why} "
                    f"(default lee-jen); drop reference from --methods"
                )
            self.skipped["reference on your mesh"] = f"it needs {why}"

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
            "floor": 1,
            "mesh": 1,
            "mesh-setup": len(self._mesh_methods()),
            "shadows": 3
            * len(
                shadows.QUICK_MAP_SIZES if c.rounds <= shadows.QUICK_ROUNDS else shadows.MAP_SIZES
            ),
        }
        return 1 + sum(n[s] for s in sweeps)

    def step(self, label: str) -> None:
        """Advance the progress bar by one step, showing ``label`` (during :meth:`run`)."""
        assert self.bar is not None, "Bench.step is called by the sweeps inside run()"
        self.bar.update(label=label)

    def run(self, sweeps) -> dict:
        from glshade.tools.progress import Progress

        r = self.r
        self.check_methods()
        self._note_skips(sweeps)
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

    def check_methods(self) -> None:
        """Render every method once, small, before measuring anything: a method that
        cannot render here (its GLSL does not compile, its setup raises) refuses the run
        with its reason rather than stopping it halfway or being left out."""
        from glshade.errors import GlshadeError
        from glshade.meshes import builtin

        failed = []
        for m in self.methods:
            scene = scene_for(builtin("icosphere", level=1), m, 16, self.cams["sphere"], _lights(1))
            try:
                self.r.render(scene)
            except GlshadeError as exc:
                failed.append(f"{m}: {exc}")
        if failed:
            raise GlshadeError("--methods: cannot measure " + "; ".join(failed))

    def _note_skips(self, sweeps) -> None:
        """The requested methods a sweep leaves out, and why (for the report)."""
        why = {
            "resolution": (
                ("flat",),
                "lit once per triangle, its cost does not grow with the pixels",
            ),
            "options": (
                tuple(m for m in self.methods if m not in PER_PIXEL),
                f"the option pairs compare {', '.join(PER_PIXEL)}",
            ),
            "highlights": (
                tuple(m for m in self.methods if m != "walia-singh"),
                "walia-singh's highlight culling",
            ),
            "controls": (
                tuple(m for m in self.methods if m != "walia-singh"),
                "walia-singh's control values",
            ),
        }
        if self.chosen:
            why["setup"] = (("reference",), "no setup of its own (the exact normals)")
        for sweep, (methods, reason) in why.items():
            left = [m for m in methods if m in self.methods]
            if sweep in sweeps and left:
                self.skipped[f"{', '.join(left)} in the {sweep} sweep"] = reason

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
            "skipped": dict(self.skipped),
            "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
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
            # a method with a lighting model of its own is measured against the reference
            # lit with that model (rendered here, not timed)
            refs = {m: reference_for(m) if against == "reference" else against for m in methods}
            ref_images = {against: images[methods.index(against)]}
            for name in dict.fromkeys(refs.values()):
                if name not in ref_images:
                    sc = scene_for(mesh, name, size, camera, lights, material, **render)
                    ref_images[name] = r.render(sc).color
            rows = []
            for m, p, t, img in zip(methods, prepared, times, images, strict=True):
                err, emap = metrics.compare(img, ref_images[refs[m]])
                d = p.stats().draws[0]
                row = {
                    "method": m,
                    "against": refs[m],
                    "triangles": p.triangles,
                    "size": size,
                    "lights": len(lights),
                    **t,
                    "setup_s": p.setup_seconds,
                    "setup_ns_per_tri": p.setup_seconds / p.triangles * 1e9,
                    **{f"err_{k}": v for k, v in err.items()},
                    "tri_texture": d.texture_path,
                    "bytes_per_tri": int(sum(d.bytes_per_triangle.values())),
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
                self.step(f"tessellation {surface} {level}")
        return rows

    def sweep_lights(self) -> list[dict]:
        rows = []
        mesh = _mesh("sphere", self.cfg.mid_sphere)
        for n in self.cfg.lights:
            got = self.measure(mesh, self.cams["sphere"], _lights(n))
            for row in got:
                row.update(surface="sphere", level=self.cfg.mid_sphere)
            rows += got
            self.step(f"lights {n}")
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
                    own = reference_for(m)  # the reference lit with m's lighting model
                    key = (cam, lights, material is not None, own)
                    if key not in refs:
                        sc = scene_for(mesh, own, self.cfg.size, self.cams[cam], lights, material)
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
                            "effects": p.stats().draws[0].effects,
                        }
                    )
            finally:
                for p in preps:
                    p.release()
            for _ in variants:
                self.step(f"options {option}")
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
            self.step(f"resolution {s}")
        return rows

    def sweep_setup(self) -> list[dict]:
        """Numpy setup and relight throughput (and peak traced memory) on a big sphere."""
        rows = []
        for m, cam in self._setup_cases():
            rows.append(self._setup_row(m, cam))
            self.step(f"setup {m}")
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
        self.step("mesh")
        return rows

    def sweep_mesh_setup(self) -> list[dict]:
        """``--mesh FILE``: the numpy setup and relight throughput on the user's mesh."""
        rows = []
        for m in self._mesh_methods():
            rows.append(self._setup_row(m, None, self.mesh))
            self.step(f"mesh setup {m}")
        return rows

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

    def sweep_shadows(self) -> list[dict]:
        """See :mod:`glshade.tools.bench.shadows`."""
        return shadows.sweep_shadows(self)

    def sweep_controls(self) -> list[dict]:
        """See :func:`sweep_controls`."""
        return sweep_controls(self)

    def sweep_floor(self) -> list[dict]:
        """See :func:`sweep_floor`."""
        return sweep_floor(self)

    def _setup_row(self, method: str, cam: str | None = "sphere", mesh=None) -> dict:
        return setup_row(self, method, cam, mesh)

    def sweep_highlights(self) -> list[dict]:
        """Share of covered pixels whose triangle's highlight work was culled (walia-singh's
        culling: only when it is measured)."""
        rows: list[dict] = []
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
            self.step(f"highlights {name}")
        return rows
