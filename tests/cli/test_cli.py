"""The command line: outputs, and every bad input giving one clear line and exit 2."""

import subprocess
import sys

import numpy as np
import pytest
from helpers import EXAMPLES
from PIL import Image

from glshade import Mesh, MeshError, RenderSettings, Scene, SceneMesh, builtin
from glshade.imaging.image import to_uint8
from glshade.tools.cli import main


def run_cli(*args):
    """The installed entry point as a user runs it: (exit code, stdout, stderr)."""
    p = subprocess.run(
        [sys.executable, "-m", "glshade", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    return p.returncode, p.stdout, p.stderr


def test_render_npy_equals_the_api_and_png_is_its_srgb_encoding(glshade_gl, tmp_path):
    npy, png = tmp_path / "s.npy", tmp_path / "s.png"
    args = [
        "render",
        "--builtin",
        "sphere",
        "--size",
        "48x32",
        "--samples",
        "0",
        "--method",
        "phong",
        "--light",
        "directional:-1,-1,-1:0.8",
    ]
    assert main([*args, "-o", str(npy)]) == 0
    assert main([*args, "-o", str(png)]) == 0
    arr = np.load(npy)
    from glshade import Light

    scene = Scene(
        (SceneMesh(builtin("sphere")),),
        (Light(direction=(-1, -1, -1), intensity=0.8),),
        render=RenderSettings(method="phong", size=(48, 32), samples=0),
    )
    assert np.abs(arr - glshade_gl.render(scene).color).max() < 1e-6
    img = np.asarray(Image.open(png))
    assert img.shape == (32, 48, 4)
    assert np.array_equal(img, to_uint8(arr, "srgb"))


def test_render_a_scene_file_with_overrides_and_explain(glshade_gl, tmp_path, capsys):
    scene = tmp_path / "s.toml"
    (tmp_path / "bunny.obj").write_bytes((EXAMPLES / "bunny.obj").read_bytes())
    scene.write_text(
        '[render]\nmethod = "lee-jen"\nsize = [40, 30]\n[[meshes]]\nfile = "bunny.obj"\n'
    )
    out = tmp_path / "b.png"
    assert main(["render", str(scene), "--method", "walia-singh", "--explain", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "method walia-singh" in text and "3674 triangles" in text
    assert Image.open(out).size == (40, 30)


@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (["--builtin", "sphere", "--cull", "auto"], "faces: back faces culled (auto: a closed"),
        (["--builtin", "wave", "--cull", "auto"], "faces: all drawn (auto: the mesh is not closed"),
        (["--builtin", "sphere"], "faces: all drawn (render.cull = none)"),
        (
            ["--builtin", "sphere", "--cull", "back"],
            "faces: back faces culled (render.cull = back)",
        ),
    ],
)
def test_explain_says_how_faces_are_culled(glshade_gl, tmp_path, capsys, argv, said):
    out = tmp_path / "s.png"
    assert main(["render", *argv, "--size", "32x32", "--explain", "-o", str(out)]) == 0
    assert said in capsys.readouterr().out


def test_compare_writes_a_grid_and_prints_errors(glshade_gl, tmp_path, capsys):
    out = tmp_path / "grid.png"
    assert (
        main(
            [
                "compare",
                "--builtin",
                "sphere",
                "--size",
                "64x64",
                "--methods",
                "phong,walia-singh",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "walia-singh  vs reference" in text and "phong" in text
    w, h = Image.open(out).size
    assert w > 2 * 64 and h > 2 * 64


@pytest.mark.gl
def test_info_prints_backend_renderer_and_limits(capsys):
    assert main(["info", "--json"]) == 0
    import json

    info = json.loads(capsys.readouterr().out)
    assert info["backend"] in ("egl", "osmesa")
    assert info["max_size"] >= 1024 and info["max_samples"] >= 0 and info["renderer"]
    # GL 4.5 comes with GLSL 4.50 (the same number from GL 3.3 on)
    major, minor = info["version"].split()[0].split(".")[:2]
    assert info["glsl"] == f"{major}.{minor}0"


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


BAD_INPUTS = {
    "missing file": (lambda t: ["--mesh", t / "nope.obj"], "no such file"),
    "unreadable mesh": (
        lambda t: ["--mesh", _write(t, "bad.ply", b"\x00\xff garbage" * 9)],
        "bad.ply",
    ),
    "empty mesh": (lambda t: ["--mesh", _write(t, "empty.obj", "# nothing\n")], "no"),
    "nan vertex": (
        lambda t: ["--mesh", _write(t, "nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")],
        "vertex 2",
    ),
    "index out of range": (
        lambda t: ["--mesh", _write(t, "idx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")],
        "9",
    ),
    "unknown builtin": (lambda t: ["--builtin", "cube"], "cube"),
    "size 0": (lambda t: ["--builtin", "sphere", "--size", "0x10"], "size[0] = 0"),
    "size beyond the GL limit": (
        lambda t: ["--builtin", "sphere", "--size", "99999x8"],
        "exceeds this GL's limit",
    ),
    "unknown scene key": (
        lambda t: [
            _write(t, "s.toml", '[render]\nmethd = "phong"\n[[meshes]]\nbuiltin = "sphere"\n')
        ],
        "'methd'",
    ),
    "wrong type in scene": (
        lambda t: [
            _write(t, "s.toml", '[render]\nsamples = "four"\n[[meshes]]\nbuiltin = "sphere"\n')
        ],
        "samples",
    ),
    "zero light direction": (
        lambda t: ["--builtin", "sphere", "--light", "directional:0,0,0"],
        "zero length",
    ),
    "bad output extension": (lambda t: ["--builtin", "sphere", "-o", t / "x.jpg"], ".png"),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
@pytest.mark.gl
def test_bad_input_gives_one_clear_line_exit_2_and_no_output(tmp_path, capsys, case):
    make, needle = BAD_INPUTS[case]
    args = [str(a) for a in make(tmp_path)]
    out = tmp_path / "out.png"
    if "-o" not in args:
        args += ["-o", str(out)]
    try:
        code = main(["render", *args])
    except SystemExit as exc:  # argparse's own errors (a bad --light) exit 2 as well
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert needle in err, err
    assert "Traceback" not in err
    assert not out.exists()


def test_unknown_method_through_the_real_command(tmp_path):
    code, _, err = run_cli(
        "render", "--builtin", "sphere", "--method", "gooch", "-o", tmp_path / "x.png"
    )
    assert code == 2 and "--method = 'gooch' is not allowed; use one of:" in err
    assert "Traceback" not in err and err.count("\n") == 1


def test_a_user_error_is_one_line_without_traceback(tmp_path):
    code, _, err = run_cli("render", "--mesh", tmp_path / "missing.stl", "-o", tmp_path / "x.png")
    assert code == 2
    assert err.strip().count("\n") == 0 and err.startswith("glshade: error:")


def test_api_errors_are_glshade_errors():
    with pytest.raises(MeshError, match="vertex 1"):
        Mesh(np.array([[0, 0, 0], [np.inf, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    with pytest.raises(MeshError, match="out of range"):
        Mesh(np.zeros((3, 3)), np.array([[0, 1, 3]]))
    with pytest.raises(MeshError, match="no faces"):
        Mesh(np.zeros((3, 3)), np.zeros((0, 3), int))


@pytest.mark.gl
def test_demo_writes_its_pictures_and_prints_nothing_else(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path), "--size", "32x32", "--samples", "0"]) == 0
    out, err = capsys.readouterr()
    assert (out, err) == ("", "")  # the README: it "prints nothing else"
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["figure3.png", "figure4.png", "hard-cases.png"]
    # figure 3's grid: renders and heat maps of 32x32 tiles, wider and taller than two tiles
    w, h = Image.open(tmp_path / "figure3.png").size
    assert w > 2 * 32 and h > 2 * 32


def test_help_imports_no_numpy_and_no_command_module():
    """``glshade --help`` (and ``--version``) build the command list only: a command's
    options, and numpy, moderngl, pillow and trimesh, are imported when it runs."""
    heavy = ("numpy", "moderngl", "PIL", "trimesh", "glshade.tools.batch", "glshade.tools.bench")
    code = (
        "import sys\n"
        "from glshade.tools.cli import main\n"
        "for argv in (['--help'], ['--version']):\n"
        "    try:\n"
        "        main(argv)\n"
        "    except SystemExit:\n"
        "        pass\n"
        f"print(sorted(m for m in {heavy!r} if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"
    assert "batch" in out.stdout and "render a scene file" in out.stdout  # the command list


def test_a_command_gets_its_own_options_and_the_others_are_listed():
    from glshade.tools.cli import COMMANDS, build_parser

    full = build_parser()
    only = build_parser(commands=("render",))
    args = only.parse_args(["render", "--builtin", "sphere", "--samples", "2", "-o", "x.png"])
    assert (args.builtin, args.samples) == ("sphere", 2)
    assert args == full.parse_args(
        ["render", "--builtin", "sphere", "--samples", "2", "-o", "x.png"]
    )
    with pytest.raises(SystemExit):  # batch was not built: it takes no options here
        only.parse_args(["batch", "x.obj", "-o", "out"])
    assert set(full._subparsers._group_actions[0].choices) == set(COMMANDS)


def test_the_program_ends_with_main_s_status_its_output_flushed_and_exit_handlers_run(tmp_path):
    """``run`` (the console script, ``python -m glshade``) ends the process with
    ``os._exit``: the status is main's, everything written to stdout and stderr arrives
    (a pipe, fully buffered), and exit handlers registered in the process still run."""
    code = (
        "import atexit, sys\n"
        "from glshade.tools.cli import run\n"
        "atexit.register(lambda: print('exit handler ran'))\n"
        "sys.argv = ['glshade', *sys.argv[1:]]\n"
        "run()\n"
    )
    mesh = str(EXAMPLES / "bunny.obj")
    dry = ["batch", mesh, "--views", "3000", "--dry-run", "-o", "out"]  # ~150 kB of lines
    ok = subprocess.run(
        [sys.executable, "-c", code, *dry], capture_output=True, text=True, cwd=tmp_path
    )
    assert ok.returncode == 0, ok.stderr
    listed = ok.stdout.splitlines()
    assert len(listed) == 3001 and listed[-1] == "exit handler ran"
    assert listed[0].startswith(f"todo\t{mesh}\t") and listed[0].endswith("/out/bunny_v0000.png")
    assert listed[-2].endswith("/out/bunny_v2999.png")
    bad = subprocess.run(
        [sys.executable, "-c", code, "render", "no-such-scene.toml", "-o", "x.png"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert bad.returncode == 2
    assert bad.stderr.strip().endswith("no-such-scene.toml: scene file not found")
    assert bad.stdout == "exit handler ran\n"
    assert run_cli("render", "no-such-scene.toml", "-o", "x.png")[0] == 2  # -m glshade too


def test_a_pool_process_ends_now_after_flushing_its_streams():
    """The pool's last exit handler (``executors._end_now``) flushes stdout and stderr and
    ends the process with status 0, before the exit handlers registered ahead of it."""
    code = (
        "import atexit, sys\n"
        "from glshade.tools.batch.executors import _end_now\n"
        "atexit.register(print, 'registered first: skipped')\n"
        "atexit.register(_end_now)\n"
        "sys.stdout.write('buffered out')\n"
        "sys.stderr.write('buffered err')\n"
        "sys.exit(0)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert (p.returncode, p.stdout, p.stderr) == (0, "buffered out", "buffered err")
