"""The run's summaries: goldens written (terminal) and image failures (terminal + HTML).

The HTML page is self-contained (the PNGs are embedded as data URIs), so it is one file to
keep as a CI artefact; each failure is a row with its test id, the message, and actual,
expected and diff side by side.
"""

from __future__ import annotations

import html
import os
from pathlib import Path

from glshade.testing.state import FAILURE_DIR, GOLDEN_OUTCOMES, Record

SUMMARY_NAME = "summary.html"
#: the mark in every summary page glshade writes: a run removes a stale summary only if
#: it carries it, never a file of the same name that glshade did not write
GENERATOR = '<meta name="generator" content="glshade.testing">'


def is_summary(path: Path) -> bool:
    """Whether ``path`` is a summary page glshade wrote (it carries :data:`GENERATOR`)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return False
    return GENERATOR.encode() in head


def summary_path(config) -> Path:
    """Where the HTML summary goes: ``--glshade-summary``, else
    ``<rootdir>/glshade-failures/summary.html``."""
    given = config.getoption("glshade_summary", None)
    if given:
        return Path(given).resolve()
    return Path(config.rootpath) / FAILURE_DIR / SUMMARY_NAME


def write_html(path: Path, failures: list[dict]) -> Path:
    """Write the failure page; returns ``path``."""
    import glshade.testing.images as images

    rows = []
    for f in failures:
        cells = []
        for kind in images.KINDS:
            file = f["files"].get(kind)
            uri = images.png_data_uri(file) if file else None
            if uri is None:
                cells.append(f"<td class=none>no {kind} image</td>")
                continue
            cells.append(
                f'<td><img src="{uri}" alt="{kind}"><br><code>{html.escape(file)}</code></td>'
            )
        rows.append(
            '<tr><th colspan=3 id="{anchor}">{nodeid}</th></tr>'
            "<tr><td colspan=3 class=msg>{message}</td></tr><tr>{cells}</tr>".format(
                anchor=html.escape(images.slug(f["nodeid"] + "-" + f["name"])),
                nodeid=html.escape(f["nodeid"]),
                message=html.escape(f["message"]),
                cells="".join(cells),
            )
        )
    n = len(failures)
    tests = len({f["nodeid"] for f in failures})
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
{GENERATOR}
<title>glshade: {n} image failure(s)</title>
<style>
body {{ font-family: sans-serif; margin: 1em; }}
table {{ border-collapse: collapse; }}
th {{ text-align: left; padding-top: 1.2em; font-family: monospace; font-size: 1.05em; }}
td {{ vertical-align: top; padding: 4px 12px 4px 0; }}
td.msg {{ font-family: monospace; white-space: pre-wrap; color: #a00; }}
td.none {{ color: #888; }}
img {{ image-rendering: pixelated; min-width: 128px; max-width: 512px;
       border: 1px solid #ccc; background: repeating-conic-gradient(#ddd 0 25%, #fff 0 50%)
       50% / 16px 16px; }}
code {{ font-size: 0.8em; color: #555; }}
</style></head><body>
<h1>glshade: {n} image failure(s) in {tests} test(s)</h1>
<p>Columns: actual, expected, diff (heat map; the colour bar's white line is the
tolerance).</p>
<table>
{os.linesep.join(rows)}
</table></body></html>
"""
    from glshade.files import atomic_write

    return atomic_write(path, lambda fh: fh.write(page.encode("utf-8")))


def terminal_lines(rec: Record, update: str | None, html_path: Path | None) -> list[str]:
    """The lines of the plugin's terminal summary section (empty: no section)."""
    lines: list[str] = []
    if update:
        counts = ", ".join(f"{len(rec.goldens[k])} {k}" for k in GOLDEN_OUTCOMES)
        lines.append(f"glshade: goldens ({update}): {counts}")
        for outcome in ("new", "changed"):
            lines.extend(f"  {outcome:8s}{p}" for p in sorted(rec.goldens[outcome]))
    if rec.unused:
        if rec.removed:
            lines.append(f"glshade: removed {len(rec.unused)} golden(s) no test used:")
        else:
            lines.append(
                f"glshade: {len(rec.unused)} golden(s) no test used "
                "(`pytest --glshade-update` removes them):"
            )
        lines.extend(f"  unused  {p}" for p in rec.unused)
    for path, ids in rec.duplicates().items():
        lines.append(f"glshade: ERROR golden image {path} is used by {len(ids)} tests:")
        lines.extend(f"  {i}" for i in ids)
    if rec.failures:
        tests = len({f["nodeid"] for f in rec.failures})
        lines.append(
            f"glshade: {len(rec.failures)} image failure(s) in {tests} test(s); "
            f"side by side in {html_path}"
        )
    return lines
