"""The floor sweep (``--only floor``): every method's frame as the floor it stands on plus
its shading.

Each method's scene is drawn three ways through the same vertex arrays, interleaved
(:meth:`glshade.Renderer.draw` with ``floor``): the method itself; ``fragment``, the same
geometry with a pass-through fragment stage (one constant colour: the raster, the
vertex stage that the compiler keeps for the position, and one colour write per pixel);
``raster``, the same with colour writes off (depth only). The shading is the frame less
the fragment floor. The paper's speed claim is then reported two ways: the frame ratio of
walia-singh to ``--against`` (default lee-jen), and the ratio of their shading costs
above Gouraud's, (walia-singh - gouraud) / (lee-jen - gouraud), both above the floor.
"""

from __future__ import annotations

import statistics
import time

from glshade.tools.bench.config import _lights, _mesh, scene_for

#: the three draws of a method, in the order each round times them
KINDS = (None, "fragment", "raster")


def sweep_floor(bench) -> list[dict]:
    """One row per method on the mid-size sphere at the bench's size, one light: frame,
    fragment floor, raster, shading (ms, medians of the rounds), the covered pixels and
    the shading per covered pixel (ns), and the two ratios of the paper's claim where
    walia-singh, gouraud and the ``--against`` method were measured."""
    c, r = bench.cfg, bench.r
    # differences of small frames: at least 5 rounds of 3 frames, even in --quick
    rounds, frames = max(c.rounds, 5), max(c.frames, 3)
    mesh = _mesh("sphere", c.mid_sphere)
    methods = list(bench.methods)
    prepared = []
    try:
        for m in methods:
            scene = scene_for(mesh, m, c.size, bench.cams["sphere"], _lights(1))
            prepared.append(r.prepare(scene))
        samples: dict[tuple[int, str | None], list[float]] = {}
        for p in prepared:  # warm-up: every program compiled, every vertex array made
            for kind in KINDS:
                r.draw(p, frames=1, finish=True, floor=kind)
        for k in range(rounds):
            order = list(enumerate(prepared)) if k % 2 == 0 else list(enumerate(prepared))[::-1]
            for i, p in order:
                for kind in KINDS if k % 2 == 0 else KINDS[::-1]:
                    t = time.perf_counter()
                    r.draw(p, frames=frames, finish=True, floor=kind)
                    ms = (time.perf_counter() - t) / frames * 1e3
                    samples.setdefault((i, kind), []).append(ms)
        r.draw(prepared[0], frames=1, finish=True)
        covered = int(r.read(prepared[0]).mask.sum())
        rows = []
        for i, (m, p) in enumerate(zip(methods, prepared, strict=True)):
            frame, fragment, raster = (statistics.median(samples[(i, kind)]) for kind in KINDS)
            shading = frame - fragment
            rows.append(
                {
                    "method": m,
                    "triangles": p.triangles,
                    "size": c.size,
                    "covered_pixels": covered,
                    "frame_ms": frame,
                    "frame_ms_min": min(samples[(i, None)]),
                    "frame_ms_max": max(samples[(i, None)]),
                    "fragment_floor_ms": fragment,
                    "fragment_floor_ms_min": min(samples[(i, "fragment")]),
                    "raster_ms": raster,
                    "shading_ms": shading,
                    "shading_ns_per_pixel": shading / max(covered, 1) * 1e6,
                    "samples": rounds,
                }
            )
        bench.step("floor")
    finally:
        for p in prepared:
            p.release()
    return claim(rows, bench.against)


def claim(rows: list[dict], against: str = "lee-jen") -> list[dict]:
    """``rows`` with the paper's speed claim on each: ``frame_ratio`` (the frame over
    ``against``'s) and ``shading_over_gouraud`` ((this - gouraud) / (against - gouraud)
    of the shading above the floor; None without gouraud or where ``against`` shades
    no slower than gouraud)."""
    by = {row["method"]: row for row in rows}
    ref, gouraud = by.get(against), by.get("gouraud")
    for row in rows:
        row["against"] = against
        row["frame_ratio"] = row["frame_ms"] / ref["frame_ms"] if ref else None
        extra = None
        if ref and gouraud:
            base = ref["shading_ms"] - gouraud["shading_ms"]
            if base > 0:
                extra = (row["shading_ms"] - gouraud["shading_ms"]) / base
        row["shading_over_gouraud"] = extra
    return rows


def _ms(x) -> str:
    return "—" if x is None else f"{x:.2f}"


#: the floor table's columns (header, alignment, cell)
COLUMNS = (
    ("method", "---", lambda r: r["method"]),
    (
        "frame ms",
        "---:",
        lambda r: f"{r['frame_ms']:.2f} ({r['frame_ms_min']:.2f}–{r['frame_ms_max']:.2f})",
    ),
    ("fragment floor ms", "---:", lambda r: _ms(r["fragment_floor_ms"])),
    ("raster ms", "---:", lambda r: _ms(r["raster_ms"])),
    ("shading ms", "---:", lambda r: _ms(r["shading_ms"])),
    ("shading ns / pixel", "---:", lambda r: f"{r['shading_ns_per_pixel']:.1f}"),
    ("frame / against", "---:", lambda r: _ms(r["frame_ratio"])),
    ("shading above gouraud / against's", "---:", lambda r: _ms(r["shading_over_gouraud"])),
)


def words(rows: list[dict]) -> tuple[str, list[str]]:
    """The floor section's title and the paragraph after its table."""
    r0 = rows[0]
    title = (
        f"The floor: frame = floor + shading ({r0['triangles']:,} triangles, "
        f"{r0['size']}², {r0['covered_pixels']:,} covered pixels)"
    )
    after = [
        "Fragment floor: the same geometry through the same vertex arrays with a "
        "pass-through fragment stage (one constant colour); raster: the same with colour "
        "writes off. Shading = frame − fragment floor (the medians). The paper's claim two "
        f"ways, against {r0['against']}: the whole frame's ratio, and the shading cost "
        f"above Gouraud's as a share of {r0['against']}'s."
    ]
    by = {r["method"]: r for r in rows}
    ws = by.get("walia-singh")
    if ws and ws["frame_ratio"] is not None:
        extra = ws["shading_over_gouraud"]
        share = "—" if extra is None else f"{extra:.2f}"
        after.append(
            f"walia-singh: frame {ws['frame_ratio']:.2f} × {r0['against']}'s; shading above "
            f"gouraud {share} × {r0['against']}'s (the paper estimates about 0.6)."
        )
    return title, after
