"""``glshade batch``'s options and command."""

from __future__ import annotations

import argparse
import os

from glshade.scene.model import CONTROLS, CULL_MODES
from glshade.tools.args import parse_size
from glshade.tools.batch.distributed import check_address
from glshade.tools.batch.executors import START_METHODS
from glshade.tools.batch.planning import FORMATS, LIGHT_FRAMES, expand_inputs, plan
from glshade.tools.batch.runner import run_jobs
from glshade.tools.camera_options import add_intrinsics_argument
from glshade.tools.console import say
from glshade.tools.output_options import add_output_arguments, add_png_compression_argument
from glshade.tools.shadow_options import add_shadow_arguments


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """The ``glshade batch`` options."""
    parser.add_argument(
        "inputs",
        nargs="+",
        metavar="INPUT",
        help="mesh files, scene .toml files, directories, globs ('meshes/*.obj', quoted) "
        "or builtin:NAME[:key=value,...] (e.g. builtin:sphere:segments=17,rings=5)",
    )
    parser.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory")
    sweep = parser.add_argument_group("sweep (every combination is one output)")
    sweep.add_argument(
        "--methods",
        metavar="A,B",
        help="comma-separated shading methods, or 'all' (default: the input's own)",
    )
    sweep.add_argument(
        "--lights",
        nargs="+",
        metavar="SET",
        help="light sets, each LIGHT[+LIGHT...] with LIGHT = directional:X,Y,Z[:I], "
        "point:X,Y,Z[:I] or spot:X,Y,Z:DX,DY,DZ:INNER,OUTER[:I]; give them after the inputs "
        "(default: the input's lights)",
    )
    sweep.add_argument("--turntable", type=int, metavar="N", help="N views orbiting the target")
    sweep.add_argument(
        "--views",
        type=int,
        metavar="N",
        help="N views spread evenly over the sphere around the target (Fibonacci lattice)",
    )
    sweep.add_argument(
        "--elevation-band",
        type=_band,
        default=(-90.0, 90.0),
        metavar="LO,HI",
        help="with --views: only elevations from LO to HI degrees (default -90,90; "
        "write a negative LO as --elevation-band=-10,60)",
    )
    sweep.add_argument(
        "--poses",
        metavar="FILE",
        help="the views of a transforms.json (instant-ngp / nerfstudio), e.g. one an "
        "earlier batch wrote: re-render a dataset with another method",
    )
    sweep.add_argument(
        "--elevation",
        type=float,
        metavar="DEG",
        help="camera elevation for the turntable (degrees)",
    )
    sweep.add_argument(
        "--light-frame",
        choices=LIGHT_FRAMES,
        default="world",
        help="the lights of --views and --turntable stay fixed in the world (default: one "
        "lighting for every view, as NeRF-style training expects) or orbit with the camera",
    )
    render = parser.add_argument_group("render settings (default: the input's own)")
    render.add_argument("--size", type=parse_size, metavar="WxH")
    add_intrinsics_argument(render)
    render.add_argument("--samples", type=int, metavar="N", help="MSAA samples, 0 = off")
    render.add_argument(
        "--controls",
        choices=CONTROLS,
        help="walia-singh's control values in numpy (cpu) or the vertex stage (gpu: a new "
        "view or light set is uniforms only); auto (a mesh file's default): gpu for a big "
        "mesh, many lights or an image of at most 256x256",
    )
    render.add_argument(
        "--cull",
        choices=CULL_MODES,
        help="face culling: none, back, or auto (a mesh file's default): back faces only "
        "where that cannot change a pixel (a closed, outward-wound, opaque mesh wholly "
        "beyond the near plane)",
    )
    render.add_argument(
        "--format",
        choices=FORMATS,
        default="png",
        help="png (8-bit colour; 16-bit depth and ids), npy, or npz (all outputs in one file)",
    )
    render.add_argument("--encoding", choices=("srgb", "linear"), default="srgb")
    add_shadow_arguments(render)
    add_png_compression_argument(render)
    add_output_arguments(parser, png_compression=False, auto_scale=True)
    run = parser.add_argument_group("execution")
    run.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes (default: from the job's size: this process alone unless "
        "each worker of a pool would have 500 jobs, at most all cores); with --dask the "
        "LocalCluster size",
    )
    run.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler, e.g. tcp://10.0.0.5:8786")
    run.add_argument(
        "--dask", action="store_true", help="use an in-process Dask LocalCluster of --workers"
    )
    run.add_argument("--backend", choices=("auto", "egl", "osmesa"), default="auto")
    gpus = run.add_mutually_exclusive_group()
    gpus.add_argument(
        "--device", type=int, metavar="N", help="render on EGL device N (`glshade info` lists them)"
    )
    gpus.add_argument(
        "--devices",
        type=_devices,
        metavar="A,B",
        help="spread the worker processes over these EGL devices (GPUs of this node)",
    )
    run.add_argument(
        "--resume",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="skip outputs that exist (default); --no-resume renders all, fresh manifest",
    )
    run.add_argument("--manifest", metavar="PATH", help="default: DIR/manifest.jsonl")
    run.add_argument("--recursive", action="store_true", help="search directories recursively")
    run.add_argument("--start-method", choices=START_METHODS, default="spawn")
    run.add_argument(
        "--chunk-size",
        type=int,
        metavar="N",
        help="jobs per task (>= 1; default up to 16, shrinking toward the end of the run)",
    )
    run.add_argument("--dry-run", action="store_true", help="list the outputs, render nothing")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def _devices(text: str) -> tuple[int, ...]:
    try:
        out = tuple(int(x) for x in text.split(","))
    except ValueError:
        out = ()
    if not out or min(out) < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be EGL device indices, e.g. 0,1")
    return out


def _band(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} must be two elevations LO,HI in degrees, e.g. 0,60"
        ) from None
    return lo, hi


def _methods(text: str | None) -> list[str] | None:
    from glshade.scene.model import METHODS

    if text is None:
        return None
    if text.strip() == "all":
        return list(METHODS)
    return [m.strip() for m in text.split(",") if m.strip()]


def run(args: argparse.Namespace) -> int:
    """``glshade batch``: 0 when every job rendered, 1 when some failed (see the manifest)."""
    if args.scheduler is not None:
        check_address(args.scheduler)  # before planning: a typo costs no work
    jobs = plan(
        expand_inputs(args.inputs, recursive=args.recursive),
        args.out,
        methods=_methods(args.methods),
        light_sets=args.lights,
        turntable=args.turntable,
        views=args.views,
        band=args.elevation_band,
        poses=args.poses,
        elevation=args.elevation,
        light_frame=args.light_frame,
        size=args.size,
        samples=args.samples,
        controls=args.controls,
        cull=args.cull,
        fmt=args.format,
        encoding=args.encoding,
        compression=args.png_compression,
        outputs=args.outputs,
        normal_space=args.normal_space,
        depth_scale=args.depth_scale,
        intrinsics=args.intrinsics,
        shadows=args.shadows,
        shadow_map_size=args.shadow_map_size,
        ground=args.ground,
    )
    if args.dry_run:
        for j in jobs:  # one line per file: state, input, file (or why it is invalid)
            if j.source.kind == "invalid":
                print(f"invalid\t{j.source.spec}\t{j.source.error}")
                continue
            for path in dict.fromkeys(str(p) for p, _ in j.files.values()):
                state = "exists" if os.path.exists(path) else "todo"
                print(f"{state}\t{j.source.spec}\t{path}")
        return 0
    s = run_jobs(
        jobs,
        workers=args.workers,
        scheduler=args.scheduler,
        dask=args.dask,
        backend=args.backend,
        resume=args.resume,
        manifest=args.manifest,
        progress=not args.quiet,
        start_method=args.start_method,
        chunk_size=args.chunk_size,
        devices=args.devices or ((args.device,) if args.device is not None else None),
    )
    say(
        f"batch: {s.ok} rendered, {s.skipped} skipped (done before), {s.failed} failed "
        f"in {s.seconds:.1f} s ({s.rendered_per_second:.1f} frames/s; {s.workers or '-'}); "
        f"manifest {s.manifest}" + (f"; poses {s.poses}" if s.poses else "")
    )
    return 1 if s.failed else 0
