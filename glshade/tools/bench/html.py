"""``report.html``: the bench's one self-contained page — the machine, the GL renderer and
the command line, every section's words and table, and the plots embedded as PNG data
URIs, so the file can be mailed or attached on its own."""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from glshade.tools.bench.tables import Column, intro, sections

_STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 75em; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 13px; }
th, td { border: 1px solid #ddd; padding: 2px 7px; }
th { background: #f4f4f4; } td.r, th.r { text-align: right; font-variant-numeric: tabular-nums; }
code { background: #f4f4f4; padding: 0 3px; }
dl { display: grid; grid-template-columns: max-content auto; gap: 2px 1em; }
dt { color: #666; } dd { margin: 0; } img { max-width: 100%; display: block; margin: 0.8em 0; }
"""


def _inline(text: str) -> str:
    """Markdown's ``code`` and **bold** of a paragraph as HTML, the rest escaped."""
    out = html.escape(text, quote=False)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    return re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", out)


def _table(rows: list[dict], columns: tuple[Column, ...]) -> str:
    cls = [' class="r"' if c[1].endswith(":") else "" for c in columns]
    head = "".join(f"<th{k}>{html.escape(c[0])}</th>" for c, k in zip(columns, cls, strict=True))
    body = []
    for r in rows:
        cells = "".join(
            f"<td{k}>{html.escape(c[2](r))}</td>" for c, k in zip(columns, cls, strict=True)
        )
        body.append(f"<tr>{cells}</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _image(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def _about(meta: dict) -> str:
    """The run's facts: command, machine, GL renderer, versions, sizes."""
    limits = meta.get("renderer_limits") or {}
    gl = ", ".join(
        f"{k} {limits[k]}" for k in ("renderer", "vendor", "version", "glsl") if k in limits
    )
    cores, numpy = meta.get("cpu_count", "?"), meta.get("numpy", "?")
    facts = [
        ("command", f"<code>{html.escape(meta.get('command') or 'glshade bench')}</code>"),
        ("machine", html.escape(meta.get("machine", "?"))),
        ("GL", html.escape(gl or meta.get("renderer", "?"))),
        ("backend", html.escape(str(meta.get("backend", "?")))),
        ("platform", html.escape(f"{meta.get('platform', '?')}, {cores} cores")),
        ("versions", html.escape(f"python {meta.get('python', '?')}, numpy {numpy}")),
        ("methods", html.escape(", ".join(meta.get("methods", [])))),
        ("sweeps", html.escape(", ".join(meta.get("sweeps", [])))),
    ]
    if meta.get("started"):
        facts.append(("started", html.escape(meta["started"])))
    if meta.get("wall_seconds") is not None:
        facts.append(("wall time", f"{meta['wall_seconds']:.0f} s"))
    return "<dl>" + "".join(f"<dt>{k}</dt><dd>{v}</dd>" for k, v in facts) + "</dl>"


def report_html(results: dict, folder: Path) -> str:
    """The page for ``results``; plots are read from ``folder`` (those that exist)."""
    heat = tuple(sorted(f"errors/{p.name}" for p in (folder / "errors").glob("*.png")))
    parts = ["<!doctype html>", '<html lang="en"><head><meta charset="utf-8">']
    parts += ["<title>glshade bench</title>", f"<style>{_STYLE}</style></head><body>"]
    parts += ["<h1>glshade bench</h1>", _about(results["meta"])]
    parts += [f"<p>{_inline(p)}</p>" for p in intro(results)]
    for s in sections(results, heat):
        parts.append(f"<h2>{html.escape(s.title)}</h2>")
        parts += [f"<p>{_inline(p)}</p>" for p in s.before]
        if s.rows:
            parts.append(_table(s.rows, s.columns))
        parts += [f"<p>{_inline(p)}</p>" for p in s.after]
        parts += [_image(folder / p, p) for p in s.plots if (folder / p).is_file()]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_html(results: dict, folder: Path) -> Path:
    """Write ``report.html`` into ``folder`` (after the plots and heat maps)."""
    path = folder / "report.html"
    path.write_text(report_html(results, folder), encoding="utf-8")
    return path
