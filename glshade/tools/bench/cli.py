"""``glshade bench``: the command line (flags, sweeps, methods, the run)."""

from __future__ import annotations

import argparse
import shlex
import time
from dataclasses import replace
from pathlib import Path

from glshade.errors import GlshadeError
from glshade.files import writable_folder
from glshade.methods import registry
from glshade.tools.bench.config import OPT_IN_SWEEPS
from glshade.tools.bench.measure import (
    FULL,
    MESH_SWEEPS,
    QUICK,
    SWEEPS,
    Bench,
    Config,
)


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """Add the ``glshade bench`` flags to ``parser``."""
    parser.description = (
        "Measure error and time of every shading method side by side on the same "
        "scenes; write report.html (tables and plots in one file), JSON, CSV, a Markdown "
        "summary and the plots."
    )
    parser.add_argument("-o", "--output", default="bench-out", help="output directory")
    parser.add_argument(
        "--quick", action="store_true", help="small sweeps for CI / smoke runs (< 1 min)"
    )
    parser.add_argument("--backend", default="auto", choices=("auto", "egl", "osmesa"))
    parser.add_argument(
        "--size", type=int, default=None, help="square render size for timing (default 1024)"
    )
    parser.add_argument(
        "--rounds", type=int, default=None, help="timed rounds per measurement (median)"
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the matplotlib plots")
    parser.add_argument(
        "--only",
        default=None,
        metavar="SWEEP[,SWEEP]",
        help=f"run only these sweeps: {', '.join(SWEEPS + MESH_SWEEPS + OPT_IN_SWEEPS)}",
    )
    parser.add_argument(
        "--methods",
        default=None,
        metavar="A,B,...",
        help="methods to measure, built-in or registered (default: every registered one)",
    )
    parser.add_argument(
        "--mesh",
        default=None,
        metavar="FILE",
        help="your own mesh (any format trimesh reads): frame time, setup, relight and "
        "errors against --against per method (sweeps: mesh, mesh-setup)",
    )
    parser.add_argument(
        "--against",
        default=None,
        metavar="METHOD",
        help="the method errors are measured against on --mesh (default lee-jen: a mesh "
        "file has no exact surface)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def bench_config(args: argparse.Namespace) -> Config:
    """The sizes of the run: ``--quick`` or full, with ``--size`` and ``--rounds``."""
    cfg = QUICK if getattr(args, "quick", False) else FULL
    if getattr(args, "size", None) is not None:
        if args.size < 16:
            raise GlshadeError(f"--size {args.size} must be at least 16 pixels")
        cfg = replace(cfg, size=int(args.size))
    if getattr(args, "rounds", None) is not None:
        if args.rounds < 1:
            raise GlshadeError(f"--rounds {args.rounds} must be at least 1")
        cfg = replace(cfg, rounds=int(args.rounds))
    return cfg


def parse_sweeps(only: str | None, mesh: bool = False) -> tuple[str, ...]:
    """The sweeps ``--only`` names (default: every built-in sweep, or with ``--mesh`` the
    mesh sweeps)."""
    allowed = (SWEEPS + MESH_SWEEPS if mesh else SWEEPS) + OPT_IN_SWEEPS
    if not only:
        return MESH_SWEEPS if mesh else SWEEPS
    names = tuple(s.strip() for s in only.split(",") if s.strip())
    bad = [s for s in names if s not in allowed]
    if bad or not names:
        hint = "" if mesh else " (mesh and mesh-setup need --mesh FILE)"
        raise GlshadeError(
            f"--only {only!r}: unknown sweep(s) {bad}; choose from: {', '.join(allowed)}{hint}"
        )
    return names


def parse_methods(text: str | None) -> tuple[str, ...] | None:
    """The methods ``--methods a,b`` names, checked against the registry (None when not
    given: every registered one, :func:`~glshade.tools.bench.measure.default_methods`)."""
    if text is None:
        return None
    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise GlshadeError(f"--methods {text!r} names no method")
    return tuple(registry.check_name(m, "--methods") for m in dict.fromkeys(names))


def command_line(args: argparse.Namespace) -> str:
    """The ``glshade bench`` command that gives this run (the flags that differ from the
    defaults, in the parser's order), for the report."""
    parts = ["glshade", "bench"]
    if getattr(args, "quick", False):
        parts.append("--quick")
    for flag, key, default in (
        ("--only", "only", None),
        ("--methods", "methods", None),
        ("--mesh", "mesh", None),
        ("--against", "against", None),
        ("--size", "size", None),
        ("--rounds", "rounds", None),
        ("--backend", "backend", "auto"),
    ):
        value = getattr(args, key, default)
        if value != default:
            parts += [flag, str(value)]
    for flag, key in (("--no-plots", "no_plots"), ("--no-progress", "no_progress")):
        if getattr(args, key, False):
            parts.append(flag)
    parts += ["-o", str(getattr(args, "output", "bench-out"))]
    return shlex.join(parts)


def run(args: argparse.Namespace) -> int:
    """Run the bench with parsed arguments; returns the exit status (0)."""
    from glshade.gpu.renderer import Renderer
    from glshade.tools.bench.report import add_analysis, write_all

    cfg = bench_config(args)
    mesh_file = getattr(args, "mesh", None)
    sweeps = parse_sweeps(getattr(args, "only", None), mesh=bool(mesh_file))
    methods = parse_methods(getattr(args, "methods", None))
    against = getattr(args, "against", None)
    if against is not None and not mesh_file:
        raise GlshadeError("--against applies to --mesh FILE (the builtins use reference)")
    user_mesh = None
    if mesh_file:
        from glshade.meshes import load_mesh

        user_mesh = load_mesh(mesh_file)
        against = registry.check_name(against or "lee-jen", "--against")
    out = Path(getattr(args, "output", "bench-out"))
    writable_folder(out, "-o")  # a file, or a folder that cannot be written: before measuring
    t0 = time.perf_counter()
    with Renderer(getattr(args, "backend", "auto")) as r:
        bench = Bench(
            r,
            cfg,
            out,
            progress=not getattr(args, "no_progress", False),
            methods=methods,
            mesh=user_mesh,
            against=against,
        )
        results = bench.run(sweeps)
    results["meta"]["wall_seconds"] = time.perf_counter() - t0
    results["meta"]["command"] = command_line(args)
    add_analysis(results)
    write_all(results, bench.heatmaps, out, plots=not getattr(args, "no_plots", False))
    print(f"glshade bench: wrote {out}/report.html, bench.json, bench.csv, summary.md")
    return 0
