"""The bench's tables and their words: one list of :class:`Section` for a run, written out
as Markdown (``summary.md``) here and as HTML (``report.html``, :mod:`.html`).

A section and a column appear only for what the run measured: no ``/ lee-jen`` column
without lee-jen, no walia-singh sentence without walia-singh, the errors labelled with the
method they were taken against. Frame times are medians with the range of their rounds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from glshade.tools.bench.analysis import crossover, fit_sentence, walia_vs_lee_jen
from glshade.tools.bench.floor import COLUMNS as FLOOR_COLUMNS
from glshade.tools.bench.floor import words as floor_words

Column = tuple[str, str, Callable[[dict], str]]
"""A table column: header, alignment (``---`` left or ``---:`` right) and the cell of a
row."""

_L, _R = "---", "---:"  # left- and right-aligned


@dataclass
class Section:
    """One part of the report: a title, words before and after, a table, plots.

    Attributes
    ----------
    title : str
    rows : list of dict
        The table's rows (none: no table).
    columns : tuple of Column
    before, after : list of str
        Paragraphs (Markdown: ``code``, ``**bold**``).
    plots : list of str
        File names of the plots that belong here (``bench-*.png``, ``errors/*.png``).
    """

    title: str
    rows: list[dict] = field(default_factory=list)
    columns: tuple[Column, ...] = ()
    before: list[str] = field(default_factory=list)
    after: list[str] = field(default_factory=list)
    plots: list[str] = field(default_factory=list)


def _ms(x) -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.2f}"


def _us(x) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x * 1e6:.0f}"


def _e(x) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x * 255:.2f}"


def _ratio(key: str) -> Callable[[dict], str]:
    return lambda r: f"{r[key]:.2f}" if key in r and math.isfinite(r[key]) else "—"


def _field(key: str, spec: str = "") -> Callable[[dict], str]:
    return lambda r: format(r[key], spec)


def _frame(r: dict) -> str:
    """Median frame time and the range of its rounds: ``12.34 (11.90–13.02)``."""
    if r.get("frame_ms") is None:
        return "—"
    lo, hi = r.get("frame_ms_min"), r.get("frame_ms_max")
    if lo is None or hi is None:
        return _ms(r["frame_ms"])
    return f"{r['frame_ms']:.2f} ({lo:.2f}–{hi:.2f})"


def _relight(key: str) -> Callable[[dict], str]:
    """A relight throughput cell (M tri/s), or why there is none."""
    return lambda r: (
        f"{r[key] / 1e6:.2f}" if r.get("relight_applies", True) else "— (uniforms only)"
    )


def _setup_rate(r: dict) -> str:
    """Numpy setup throughput (median) and its range over the repeats."""
    m, med = r["triangles"], r["setup_tri_per_s"] / 1e6
    lo, hi = r.get("numpy_setup_s_max"), r.get("numpy_setup_s_min")
    if not lo or not hi:
        return f"{med:.2f}"
    return f"{med:.2f} ({m / lo / 1e6:.2f}–{m / hi / 1e6:.2f})"


_METHOD: Column = ("method", _L, _field("method"))
_SHADOWS: tuple[Column, ...] = (
    ("light", _L, _field("light")),
    ("map", _R, lambda r: f"{r['map_size']}²"),
    ("off ms", _R, lambda r: _ms(r["frame_ms_off"])),
    ("on ms", _R, lambda r: _ms(r["frame_ms_on"])),
    ("moving ms", _R, lambda r: _ms(r["frame_ms_moving"])),
    ("max error", _R, lambda r: _e(r["err_max"])),
    ("edge", _R, lambda r: f"{100 * r['edge_share']:.2f} %"),
)
_FRAME_MS: Column = ("frame ms (range)", _R, _frame)
_PHONG: Column = ("/ phong", _R, _ratio("ratio_phong"))
_LEE_JEN: Column = ("/ lee-jen", _R, _ratio("ratio_lee_jen"))
_RMSE: Column = ("RMSE", _R, lambda r: _e(r["err_rmse"]))
_MAX: Column = ("max", _R, lambda r: _e(r["err_max"]))
_OVER_STEP: Column = ("> 1/255", _R, _field("err_over_step", ".1%"))
_SETUP_US: Column = ("setup µs", _R, lambda r: f"{r['setup_s'] * 1e6:.0f}")
_RELIGHT_US: Column = ("relight µs", _R, lambda r: _us(r.get("relight_s")))

#: columns shown only when some row has the key (a ratio to a method that was measured)
_NEEDS = {_PHONG[0]: "ratio_phong", _LEE_JEN[0]: "ratio_lee_jen", _RELIGHT_US[0]: "relight_s"}


def _present(rows: list[dict], columns: tuple[Column, ...]) -> tuple[Column, ...]:
    """``columns`` without those whose key no row has (see :data:`_NEEDS`)."""
    return tuple(c for c in columns if c[0] not in _NEEDS or any(_NEEDS[c[0]] in r for r in rows))


def _headline_columns(against: str) -> tuple[Column, ...]:
    return (
        ("surface", _L, _field("surface")),
        (f"target RMSE vs {against}", _L, lambda r: f"{r['target_steps']}/255"),
        _METHOD,
        (
            "triangles",
            _R,
            lambda r: "not reached" if r["triangles"] is None else f"{r['triangles']}",
        ),
        _FRAME_MS,
    )


def _error_columns(against: str) -> tuple[Column, Column]:
    return (f"RMSE vs {against}",) + _RMSE[1:], (f"max vs {against}",) + _MAX[1:]


def _tessellation_columns(against: str) -> tuple[Column, ...]:
    rmse, mx = _error_columns(against)
    return (
        ("surface", _L, _field("surface")),
        ("triangles", _R, _field("triangles")),
        _METHOD,
        _FRAME_MS,
        _PHONG,
        _LEE_JEN,
        rmse,
        mx,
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
    _LEE_JEN,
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
    ("setup M tri/s (range)", _R, _setup_rate),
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
    (_FRAME_MS[0], _R, _frame),
    (
        "frame gpu/cpu",
        _R,
        lambda r: f"{r['frame_ratio_cpu']:.2f}" if "frame_ratio_cpu" in r else "",
    ),
)


def _mesh_columns(against: str) -> tuple[Column, ...]:
    """The columns of the --mesh table (errors against the method ``against``)."""
    rmse, mx = _error_columns(against)
    return (_METHOD, _FRAME_MS, _PHONG, _LEE_JEN, rmse, mx, _OVER_STEP, _SETUP_US, _RELIGHT_US)


def _words(*parts: str) -> list[str]:
    return [p for p in parts if p]


def intro(results: dict) -> list[str]:
    """The paragraphs above every table: what ran, how it was timed, the error's basis."""
    meta = results["meta"]
    c = meta["config"]
    builtins = any(results.get(s) for s in ("tessellation", "lights", "options", "resolution"))
    basis = []
    if builtins:
        basis.append(
            "On the builtin surfaces errors are against `reference` (the exact surface "
            "normal on the same triangles)"
        )
    if results.get("mesh"):
        basis.append(f"on your mesh against `{results['mesh'][0]['against']}`")
    errors = ("; ".join(basis) + ", in 8-bit steps (x 255, linear intensity).") if basis else ""
    skipped = meta.get("skipped") or {}
    return _words(
        f"Machine: **{meta['machine']}** ({meta['platform']}, numpy {meta['numpy']}).",
        f"Render size {c['size']}², samples 0; frame times are the median of "
        f"{c['rounds']} rounds x {c['frames']} frames, with the fastest and slowest round "
        "in brackets, the methods interleaved. Fixed cost per frame (clear, nothing "
        f"drawn): {meta.get('baseline_frame_ms', float('nan')):.2f} ms.",
        errors,
        "Not measured: " + "; ".join(f"{what} ({why})" for what, why in skipped.items()) + "."
        if skipped
        else "",
    )


def sections(results: dict, heatmaps: tuple[str, ...] = ()) -> list[Section]:
    """The report's sections for the sweeps ``results`` holds, in reading order
    (``heatmaps``: the error heat-map files written, ``errors/<key>.png``)."""
    out: list[Section] = []
    tess = results.get("tessellation")
    if tess:
        out.append(
            Section(
                "Headline: what it takes to reach a target error",
                results.get("headline", []),
                _headline_columns("reference"),
                plots=["bench-error-time.png", "bench-error-triangles.png"],
            )
        )
        sphere = [r for r in tess if r["surface"] == "sphere"]
        heat = [p for p in heatmaps if not p.endswith("/mesh.png")]
        out.append(
            Section(
                "Tessellation sweep",
                tess,
                _present(tess, _tessellation_columns("reference")),
                after=_words(
                    walia_vs_lee_jen(tess),
                    fit_sentence(
                        sphere,
                        "triangles",
                        0,
                        "Frame time per extra triangle (sphere, linear fit)",
                    ),
                ),
                plots=heat,
            )
        )
    lt = results.get("lights")
    if lt:
        out.append(
            Section(
                "Number of lights (mid sphere)",
                lt,
                _present(lt, _LIGHTS),
                after=_words(crossover(lt)),
                plots=["bench-lights.png"],
            )
        )
    op = results.get("options")
    if op:
        out.append(Section("Options and specializations (mid sphere)", op, _OPTIONS))
    rs = results.get("resolution")
    if rs:
        label = "Frame time per extra covered pixel (linear fit)"
        out.append(
            Section(
                "Resolution (mid sphere)",
                rs,
                _RESOLUTION,
                after=_words(fit_sentence(rs, "covered_pixels", 2, label)),
                plots=["bench-resolution.png"],
            )
        )
    mesh = results.get("mesh")
    if mesh:
        against = mesh[0]["against"]
        out.append(
            Section(
                f"Your mesh: {mesh[0]['surface']} ({mesh[0]['triangles']} triangles)",
                mesh,
                _present(mesh, _mesh_columns(against)),
                before=[
                    f"Auto-framed, one directional light; errors against `{against}` (a mesh "
                    "file has no exact surface, so this is a difference between methods, "
                    "not an error)."
                ],
                plots=[p for p in heatmaps if p.endswith("/mesh.png")],
            )
        )
    for key, title in (
        ("setup", "Numpy setup throughput and memory"),
        ("mesh-setup", "Numpy setup throughput on your mesh"),
    ):
        if results.get(key):
            out.append(
                Section(
                    title,
                    results[key],
                    _SETUP,
                    after=[
                        "Setup: the median of the repeats, the slowest and fastest in brackets."
                    ],
                )
            )
    ct = results.get("controls")
    if ct:
        out.append(
            Section(
                f"Control values in numpy or in the vertex stage ({ct[0]['size']}², walia-singh)",
                ct,
                _CONTROLS,
                after=[
                    '`controls = "gpu"` uploads the six keypoint normals (and the corners, for '
                    "a perspective highlight) once; a relight or camera move is then uniforms "
                    "only, and the vertex stage forms the control values every frame (per "
                    "pixel where they outgrow the varyings). Relight and camera move: the call "
                    "itself (numpy and upload); its draw is in the frame time."
                ],
            )
        )
    fl = results.get("floor")
    if fl:
        title, after = floor_words(fl)
        out.append(Section(title, fl, FLOOR_COLUMNS, after=after))
    hl = results.get("highlights")
    if hl:
        out.append(
            Section(
                "Pixels that need highlight work (walia-singh, one light)",
                hl,
                _HIGHLIGHTS,
                after=[
                    "Highlight work = covered pixels whose triangle's highlight was not culled "
                    "(an upper bound: pixels of diffuse-culled or unlit triangles skip it "
                    "too). The paper estimates 10 %."
                ],
            )
        )
    sh = results.get("shadows")
    if sh:
        out.append(
            Section(
                f"Shadow maps ({sh[0]['size']}², {sh[0]['method']}, a torus on a ground plane)",
                sh,
                _SHADOWS,
                after=[
                    "off: no shadows; on: the map looked up (lights still: the map stays); "
                    "moving: the map drawn again each frame. Error against the ray-cast numpy "
                    "oracle at 96², away from the filtered edge (3 pixels); edge: the share of "
                    "covered pixels more than half an 8-bit step off, the filtered edge itself."
                ],
            )
        )
    return out


def table_markdown(rows: list[dict], columns: tuple[Column, ...]) -> list[str]:
    """A Markdown table: the header and alignment lines of ``columns``, then a line per row."""
    heads = ([c[0] for c in columns], [c[1] for c in columns])  # the names, the alignments
    lines = ["| " + " | ".join(cells) + " |" for cells in heads]
    return lines + ["| " + " | ".join(c[2](r) for c in columns) + " |" for r in rows]


def summary_markdown(results: dict) -> str:
    """``summary.md``: the intro and every section's words and table."""
    lines = ["# glshade bench", ""]
    for p in intro(results):
        lines += [p, ""]
    for s in sections(results):
        lines += [f"## {s.title}", ""]
        for p in s.before:
            lines += [p, ""]
        if s.rows:
            lines += table_markdown(s.rows, s.columns) + [""]
        for p in s.after:
            lines += [p, ""]
    return "\n".join(lines).rstrip("\n") + "\n"
