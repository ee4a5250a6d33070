"""The ``glshade`` command line: render, compare, demo, info, bench, batch.

Errors a user can cause (a :class:`~glshade.errors.GlshadeError`) print one line to stderr
and exit with status 2; argparse's own usage errors do the same.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from glshade import __version__
from glshade.errors import GlshadeError, SceneError
from glshade.tools.output_options import add_output_arguments, output_specs
from glshade.tools.shadow_options import add_shadow_arguments, apply_shadow_options

# ``glshade --help`` imports argparse and little else (no numpy, typing, pathlib, json):
# each command imports what it needs when it runs
TYPE_CHECKING = False
if TYPE_CHECKING:
    from collections.abc import Callable, Collection
    from pathlib import Path

    from glshade.scene.model import Scene

OUTPUT_EXTENSIONS = (".png", ".npy")


def _scene_arguments(p: argparse.ArgumentParser, methods_flag: bool = True) -> None:
    from glshade.scene.model import BARYCENTRICS, CONTROLS, CULL_MODES
    from glshade.tools.args import parse_light, parse_param, parse_size
    from glshade.tools.camera_options import add_camera_arguments
    from glshade.tools.mesh_options import MeshAction, add_placement_arguments

    p.add_argument(
        "scene", nargs="?", help="scene file (TOML, see the README); or use --mesh / --builtin"
    )
    src = p.add_mutually_exclusive_group()
    src.add_argument(
        "--mesh",
        action=MeshAction,
        metavar="FILE",
        help="a mesh file trimesh reads (obj, ply, stl, off, glb, gltf); repeatable, each "
        "optionally followed by --translate/--rotate/--scale; auto-framed",
    )
    src.add_argument(
        "--builtin", metavar="NAME", help="a builtin mesh: zigzag, sphere, icosphere, torus, wave"
    )
    add_placement_arguments(p)
    p.add_argument(
        "--param",
        action="append",
        type=parse_param,
        default=[],
        metavar="K=V",
        help="builtin parameter, e.g. --param segments=17 (repeatable)",
    )
    if methods_flag:
        p.add_argument(
            "--method",
            metavar="NAME",
            help="shading method, built-in or registered (`glshade info` lists them; "
            "default: the scene's, else walia-singh)",
        )
    p.add_argument("--size", type=parse_size, metavar="WxH", help="image size")
    p.add_argument("--samples", type=int, metavar="N", help="MSAA samples, 0 = off")
    p.add_argument(
        "--light",
        action="append",
        type=parse_light,
        metavar="SPEC",
        help="replace the lights: directional:X,Y,Z[:I], point:X,Y,Z[:I] or "
        "spot:X,Y,Z:DX,DY,DZ:INNER,OUTER[:I] (cone half-angles in degrees; repeatable)",
    )
    add_shadow_arguments(p)
    p.add_argument("--barycentrics", choices=BARYCENTRICS)
    p.add_argument(
        "--cull",
        choices=CULL_MODES,
        help="face culling (default none); auto: back faces only where that cannot change a "
        "pixel (a closed, outward-wound, opaque mesh wholly beyond the near plane)",
    )
    p.add_argument(
        "--controls",
        choices=CONTROLS,
        help="walia-singh's control values: numpy at setup (cpu, default) or the vertex "
        "stage from the keypoint normals (gpu: a relight or camera move is uniforms only); "
        "auto: gpu where it measured faster (a big mesh or many lights)",
    )
    p.add_argument("--lut", action="store_true", help="specular x^n from a lookup table")
    p.add_argument(
        "--no-culling",
        action="store_true",
        help="disable highlight and diffuse culling (walia-singh)",
    )
    p.add_argument("--backend", choices=("auto", "egl", "osmesa"), default="auto")
    p.add_argument(
        "--strict",
        action="store_true",
        default=None,
        help="a missing material library or texture, or one outside the model's folder, is "
        "an error (default: a warning, and the material's colour; also GLSHADE_STRICT=1)",
    )
    p.add_argument(
        "--allow-outside",
        action="store_true",
        default=None,
        help="let a model read files outside its own folder (../, absolute paths, symbolic "
        "links); only for files you trust",
    )
    p.add_argument(
        "--device",
        type=int,
        metavar="N",
        help="EGL device index (default $GLSHADE_EGL_DEVICE, else the first; see `glshade info`)",
    )
    add_camera_arguments(p)


def _source_scene(args: argparse.Namespace, load_scene) -> Scene | None:
    """The scene of a scene file or of mesh files (a mesh file given in the scene file's
    place is rendered as ``--mesh FILE``); None for a builtin."""
    from pathlib import Path

    from glshade.meshes import SUPPORTED_EXTENSIONS
    from glshade.tools.file_scene import file_scene
    from glshade.tools.mesh_options import mesh_items

    mesh = args.mesh
    if args.scene:
        ext = Path(args.scene).suffix.lower()
        if ext.lstrip(".") in SUPPORTED_EXTENSIONS:
            mesh = [{"file": args.scene}]
        elif ext != ".toml":
            raise SceneError(
                f"{args.scene}: neither a scene file (.toml) nor a mesh file ("
                + ", ".join("." + e for e in SUPPORTED_EXTENSIONS)
                + ")"
            )
        else:
            return load_scene(args.scene)
    if mesh:
        return file_scene(mesh_items(mesh), mesh)
    return None


def build_scene(args: argparse.Namespace) -> Scene:
    """The scene the command line describes: a file, a mesh or a builtin, then overrides."""
    from dataclasses import replace

    from glshade.meshes import builtin
    from glshade.methods import registry
    from glshade.scene.loader import load_scene
    from glshade.scene.model import Scene, SceneMesh
    from glshade.tools.camera_options import apply_camera_options

    given = [x for x in (args.scene, args.mesh, args.builtin) if x]
    if len(given) != 1:
        raise SceneError("give exactly one of: a scene file, --mesh FILE or --builtin NAME")
    if args.param and not args.builtin:
        raise SceneError("--param only applies to --builtin meshes")
    from glshade.meshes.policy import active

    with active(getattr(args, "strict", None), getattr(args, "allow_outside", None)):
        scene = _source_scene(args, load_scene)
    if scene is None:
        scene = Scene(meshes=(SceneMesh(builtin(args.builtin, **dict(args.param))),))
    changes = {}
    for key in ("size", "samples", "barycentrics", "cull", "controls"):
        value = getattr(args, key, None)
        if value is not None:
            changes[key] = value
    if getattr(args, "method", None):
        changes["method"] = registry.check_name(args.method, "--method")
    if args.lut:
        changes["specular_lut"] = True
    if args.no_culling:
        changes["highlight_culling"] = False
        changes["diffuse_culling"] = False
    if changes:
        scene = replace(scene, render=replace(scene.render, **changes))
    if args.light:
        scene = replace(scene, lights=tuple(args.light))
    scene = apply_shadow_options(args, scene)
    return apply_camera_options(args, scene)


def _check_output(path: str, allowed=OUTPUT_EXTENSIONS) -> Path:
    from pathlib import Path

    out = Path(path)
    if out.suffix.lower() not in allowed:
        raise SceneError(f"-o {path}: the output must end in {' or '.join(allowed)}")
    return out


def cmd_render(args: argparse.Namespace) -> int:
    from pathlib import Path

    from glshade.files import writable_folder
    from glshade.gpu.renderer import Renderer
    from glshade.imaging.outputs_io import color_read, write_outputs

    specs = output_specs(args)
    out = _check_output(args.output, (".png", ".npy", ".npz"))
    if args.dump_shaders:  # before rendering: an unusable folder must not cost the image
        writable_folder(args.dump_shaders, "--dump-shaders")
    scene = build_scene(args)
    encoding = "linear" if args.linear else "srgb"
    with Renderer(args.backend, device=args.device) as r:
        result = r.render(
            scene,
            explain=args.explain,
            outputs=tuple(name for name, _ in specs),
            normal_space=args.normal_space,
            color=color_read(out, specs, encoding),
        )
    written = write_outputs(
        result,
        out,
        specs,
        encoding=encoding,
        compression=args.png_compression,
        depth_scale=args.depth_scale,
    )
    for name, path in written.items():
        if name != "color" and path != out:
            print(f"wrote {path} ({name})", file=sys.stderr)
    if args.dump_shaders:
        for path in dump_shaders(result.info, Path(args.dump_shaders)):
            print(f"wrote {path}", file=sys.stderr)
    if args.explain:
        print(result.explain())
    print(
        f"wrote {out} ({scene.render.size[0]}x{scene.render.size[1]}, "
        f"{scene.render.method}, {r.backend})",
        file=sys.stderr,
    )
    return 0


def dump_shaders(info: dict, folder: Path) -> list[Path]:
    """Write each draw's specialized vertex and fragment source (inactive #if blocks
    removed) into ``folder``; returns the paths."""
    from glshade.gpu.preprocess import specialize
    from glshade.gpu.renderer import PROGRAM
    from glshade.gpu.shaders import program_sources

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i, d in enumerate(info["draws"]):
        for stage, text in program_sources(PROGRAM, d["defines"]).items():
            path = folder / f"draw{i}-{stage.split('_')[0]}.glsl"
            path.write_text(specialize(text))
            paths.append(path)
    return paths


def cmd_compare(args: argparse.Namespace) -> int:
    from glshade.gpu.renderer import Renderer
    from glshade.tools.compare import compare

    out = _check_output(args.output, (".png",))
    scene = build_scene(args)
    methods = [m.strip() for m in args.methods.split(",")] if args.methods else None
    with Renderer(args.backend, device=args.device) as r:
        res = compare(
            scene,
            methods=methods,
            against=args.against,
            renderer=r,
            vmax=None if args.vmax is None else args.vmax / 255.0,
            scale=args.heat_scale,
        )
    res.save(out)
    width = max(12, *(len(m) for m in res.stats))
    for m, s in res.stats.items():
        against = res.references.get(m, res.against)
        print(
            f"{m:{width}s} vs {against}: RMSE {255 * s['rmse']:7.3f}/255  "
            f"max {255 * s['max']:7.2f}/255"
        )
    print(f"wrote {out}", file=sys.stderr)
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    import json

    from glshade.gpu.context import create_context, egl_devices
    from glshade.tools.methods_info import methods_info, methods_text

    gl = create_context(args.backend, getattr(args, "device", None))
    try:
        info = gl.info
    finally:
        gl.release()
    devices = egl_devices() if args.backend != "osmesa" else []
    if args.json:
        print(json.dumps({**info, "egl_devices": devices, "methods": methods_info()}, indent=2))
    else:
        for key, value in info.items():
            print(f"{key:32s} {value}")
        for d in devices:  # every EGL device, for --device / GLSHADE_EGL_DEVICE
            print(f"{'egl device ' + str(d['device']):32s} {d['renderer']} ({d['vendor']})")
        print(methods_text())
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from pathlib import Path

    from glshade.gpu.renderer import Renderer
    from glshade.tools.demo import run_demo

    # the pictures are the output; the progress bar only on request
    progress = args.progress and not args.quiet
    with Renderer(args.backend) as r:
        run_demo(Path(args.output), r, size=args.size, samples=args.samples, progress=progress)
    return 0


def _render_parser(p: argparse.ArgumentParser) -> None:
    _scene_arguments(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT.png|OUT.npy|OUT.npz")
    add_output_arguments(p)
    p.add_argument("--linear", action="store_true", help="PNG without sRGB encoding")
    p.add_argument(
        "--explain",
        action="store_true",
        help="print the effects compiled in, the upload layout and the culled shares",
    )
    p.add_argument(
        "--dump-shaders",
        metavar="DIR",
        help="write the specialized GLSL of each draw (only the paths this scene compiles)",
    )
    p.set_defaults(func=cmd_render)


def _compare_parser(p: argparse.ArgumentParser) -> None:
    _scene_arguments(p, methods_flag=False)
    p.add_argument(
        "--methods",
        metavar="A,B,...",
        help="methods to show, built-in or registered (default: the five of SPEC §3; "
        "plus reference for analytic builtins)",
    )
    p.add_argument(
        "--against",
        metavar="NAME",
        help="method the heat maps compare with "
        "(default: reference for analytic builtins, else lee-jen)",
    )
    p.add_argument(
        "--vmax",
        type=float,
        metavar="STEPS",
        help="one heat-map scale for every column, in 8-bit steps (overrides "
        "--heat-scale); larger differences clip",
    )
    p.add_argument(
        "--heat-scale",
        choices=("column", "robust", "shared"),
        default="column",
        help="heat-map scale: each column up to its own max (default), up to its own 99th "
        "percentile (robust), or one shared by all (the largest max)",
    )
    p.add_argument("-o", "--output", required=True, metavar="GRID.png")
    p.set_defaults(func=cmd_compare)


def _demo_parser(p: argparse.ArgumentParser) -> None:
    from glshade.tools.args import parse_size

    p.add_argument(
        "-o", "--output", default="demo", metavar="DIR", help="output directory (default: demo)"
    )
    p.add_argument(
        "--size",
        type=parse_size,
        default=(256, 256),
        metavar="WxH",
        help="tile size (default 256x256)",
    )
    p.add_argument("--samples", type=int, default=4, help="MSAA samples (default 4)")
    p.add_argument("--backend", choices=("auto", "egl", "osmesa"), default="auto")
    p.add_argument("--progress", action="store_true", help="a progress bar on stderr")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar (the default)")
    p.set_defaults(func=cmd_demo)


def _info_parser(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=("auto", "egl", "osmesa"), default="auto")
    p.add_argument(
        "--device",
        type=int,
        metavar="N",
        help="EGL device index (default $GLSHADE_EGL_DEVICE, else the first; see `glshade info`)",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_info)


def _bench_parser(p: argparse.ArgumentParser) -> None:
    from glshade.tools import bench

    bench.configure_parser(p)
    p.set_defaults(func=bench.run)


def _batch_parser(p: argparse.ArgumentParser) -> None:
    from glshade.tools import batch

    batch.configure_parser(p)
    p.set_defaults(func=batch.run)


#: The commands: name -> (help, description, the function that adds its options). A
#: command's options are built only when it is the one run (or for the full parser), so
#: that ``glshade --help`` imports neither numpy nor a command's modules.
COMMANDS: dict[str, tuple[str, str | None, Callable[[argparse.ArgumentParser], None]]] = {
    "render": (
        "render a scene file, a mesh file or a builtin",
        "Render to PNG (8-bit sRGB, or --linear) or .npy (float32 linear RGBA).",
        _render_parser,
    ),
    "compare": (
        "methods side by side with |difference| heat maps",
        "One scene in every method, labelled, with a row of "
        "|difference| heat maps against --against.",
        _compare_parser,
    ),
    "demo": (
        "the paper's Figures 3 and 4 (and the hard-case gallery) as comparison grids",
        "Render the built-in scenes: figure3.png (zigzag, 8 "
        "triangles), figure4.png (sphere, 136 triangles), hard-cases.png.",
        _demo_parser,
    ),
    "info": (
        "the GL backend, renderer, version and limits; every shading method",
        None,
        _info_parser,
    ),
    "bench": (
        "error against the exact reference beside render cost",
        "Measure every method's error and time side by side.",
        _bench_parser,
    ),
    "batch": (
        "render many meshes, scenes or views (local pool or Dask)",
        "Batch rendering with a manifest; resumable.",
        _batch_parser,
    ),
}


def build_parser(commands: Collection[str] | None = None) -> argparse.ArgumentParser:
    """The ``glshade`` parser: every command's options, or with ``commands`` only those
    commands' (the others are listed with their help and take no options)."""
    parser = argparse.ArgumentParser(
        prog="glshade",
        description="Headless OpenGL shading: bi-quadratic intensity (Walia-Singh), "
        "Lee-Jen, Phong, Gouraud and flat, measured side by side.",
    )
    parser.add_argument("--version", action="version", version=f"glshade {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (help_, description, configure) in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=description)
        if commands is None or name in commands:
            configure(p)
    debug = "show the Python traceback of an error (also GLSHADE_DEBUG=1)"
    parser.add_argument("--debug", action="store_true", help=debug)
    for p in sub.choices.values():  # also after the command: glshade render --debug ...
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug)
    return parser


def _command(argv: list[str]) -> str | None:
    """The command an argument list runs: its first word that is not an option (the
    top-level options take no value), or None."""
    return next((a for a in argv if not a.startswith("-")), None)


def main(argv: list[str] | None = None) -> int:
    from glshade.tools.guard import run_guarded

    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(commands=(_command(argv) or "",))
    args = parser.parse_args(argv)

    def command() -> int:
        from glshade import env

        env.check()  # a typo'd GLSHADE_* variable or value stops here, naming the allowed ones
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return int(args.func(args) or 0)

    return run_guarded(command, debug=getattr(args, "debug", False) or _env_debug())


def run() -> None:
    """The ``glshade`` program (the console script, ``python -m glshade``): :func:`main`,
    then the exit handlers (:mod:`atexit`) and a flush of both streams, and the process
    ends with ``os._exit`` instead of tearing the interpreter down. The teardown (freeing
    every module, the GL driver's own exit handlers) took about 50 ms at the end of a
    ``glshade batch`` on Mesa llvmpipe, 2 cores, after every file and the manifest were
    closed: nothing of glshade's is left for it to do (``benchmarks/dataset_job.py``
    reports a batch's time after its last view). ``main`` itself returns the exit
    status, for callers in Python."""
    import atexit
    import os

    from glshade.tools.console import flush_streams

    code = main()
    atexit._run_exitfuncs()
    if not flush_streams():  # as Python's own exit says of a stream it cannot flush
        code = code or 120
    os._exit(code)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning glshade raises (a dropped texture, ...) as one line on stderr."""
    from glshade.meshes.policy import MeshWarning

    if issubclass(category, MeshWarning):
        text = " ".join(str(message).split("\n"))
        print(f"glshade: warning: {text}", file=sys.stderr)
    else:
        print(
            warnings.formatwarning(message, category, filename, lineno, line),
            file=sys.stderr,
            end="",
        )


def _env_debug() -> bool:
    from glshade import env

    try:
        return bool(env.get("GLSHADE_DEBUG"))
    except GlshadeError:  # reported by env.check() inside the guard
        return False


if __name__ == "__main__":
    run()
