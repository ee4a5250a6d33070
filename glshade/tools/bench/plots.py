"""The bench's plots (matplotlib, the optional extra ``glshade[bench]``) and error heat
maps, written as PNG files."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glshade.errors import GlshadeError
from glshade.tools.bench.analysis import levels, methods_in
from glshade.tools.bench.config import TARGETS

_COLORS = {
    "flat": "#999999",
    "gouraud": "#1f77b4",
    "phong": "#2ca02c",
    "lee-jen": "#d62728",
    "walia-singh": "#9467bd",
    "reference": "#000000",
    "hybrid": "#ff7f0e",
    "schlick": "#17becf",
    "pn-triangles": "#e377c2",
    "bishop-weimer": "#8c564b",
}
#: colours of other registered methods, in turn
_MORE_COLORS = ("#bcbd22", "#7f7f7f", "#aec7e8", "#98df8a", "#ffbb78", "#c5b0d5")


def _color(m: str, methods: list[str]) -> str:
    if m in _COLORS:
        return _COLORS[m]
    others = [x for x in methods if x not in _COLORS]
    return _MORE_COLORS[others.index(m) % len(_MORE_COLORS)]


def _method_lines(ax, rows: list[dict], order: str, xkey: str) -> None:
    """One frame-time curve per method over ``rows``, sorted by ``order``."""
    methods = methods_in(rows)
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


def _plain_log_ticks(matplotlib, ax) -> None:
    """Labelled ticks at 1, 2 and 5 times the powers of ten on a log axis, as plain
    numbers: a range under a decade (frame times of 8 to 40 ms) has no power of ten
    inside it and would otherwise show no label at all."""
    ticker = matplotlib.ticker
    ax.xaxis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_locator(ticker.LogLocator(base=10, subs=(3.0, 4.0, 6.0, 7.0, 8.0, 9.0)))
    ax.xaxis.set_minor_formatter(ticker.NullFormatter())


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
        methods = methods_in(tess)
        for ax, surface in zip(axs[0], surfaces, strict=True):
            for m in methods:
                if m == "reference":
                    continue
                got = levels(tess, surface, m)
                x = [r[xkey] for r in got]
                y = [max(r["err_rmse"], floor) for r in got]
                ax.plot(x, y, "o-", ms=3, lw=1.3, color=_color(m, methods), label=m)
            ax.set_xscale("log")
            if kind == "error-time":  # often under a decade: ticks at 1, 2, 5 x 10^k
                _plain_log_ticks(matplotlib, ax)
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
    (``heatmaps``: key -> [(method, error map, image)], :attr:`Bench.heatmaps`): the
    images on top, their heat maps below, each tile titled with its method alone (the
    rows say what they show), so no title is cut short on a small tile."""
    from glshade.imaging.colormap import heatmap
    from glshade.imaging.grid import grid
    from glshade.imaging.save import save_png

    written = []
    (out / "errors").mkdir(parents=True, exist_ok=True)
    for key, items in heatmaps.items():
        images = [img for _, _, img in items]
        labels = [m for m, _, _ in items]
        for _, emap, _ in items:
            valid = np.isfinite(emap)
            images.append(heatmap(np.where(valid, emap, 0.0), vmax=8 / 255, mask=valid))
        labels += labels
        p = out / "errors" / f"{key}.png"
        rows = [key, "error 0-8/255"]
        save_png(p, grid(images, labels, ncols=len(items), row_titles=rows))
        written.append(p)
    return written
