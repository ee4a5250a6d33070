"""``glshade bench``: what accuracy costs in time, measured side by side.

Split by job: the sizes and scenes (:mod:`.config`), timing (:mod:`.timing`), the sweeps
(:mod:`.measure`, and the throughput ones in :mod:`.throughput`), analysis
(:mod:`.analysis`), tables (:mod:`.tables`), plots (:mod:`.plots`), the HTML page
(:mod:`.html`), the outputs written atomically (:mod:`.report`) and the command line
(:mod:`.cli`). Sweeps: tessellation, number of lights, options (culling, LUT,
barycentrics, light and camera kinds, the specializations of the variant system),
resolution, setup throughput at 1M triangles, the share of pixels needing highlight work,
and, with ``--mesh FILE``, a user's own mesh. ``--methods a,b`` picks what is measured
(any registered method; default every one).

Outputs (``-o DIR``): ``report.html`` (one self-contained page: tables, embedded plots,
machine, renderer, command line), ``bench.json`` (everything), ``bench.csv`` (one row per
measurement), ``summary.md``, plots ``bench-*.png`` (matplotlib, the optional extra
``glshade[bench]``) and error heat maps in ``errors/``.

Module import is light (no matplotlib, no GL): the CLI imports it at start.
"""

from glshade.tools.bench.cli import configure_parser, parse_sweeps, run
from glshade.tools.bench.measure import FULL, QUICK, SWEEPS, Bench, Config, default_methods
from glshade.tools.bench.report import headline, summary_markdown, write_outputs

__all__ = [
    "FULL",
    "QUICK",
    "SWEEPS",
    "Bench",
    "Config",
    "configure_parser",
    "default_methods",
    "headline",
    "parse_sweeps",
    "run",
    "summary_markdown",
    "write_outputs",
]
