"""Reporting: analysis of a bench's results and its output files (JSON, CSV, Markdown,
plots, heat maps), written atomically: into a staging folder first, then renamed into
place together, so that an interrupted bench leaves the previous set or the new one,
never a partial or truncated one.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import shutil
import signal
import statistics
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np

from glshade.errors import GlshadeError
from glshade.tools.bench.measure import MESH_SWEEPS, SWEEPS, TARGETS, default_methods


def _methods_in(rows: list[dict]) -> list[str]:
    """The methods of some rows, in the order they first appear."""
    return list(dict.fromkeys(r["method"] for r in rows))


def _levels(rows: list[dict], surface: str, method: str) -> list[dict]:
    """The rows of one surface and method, fewest triangles first."""
    got = (r for r in rows if r["surface"] == surface and r["method"] == method)
    return sorted(got, key=lambda r: r["triangles"])


def add_analysis(results: dict) -> dict:
    """Add the derived tables (``headline`` from the tessellation sweep) to ``results``."""
    if results.get("tessellation"):
        results["headline"] = headline(results["tessellation"], methods=results["meta"]["methods"])
    return results


# -- analysis ----------------------------------------------------------------------------
def headline(rows: list[dict], targets=TARGETS, methods=None) -> list[dict]:
    """Per surface, target RMSE and method (default every registered one): the fewest
    triangles of the sweep that reach the target, and the frame time there (None when no
    level does)."""
    out = []
    surfaces = sorted({r["surface"] for r in rows})
    methods = list(methods) if methods is not None else list(default_methods())
    for surface in surfaces:
        for target in targets:
            for m in methods:
                if m == "reference":
                    continue
                got = _levels(rows, surface, m)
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


def _fit_sentence(rows, x: str, digits: int, label: str) -> list[str]:
    """Summary lines: each method's marginal frame time per unit of ``x`` (the slope of a
    least-squares line through its rows, in ns), after ``label``."""
    fits = []
    for m in _methods_in(rows):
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


@contextlib.contextmanager
def _signals_held():
    """SIGINT and SIGTERM held back (delivered on exit) while the staged files are renamed
    into place: those few renames finish together or, on SIGKILL, not at all."""
    held = (signal.SIGINT, signal.SIGTERM)
    main = threading.current_thread() is threading.main_thread()
    if main and hasattr(signal, "pthread_sigmask"):
        old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
        try:
            yield
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
    else:
        yield


def _terminate(signum, frame):
    from glshade.tools.guard import Terminated  # the CLI's "terminated (SIGTERM)", 143

    raise Terminated(signum)


def write_all(results: dict, heatmaps: dict, out: Path, plots: bool = True) -> list[Path]:
    """Every output of a bench run, atomically: written into a staging folder inside
    ``out`` (``.staging-*``, removed whatever happens), then renamed into place together
    once all succeeded. An interrupted bench (Ctrl-C, SIGTERM, an error while writing)
    leaves ``out`` as it was: the previous run's files or none, never a partial or
    truncated set. Returns the final paths."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=out))
    except OSError as exc:
        raise GlshadeError(f"-o {out}: cannot write the bench outputs there ({exc})") from None
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main else None
    try:
        try:
            write_outputs(results, stage, plots=plots)
            write_heatmaps(heatmaps, stage)
        except OSError as exc:
            raise GlshadeError(f"-o {out}: writing the bench outputs failed ({exc})") from None
        files = sorted(p.relative_to(stage) for p in stage.rglob("*") if p.is_file())
        with _signals_held():
            for rel in files:
                (out / rel).parent.mkdir(parents=True, exist_ok=True)
                os.replace(stage / rel, out / rel)
        return [out / rel for rel in files]
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if main:
            signal.signal(signal.SIGTERM, previous)


def write_outputs(results: dict, out: Path, plots: bool = True) -> None:
    """bench.json, bench.csv, summary.md and (optionally) the plots, into ``out`` as they
    are (:func:`write_all` stages them and renames them into place)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(_clean(results), indent=1) + "\n")
    rows = []
    for sweep in (*SWEEPS, *MESH_SWEEPS, "headline"):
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


Column = tuple[str, str, Callable[[dict], str]]
"""A Markdown table column: header, alignment rule (``---`` or ``---:``) and the cell of a
row."""

_L, _R = "---", "---:"  # left- and right-aligned


def _table(rows: list[dict], columns: tuple[Column, ...]) -> list[str]:
    """A Markdown table: the header and alignment lines of ``columns``, then a line per row."""
    lines = ["| " + " | ".join(c[i] for c in columns) + " |" for i in (0, 1)]
    return lines + ["| " + " | ".join(c[2](r) for c in columns) + " |" for r in rows]


def _ratio(key: str) -> Callable[[dict], str]:
    return lambda r: f"{r.get(key, float('nan')):.2f}"


def _field(key: str, spec: str = "") -> Callable[[dict], str]:
    return lambda r: format(r[key], spec)


def _relight(key: str) -> Callable[[dict], str]:
    """A relight throughput cell (M tri/s), or why there is none."""
    return lambda r: (
        f"{r[key] / 1e6:.2f}" if r.get("relight_applies", True) else "— (uniforms only)"
    )


_METHOD: Column = ("method", _L, _field("method"))
_FRAME_MS: Column = ("frame ms", _R, _field("frame_ms", ".2f"))
_PHONG: Column = ("/ phong", _R, _ratio("ratio_phong"))
_LEE_JEN: Column = ("/ lee-jen", _R, _ratio("ratio_lee_jen"))
_RMSE: Column = ("RMSE", _R, lambda r: _e(r["err_rmse"]))
_MAX: Column = ("max", _R, lambda r: _e(r["err_max"]))
_OVER_STEP: Column = ("> 1/255", _R, _field("err_over_step", ".1%"))
_SETUP_US: Column = ("setup µs", _R, lambda r: f"{r['setup_s'] * 1e6:.0f}")
_RELIGHT_US: Column = ("relight µs", _R, lambda r: _us(r.get("relight_s")))

_HEADLINE: tuple[Column, ...] = (
    ("surface", _L, _field("surface")),
    ("target RMSE", _L, lambda r: f"{r['target_steps']}/255"),
    _METHOD,
    ("triangles", _R, lambda r: "not reached" if r["triangles"] is None else f"{r['triangles']}"),
    ("frame ms", _R, lambda r: _ms(r["frame_ms"])),
)
_TESSELLATION: tuple[Column, ...] = (
    ("surface", _L, _field("surface")),
    ("triangles", _R, _field("triangles")),
    _METHOD,
    _FRAME_MS,
    _PHONG,
    _LEE_JEN,
    _RMSE,
    _MAX,
    ("p99", _R, lambda r: _e(r["err_p99"])),
    _OVER_STEP,
    _SETUP_US,
    _RELIGHT_US,
)
_LIGHTS: tuple[Column, ...] = (
    ("lights", _R, _field("lights")),
    _METHOD,
    _FRAME_MS,
    _PHONG,
    _RMSE,
    (
        "per-triangle data",
        _L,
        lambda r: f"{'texture' if r['tri_texture'] else 'attributes'} ({r['bytes_per_tri']} B/tri)",
    ),
)
_OPTIONS: tuple[Column, ...] = (
    ("option", _L, _field("option")),
    ("variant", _L, _field("variant")),
    _METHOD,
    _FRAME_MS,
    ("vs first", _R, lambda r: f"{r['ratio_vs_first']:.3f}" if "ratio_vs_first" in r else ""),
    _RMSE,
)
_RESOLUTION: tuple[Column, ...] = (
    ("size", _R, _field("size")),
    _METHOD,
    _FRAME_MS,
    ("covered px", _R, _field("covered_pixels")),
    ("ns / covered px", _R, _field("ns_per_pixel", ".2f")),
)
_SETUP: tuple[Column, ...] = (
    _METHOD,
    ("camera", _L, lambda r: f"{r.get('camera', 'perspective')}"),
    ("triangles", _R, _field("triangles")),
    ("setup M tri/s", _R, lambda r: f"{r['setup_tri_per_s'] / 1e6:.2f}"),
    ("relight M tri/s", _R, _relight("relight_tri_per_s")),
    ("peak B/tri", _R, _field("peak_bytes_per_tri", ".0f")),
    ("upload B/tri", _R, _field("upload_bytes_per_tri", ".0f")),
    ("prepare (with GL upload) M tri/s", _R, lambda r: f"{r['prepare_tri_per_s'] / 1e6:.2f}"),
    ("relight (with upload) M tri/s", _R, _relight("gl_relight_tri_per_s")),
)
_HIGHLIGHTS: tuple[Column, ...] = (
    ("mesh", _L, _field("mesh")),
    ("shininess", _R, _field("shininess", "g")),
    ("triangles", _R, _field("triangles")),
    ("highlight culled (pixels)", _R, _field("highlight_culled_pixels", ".1%")),
    ("highlight work (pixels)", _R, _field("highlight_work_pixels", ".1%")),
    ("diffuse culled (pixels)", _R, _field("diffuse_culled_pixels", ".1%")),
    ("highlight culled (triangles)", _R, _field("highlight_culled_triangles", ".1%")),
)


_CONTROLS: tuple[Column, ...] = (
    ("lights", _R, _field("lights")),
    ("controls", _L, _field("controls")),
    ("formed", _L, _field("where")),
    ("triangles", _R, _field("triangles")),
    ("upload B/tri", _R, _field("upload_bytes_per_tri", ".0f")),
    ("upload MiB", _R, lambda r: f"{r['upload_bytes'] / 2**20:.0f}"),
    ("prepare s", _R, _field("prepare_s", ".2f")),
    ("relight ms", _R, lambda r: f"{1e3 * r['relight_s']:.2f}"),
    ("camera move ms", _R, lambda r: f"{1e3 * r['camera_move_s']:.2f}"),
    ("frame ms", _R, lambda r: _ms(r["frame_ms"])),
    (
        "frame gpu/cpu",
        _R,
        lambda r: f"{r['frame_ratio_cpu']:.2f}" if "frame_ratio_cpu" in r else "",
    ),
)


def _mesh_columns(against: str) -> tuple[Column, ...]:
    """The columns of the --mesh table (errors against the method ``against``)."""
    rmse = (f"RMSE vs {against}",) + _RMSE[1:]
    return (_METHOD, _FRAME_MS, _PHONG, _LEE_JEN, rmse, _MAX, _OVER_STEP, _SETUP_US, _RELIGHT_US)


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
        lines += _table(results["headline"], _HEADLINE)
        lines += ["", "## Tessellation sweep", ""]
        lines += _table(tess, _TESSELLATION)
        ws = [r for r in tess if r["method"] == "walia-singh" and "ratio_lee_jen" in r]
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
        label = "Frame time per extra triangle (sphere, linear fit)"
        lines += _fit_sentence(sphere, "triangles", 0, label)
    lt = results.get("lights")
    if lt:
        lines += ["", "## Number of lights (mid sphere)", ""]
        lines += _table(lt, _LIGHTS)
        lines += ["", crossover(lt)]
    op = results.get("options")
    if op:
        lines += ["", "## Options and specializations (mid sphere)", ""]
        lines += _table(op, _OPTIONS)
    rs = results.get("resolution")
    if rs:
        lines += ["", "## Resolution (mid sphere)", ""]
        lines += _table(rs, _RESOLUTION)
        label = "Frame time per extra covered pixel (linear fit)"
        lines += _fit_sentence(rs, "covered_pixels", 2, label)
    mesh = results.get("mesh")
    if mesh:
        against = mesh[0]["against"]
        lines += ["", f"## Your mesh: {mesh[0]['surface']} ({mesh[0]['triangles']} triangles)"]
        lines += [
            "",
            f"Auto-framed, one directional light; errors against `{against}` (a mesh file "
            "has no exact surface, so this is a difference between methods, not an error).",
            "",
        ]
        lines += _table(mesh, _mesh_columns(against))
    setup_tables = (
        ("setup", "Numpy setup throughput and memory"),
        ("mesh-setup", "Numpy setup throughput on your mesh"),
    )
    for key, title in setup_tables:
        if results.get(key):
            lines += _setup_table(results[key], title)
    ct = results.get("controls")
    if ct:
        size = ct[0]["size"]
        lines += [
            "",
            f"## Control values in numpy or in the vertex stage ({size}², walia-singh)",
            "",
        ]
        lines += _table(ct, _CONTROLS)
        lines += [
            "",
            '`controls = "gpu"` uploads the six keypoint normals (and the corners, for a '
            "perspective highlight) once; a relight or camera move is then uniforms only, and "
            "the vertex stage forms the control values every frame (per pixel where they "
            "outgrow the varyings). Relight and camera move: the call itself (numpy and "
            "upload); its draw is in the frame time.",
        ]
    hl = results.get("highlights")
    if hl:
        lines += ["", "## Pixels that need highlight work (walia-singh, one light)", ""]
        lines += _table(hl, _HIGHLIGHTS)
        lines += [
            "",
            "Highlight work = covered pixels whose triangle's highlight was not culled (an upper "
            "bound: pixels of diffuse-culled or unlit triangles skip it too). The paper "
            "estimates 10 %.",
        ]
    lines.append("")
    return "\n".join(lines)


def _setup_table(su: list[dict], title: str) -> list[str]:
    """The setup-throughput table of some setup rows."""
    lines = ["", f"## {title}", ""]
    lines += _table(su, _SETUP)
    lines += ["", "Targets on the 2-core machine: setup ≥ 2 M tri/s, relight ≥ 20 M tri/s."]
    return lines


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
    "hybrid": "#ff7f0e",
    "schlick": "#17becf",
}
#: colours of other registered methods, in turn
_MORE_COLORS = ("#8c564b", "#e377c2", "#bcbd22", "#7f7f7f", "#aec7e8", "#98df8a")


def _color(m: str, methods: list[str]) -> str:
    if m in _COLORS:
        return _COLORS[m]
    others = [x for x in methods if x not in _COLORS]
    return _MORE_COLORS[others.index(m) % len(_MORE_COLORS)]


def _method_lines(ax, rows: list[dict], order: str, xkey: str) -> None:
    """One frame-time curve per method over ``rows``, sorted by ``order``."""
    methods = _methods_in(rows)
    for m in methods:
        got = sorted((r for r in rows if r["method"] == m), key=lambda r: r[order])
        if got:
            x = [r[xkey] for r in got]
            y = [r["frame_ms"] for r in got]
            ax.plot(x, y, "o-", ms=3, color=_color(m, methods), label=m)


def _time_axes(ax, xlabel: str, title: str) -> None:
    """Labels, grid and legend of a frame-time plot."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel("GPU frame time (ms)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)


def _save(plt, fig, path: Path) -> Path:
    """``fig`` laid out, written to ``path`` (90 dpi) and closed; returns ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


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
        methods = _methods_in(tess)
        for ax, surface in zip(axs[0], surfaces, strict=True):
            for m in methods:
                if m == "reference":
                    continue
                got = _levels(tess, surface, m)
                x = [r[xkey] for r in got]
                y = [max(r["err_rmse"], floor) for r in got]
                ax.plot(x, y, "o-", ms=3, lw=1.3, color=_color(m, methods), label=m)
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
        written.append(_save(plt, fig, out / f"bench-{kind}.png"))
    lt = results.get("lights") or []
    if lt:
        fig, ax = plt.subplots(figsize=(5.2, 3.9))
        _method_lines(ax, lt, "lights", "lights")
        ax.set_xscale("log", base=2)
        ax.set_xticks(sorted({r["lights"] for r in lt}))
        ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
        title = f"cost vs lights ({lt[0]['triangles']} triangles, {lt[0]['size']}²)"
        _time_axes(ax, "directional lights", title)
        written.append(_save(plt, fig, out / "bench-lights.png"))
    rs = results.get("resolution") or []
    if rs:
        fig, ax = plt.subplots(figsize=(5.2, 3.9))
        _method_lines(ax, rs, "size", "covered_pixels")
        ax.set_xscale("log")
        ax.set_yscale("log")
        _time_axes(ax, "covered pixels", "cost vs resolution")
        written.append(_save(plt, fig, out / "bench-resolution.png"))
    return written


def write_heatmaps(heatmaps: dict, out: Path) -> list[Path]:
    """Error heat maps (vmax 8/255) of the mid tessellation levels, one grid per surface
    (``heatmaps``: key -> [(method, error map, image)], :attr:`Bench.heatmaps`)."""
    from glshade.imaging.colormap import heatmap
    from glshade.imaging.grid import grid
    from glshade.imaging.save import save_png

    written = []
    (out / "errors").mkdir(parents=True, exist_ok=True)
    for key, items in heatmaps.items():
        images, labels = [], []
        for m, emap, img in items:
            valid = np.isfinite(emap)
            images += [img, heatmap(np.where(valid, emap, 0.0), vmax=8 / 255, mask=valid)]
            labels += [m, f"{m} error (0-8/255)"]
        p = out / "errors" / f"{key}.png"
        save_png(p, grid(images, labels, ncols=4))
        written.append(p)
    return written
