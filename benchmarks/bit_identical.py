"""Are two source trees' renders bit-identical? A catalogue under every method, variant and output.

Renders the same catalogue of scenes in each tree (each in its own process, with that tree's
own virtual environment) and compares every output byte for byte:

- the hard-case catalogue (``glshade.meshes.hard``) under every method;
- the analytic builtins (zigzag, the paper's sphere, icosphere, torus, wave) under every
  method, with one directional light, one point light, a mix of both, four lights and twelve
  (past the varyings: per-pixel paths), perspective and orthographic cameras, matte and
  shiny materials, numpy and GPU control values, no MSAA and MSAA 4;
- the switches: highlight and diffuse culling off, the specular look-up table, screen-space
  barycentrics, back-face culling, unnormalized Lee–Jen;
- the shipped bunny and teapot;
- a relight and a camera move of a prepared scene, and the 8-bit sRGB read-back.

Every output the renderer offers (colour, depth and each name of
``glshade.gpu.outputs.OUTPUTS``) is hashed (dtype, shape and bytes). A case that raises is
recorded by its error's class and message, which must match too.

Usage::

    python benchmarks/bit_identical.py --tree /path/to/before --tree /path/to/after
    python benchmarks/bit_identical.py --tree A --tree B --only 'sphere*' --size 96

Each tree is run with ``TREE/.venv/bin/python`` when it exists (``--python`` overrides, once
per tree, in order), else with this interpreter and ``TREE`` first on ``sys.path``. Exit
status 0 when every case matches, 1 otherwise; differing cases are listed with the largest
absolute difference and the number of differing pixels of each differing output.
"""

from __future__ import annotations

import argparse
import fnmatch
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve()

LIGHTS = {
    "dir": [{"type": "directional", "direction": (-1.0, -1.0, -1.0)}],
    "point": [{"type": "point", "position": (1.5, 2.0, 3.0)}],
    "mix": [
        {"type": "directional", "direction": (-1.0, -0.5, -1.0)},
        {"type": "point", "position": (-2.0, 1.0, 2.5), "intensity": 0.5},
    ],
    "four": [
        {"type": "directional", "direction": (-1.0, -1.0, -1.0), "intensity": 0.4},
        {"type": "directional", "direction": (1.0, -0.3, -1.0), "intensity": 0.3},
        {"type": "point", "position": (0.0, 3.0, 2.0), "intensity": 0.3},
        {"type": "point", "position": (-2.0, -1.0, 3.0), "color": (1.0, 0.5, 0.2)},
    ],
    "twelve": [
        {
            "type": "point" if k % 2 else "directional",
            "direction": (-1.0 + 0.15 * k, -1.0, -1.0),
            "position": (2.0 * ((k % 3) - 1), 1.5, 3.0 - 0.1 * k),
            "intensity": 0.12,
        }
        for k in range(12)
    ],
}

BUILTINS = {
    "zigzag": ("zigzag", {}),
    "sphere": ("sphere", {"segments": 17, "rings": 5}),
    "icosphere": ("icosphere", {"level": 2}),
    "torus": ("torus", {"segments": 24, "rings": 12}),
    "wave": ("wave", {}),
}


def _cases(size: int) -> list[tuple[str, dict]]:
    """(name, spec) of every case; a spec is plain data the worker turns into a render."""
    import glshade

    methods = list(glshade.ALL_METHODS)
    from glshade.meshes.hard import CASES

    out: list[tuple[str, dict]] = []
    for case in CASES:
        for m in methods:
            out.append((f"hard/{case}/{m}", {"kind": "hard", "case": case, "method": m}))
    for b in BUILTINS:
        for m in methods:
            for lights in LIGHTS:
                for proj in ("perspective", "orthographic"):
                    for material in ("shiny", "matte"):
                        for controls in ("cpu", "gpu"):
                            for samples in (0, 4):
                                name = (
                                    f"{b}/{m}/{lights}/{proj}/{material}/{controls}/msaa{samples}"
                                )
                                out.append(
                                    (
                                        name,
                                        {
                                            "kind": "builtin",
                                            "mesh": b,
                                            "method": m,
                                            "lights": lights,
                                            "projection": proj,
                                            "material": material,
                                            "render": {"controls": controls, "samples": samples},
                                        },
                                    )
                                )
    switches = {
        "no-highlight-culling": {"highlight_culling": False},
        "no-diffuse-culling": {"diffuse_culling": False},
        "lut": {"specular_lut": True},
        "screen-bary": {"barycentrics": "screen"},
        "cull-back": {"cull": "back"},
    }
    for b in ("sphere", "torus"):
        for m in methods:
            for sw, settings in switches.items():
                for lights in ("dir", "mix"):
                    out.append(
                        (
                            f"switch/{sw}/{b}/{m}/{lights}",
                            {
                                "kind": "builtin",
                                "mesh": b,
                                "method": m,
                                "lights": lights,
                                "projection": "perspective",
                                "material": "shiny",
                                "render": {"samples": 0, **settings},
                            },
                        )
                    )
    for b in ("sphere", "wave"):
        out.append(
            (
                f"unnormalized-lee-jen/{b}",
                {
                    "kind": "builtin",
                    "mesh": b,
                    "method": "lee-jen",
                    "lights": "dir",
                    "projection": "orthographic",
                    "material": "shiny",
                    "render": {"samples": 0},
                    "unnormalized_lee_jen": True,
                },
            )
        )
    for f in ("bunny.obj", "teapot.obj"):
        for m in glshade.METHODS:
            for controls in ("cpu", "gpu"):
                out.append(
                    (
                        f"file/{f}/{m}/{controls}",
                        {
                            "kind": "file",
                            "file": f,
                            "method": m,
                            "lights": "mix",
                            "render": {"samples": 4, "controls": controls},
                        },
                    )
                )
    for m in methods:
        for controls in ("cpu", "gpu"):
            out.append(
                (
                    f"moves/sphere/{m}/{controls}",
                    {
                        "kind": "moves",
                        "mesh": "sphere",
                        "method": m,
                        "render": {"samples": 0, "controls": controls},
                    },
                )
            )
    return out


def _digest(arr) -> str:
    import numpy as np

    a = np.ascontiguousarray(arr)
    h = hashlib.sha256()
    h.update(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()[:24]


def _arrays(result) -> dict:
    """Every array of a RenderResult, by name."""
    arrays = {"window-depth": result.depth}
    if result.color is not None:
        arrays["color"] = result.color
    if getattr(result, "color8", None) is not None:
        arrays["color8"] = result.color8
    for name, value in sorted(result.outputs.items()):
        arrays[f"out-{name}"] = value
    return arrays


def _scene(spec: dict, size: int, root: Path):
    import glshade
    from glshade.scene.model import Camera, Light, Material, RenderSettings, Scene, SceneMesh

    settings = dict(spec.get("render", {}))
    settings.setdefault("samples", 0)
    rs = RenderSettings(method=spec["method"], size=(size, size), **settings)
    if spec["kind"] == "hard":
        from glshade.meshes.hard import CASES
        from glshade.tools.gallery import hard_case_scene

        base = hard_case_scene(CASES[spec["case"]](), spec["method"], size=(size, size))
        return Scene(meshes=base.meshes, lights=base.lights, camera=base.camera, render=rs)
    if spec["kind"] == "file":
        mesh = glshade.load_mesh(root / "examples" / spec["file"])
        lights = tuple(Light(**li) for li in LIGHTS[spec["lights"]])
        return Scene(meshes=(SceneMesh(mesh),), lights=lights, render=rs)
    name, params = BUILTINS[spec["mesh"]]
    mesh = glshade.builtin(name, **params)
    lights = tuple(Light(**li) for li in LIGHTS[spec.get("lights", "dir")])
    material = (
        Material(color=(0.7, 0.4, 0.3), specular=0.0)
        if spec.get("material") == "matte"
        else Material(color=(0.7, 0.4, 0.3), specular=0.6, shininess=30.0)
    )
    camera = None
    if spec.get("projection") == "orthographic":
        camera = Camera(projection="orthographic", eye=(0.4, 0.6, 4.0), height=3.2)
    elif spec.get("projection") == "perspective":
        camera = Camera(eye=(0.4, 0.6, 4.5), fov=45.0)
    return Scene(
        meshes=(SceneMesh(mesh, material=material),), lights=lights, camera=camera, render=rs
    )


def _outputs_all() -> tuple[str, ...]:
    from glshade.gpu import outputs

    return tuple(outputs.OUTPUTS)


def _run_case(renderer, spec: dict, size: int, root: Path) -> dict:
    from glshade.scene.model import Camera, Light

    scene = _scene(spec, size, root)
    outs = _outputs_all()
    if spec["kind"] == "moves":
        arrays = {}
        lights = tuple(Light(**li) for li in LIGHTS["mix"])
        scene = type(scene)(meshes=scene.meshes, lights=lights, camera=None, render=scene.render)
        with renderer.prepare(scene, outputs=outs) as p:
            renderer.draw(p)
            arrays.update({f"first/{k}": v for k, v in _arrays(renderer.read(p)).items()})
            moved = [
                Light(type="directional", direction=(1.0, -0.5, -1.0)),
                Light(type="point", position=(2.0, 2.0, 2.0), intensity=0.7),
            ]
            renderer.relight(p, moved)
            renderer.draw(p)
            arrays.update({f"relit/{k}": v for k, v in _arrays(renderer.read(p)).items()})
            renderer.set_camera(p, Camera(eye=(2.5, 1.0, 3.0), fov=40.0))
            renderer.draw(p)
            arrays.update({f"moved/{k}": v for k, v in _arrays(renderer.read(p)).items()})
            res8 = renderer.read(p, color="srgb8")
            arrays.update({f"moved8/{k}": v for k, v in _arrays(res8).items()})
        return arrays
    kwargs = {}
    if spec.get("unnormalized_lee_jen"):
        kwargs["unnormalized_lee_jen"] = True
    return _arrays(renderer.render(scene, outputs=outs, **kwargs))


def worker(args: argparse.Namespace) -> int:
    """Render every selected case in this tree; write {case: {array: digest}} as JSON."""
    root = Path.cwd()
    import glshade.glsl

    import glshade
    from glshade.errors import GlshadeError

    for what, where in (("glshade", glshade.__file__), ("its GLSL", *glshade.glsl.__path__)):
        if root not in Path(where).resolve().parents:
            print(
                f"bit_identical: {what} comes from {where}, not from {root}; give this "
                "tree's own interpreter (--python) or make TREE/.venv",
                file=sys.stderr,
            )
            return 2

    cases = [c for c in _cases(args.size) if _selected(c[0], args.only)]
    dump = Path(args.dump) if args.dump else None
    results: dict[str, dict] = {}
    t0 = time.perf_counter()
    with glshade.Renderer() as renderer:
        for i, (name, spec) in enumerate(cases):
            try:
                arrays = _run_case(renderer, spec, args.size, root)
                results[name] = {k: _digest(v) for k, v in arrays.items()}
                if dump is not None:
                    import numpy as np

                    target = dump / (name.replace("/", "__") + ".npz")
                    np.savez(target, **{k.replace("/", "__"): v for k, v in arrays.items()})
            except GlshadeError as exc:
                results[name] = {"error": f"{type(exc).__name__}: {exc}"}
            if not args.quiet and (i + 1) % 200 == 0:
                print(f"  {root.name}: {i + 1}/{len(cases)}", file=sys.stderr, flush=True)
    Path(args.out).write_text(json.dumps(results, indent=0, sort_keys=True))
    if not args.quiet:
        print(
            f"  {root}: {len(cases)} cases in {time.perf_counter() - t0:.1f} s",
            file=sys.stderr,
        )
    return 0


def _selected(name: str, patterns: list[str] | None) -> bool:
    return not patterns or any(fnmatch.fnmatch(name, p) for p in patterns)


def _python_of(tree: Path, override: str | None) -> str:
    if override:
        return override
    venv = tree / ".venv" / "bin" / "python"
    return str(venv) if venv.exists() else sys.executable


def _run_tree(tree: Path, python: str, out: Path, only, size: int, dump: Path | None) -> None:
    cmd = [python, str(HERE), "--worker", "--out", str(out), "--size", str(size)]
    for pattern in only or ():
        cmd += ["--only", pattern]
    if dump is not None:
        cmd += ["--dump", str(dump), "--quiet"]
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree) + os.pathsep + env.get("PYTHONPATH", "")
    subprocess.run(cmd, cwd=tree, env=env, check=True)


def _explain(name: str, dumps: list[Path]) -> str:
    import numpy as np

    stem = name.replace("/", "__") + ".npz"
    try:
        a, b = (np.load(d / stem) for d in dumps)
    except OSError:
        return "  (arrays not dumped)"
    lines = []
    for key in sorted(set(a.files) | set(b.files)):
        if key not in a.files or key not in b.files:
            lines.append(f"    {key}: only in one tree")
            continue
        x, y = a[key], b[key]
        if x.shape != y.shape or x.dtype != y.dtype:
            lines.append(f"    {key}: {x.dtype}{x.shape} vs {y.dtype}{y.shape}")
            continue
        same = (x == y) | (np.isnan(x) & np.isnan(y)) if x.dtype.kind == "f" else x == y
        if same.all():
            continue
        diff = np.abs(x.astype(np.float64) - y.astype(np.float64))
        diff = np.where(same, 0.0, diff)
        px = int(np.count_nonzero(same.reshape(same.shape[:2] + (-1,)).all(-1) == 0))
        lines.append(f"    {key}: max |diff| {np.nanmax(diff):.3g}, {px} pixels differ")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tree", action="append", help="a source tree (give exactly two)")
    ap.add_argument("--python", action="append", help="interpreter per tree, in --tree order")
    ap.add_argument("--only", action="append", help="glob of case names (repeatable)")
    ap.add_argument("--size", type=int, default=64, help="image width = height (default 64)")
    ap.add_argument(
        "--arrays",
        action="append",
        help="compare only the arrays whose names match this glob (repeatable; e.g. "
        "'*color*'); cases only one tree has are left out then",
    )
    ap.add_argument("--list", action="store_true", help="list the case names and exit")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    ap.add_argument("--dump", help=argparse.SUPPRESS)
    ap.add_argument("--quiet", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args)
    if args.list:
        sys.path.insert(0, str(HERE.parent.parent))
        for name, _ in _cases(args.size):
            if _selected(name, args.only):
                print(name)
        return 0
    if not args.tree or len(args.tree) != 2:
        ap.error("give exactly two --tree")
    trees = [Path(t).resolve() for t in args.tree]
    pythons = (args.python or []) + [None, None]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        outs = [Path(tmp) / f"tree{i}.json" for i in range(2)]
        for i, tree in enumerate(trees):
            _run_tree(tree, _python_of(tree, pythons[i]), outs[i], args.only, args.size, None)
        a, b = (json.loads(o.read_text()) for o in outs)
        if args.arrays:

            def keep(d: dict) -> dict:
                return {k: v for k, v in d.items() if k == "error" or _selected(k, args.arrays)}

            a = {n: keep(v) for n, v in a.items() if n in b}
            b = {n: keep(v) for n, v in b.items() if n in a}
        names = sorted(set(a) | set(b))
        differ = [n for n in names if a.get(n) != b.get(n)]
        print(
            f"{len(names)} cases, {sum(len(v) for v in a.values())} arrays: "
            f"{len(names) - len(differ)} identical, {len(differ)} differ "
            f"({time.perf_counter() - t0:.0f} s)"
        )
        if differ:
            shown = differ[:25]
            dumps = [Path(tmp) / f"dump{i}" for i in range(2)]
            for i, tree in enumerate(trees):
                dumps[i].mkdir()
                _run_tree(
                    tree,
                    _python_of(tree, pythons[i]),
                    Path(tmp) / "x.json",
                    shown,
                    args.size,
                    dumps[i],
                )
            for n in shown:
                ea, eb = a.get(n, {}), b.get(n, {})
                if "error" in ea or "error" in eb:
                    first, second = ea.get("error", "rendered"), eb.get("error", "rendered")
                    print(f"  {n}:\n    {first}\n    vs {second}")
                else:
                    print(f"  {n}:\n{_explain(n, dumps)}")
            if len(differ) > len(shown):
                print(f"  ... and {len(differ) - len(shown)} more")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
