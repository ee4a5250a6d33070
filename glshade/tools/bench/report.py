"""Reporting: a bench's output files — bench.json, bench.csv, summary.md, the plots, the
heat maps and report.html — written atomically: into a staging folder first, then renamed
into place together, so that an interrupted bench leaves the previous set or the new one,
never a partial or truncated one.

The analysis is in :mod:`.analysis`, the tables and their words in :mod:`.tables`, the
plots in :mod:`.plots` and the HTML page in :mod:`.html`.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import shutil
import signal
import tempfile
import threading
from pathlib import Path

import numpy as np

from glshade.errors import GlshadeError
from glshade.tools.bench.analysis import add_analysis, crossover, headline
from glshade.tools.bench.config import MESH_SWEEPS, OPT_IN_SWEEPS, SWEEPS
from glshade.tools.bench.html import write_html
from glshade.tools.bench.plots import write_heatmaps, write_plots
from glshade.tools.bench.tables import summary_markdown

__all__ = [
    "add_analysis",
    "crossover",
    "headline",
    "summary_markdown",
    "write_all",
    "write_heatmaps",
    "write_outputs",
    "write_plots",
]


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
            write_html(results, stage)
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
    are (:func:`write_all` stages them, adds the heat maps and report.html, and renames
    them into place)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(_clean(results), indent=1) + "\n")
    rows = []
    for sweep in (*SWEEPS, *MESH_SWEEPS, *OPT_IN_SWEEPS, "headline"):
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
