"""Analysis of a bench's rows: the headline (fewest triangles to a target error), line
fits, the walia-singh crossovers, and the spread of a set of samples."""

from __future__ import annotations

import math
import statistics

import numpy as np

from glshade.tools.bench.config import TARGETS, default_methods


def methods_in(rows: list[dict]) -> list[str]:
    """The methods of some rows, in the order they first appear."""
    return list(dict.fromkeys(r["method"] for r in rows))


def levels(rows: list[dict], surface: str, method: str) -> list[dict]:
    """The rows of one surface and method, fewest triangles first."""
    got = (r for r in rows if r["surface"] == surface and r["method"] == method)
    return sorted(got, key=lambda r: r["triangles"])


def add_analysis(results: dict) -> dict:
    """Add the derived tables (``headline`` from the tessellation sweep) to ``results``."""
    if results.get("tessellation"):
        results["headline"] = headline(results["tessellation"], methods=results["meta"]["methods"])
    return results


def headline(rows: list[dict], targets=TARGETS, methods=None) -> list[dict]:
    """Per surface, target RMSE and method (default every registered one): the fewest
    triangles of the sweep that reach the target, and the frame time there (median, min
    and max of its rounds; None when no level does)."""
    out = []
    surfaces = sorted({r["surface"] for r in rows})
    methods = list(methods) if methods is not None else list(default_methods())
    for surface in surfaces:
        for target in targets:
            for m in methods:
                if m == "reference":
                    continue
                got = levels(rows, surface, m)
                hit = next((r for r in got if r["err_rmse"] <= target), None)
                out.append(
                    {
                        "surface": surface,
                        "target_rmse": target,
                        "target_steps": round(target * 255),
                        "method": m,
                        "triangles": hit["triangles"] if hit else None,
                        "frame_ms": hit["frame_ms"] if hit else None,
                        "frame_ms_min": hit.get("frame_ms_min") if hit else None,
                        "frame_ms_max": hit.get("frame_ms_max") if hit else None,
                        "setup_s": hit["setup_s"] if hit else None,
                    }
                )
    return out


def fit(x, y) -> tuple[float, float]:
    """Least-squares line y = a + b x."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan"), float("nan")
    b, a = np.polyfit(x, y, 1)
    return float(a), float(b)


def fit_sentence(rows, x: str, digits: int, label: str) -> str:
    """Each method's marginal frame time per unit of ``x`` (the slope of a least-squares
    line through its rows, in ns), after ``label``; empty when no method has two rows."""
    fits = []
    for m in methods_in(rows):
        got = [r for r in rows if r["method"] == m]
        if len(got) > 1:
            _, b = fit([r[x] for r in got], [r["frame_ms"] for r in got])
            fits.append(f"{m} {b * 1e6:.{digits}f} ns")
    return f"{label}: " + ", ".join(fits) + "." if fits else ""


def spread(values) -> str:
    """``median (min–max)`` of some numbers, two decimals; ``—`` for none."""
    vals = [v for v in values if v is not None and math.isfinite(v)]
    if not vals:
        return "—"
    return f"{statistics.median(vals):.2f} ({min(vals):.2f}–{max(vals):.2f})"


def walia_vs_lee_jen(tess: list[dict]) -> str:
    """walia-singh's frame time over lee-jen's over the tessellation sweep (median and
    range, net of the fixed frame cost, at the densest levels); empty unless both ran."""
    ws = [r for r in tess if r["method"] == "walia-singh" and "ratio_lee_jen" in r]
    if not ws:
        return ""
    raw = [r["ratio_lee_jen"] for r in ws]
    net = [r["net_ratio_lee_jen"] for r in ws if math.isfinite(r["net_ratio_lee_jen"])]
    big = [
        r["ratio_lee_jen"] for r in ws if r["triangles"] >= 0.5 * max(x["triangles"] for x in ws)
    ]
    return (
        f"walia-singh / lee-jen frame time over the sweep: median "
        f"{statistics.median(raw):.2f} (range {min(raw):.2f}–{max(raw):.2f}); after "
        f"subtracting the fixed frame cost: median "
        f"{statistics.median(net) if net else float('nan'):.2f}; at the densest "
        f"levels {statistics.median(big):.2f}. The paper's operation count predicts "
        "about 0.6 of Lee–Jen's per-pixel work."
    )


def crossover(rows: list[dict]) -> str:
    """Where walia-singh's frame time crosses phong's and lee-jen's as lights are added
    (empty unless walia-singh and one of them were measured)."""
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
