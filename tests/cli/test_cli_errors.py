"""One line, never a traceback: what a user or the environment can do to the command line
(files where folders belong, full disks, closed streams, bad addresses, deep TOML), batch
output names that must not collide, and the --debug switch."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from helpers import cli, one_error_line

from glshade.tools.cli import main

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def render_zigzag(out, *extra, **kw):
    """``glshade render --builtin zigzag -o OUT --size 8x8 EXTRA`` through :func:`cli`."""
    return cli("render", "--builtin", "zigzag", "-o", out, "--size", "8x8", *extra, **kw)


def rows(path):
    return [json.loads(x) for x in Path(path).read_text().splitlines()]


def test_batch_renders_an_input_with_a_240_byte_name(glshade_gl, tmp_path):
    src = tmp_path / ("é" * 118 + "x.obj")  # 237 bytes of UTF-8 before .obj
    src.write_text(TRI)
    out = tmp_path / "out"
    p = cli(
        "batch",
        src,
        "-o",
        out,
        "--methods",
        "phong,walia-singh",
        "--size",
        "8x8",
        "--workers",
        "1",
        "-q",
    )
    assert p.returncode == 0, p.stderr
    done = [r for r in rows(out / "manifest.jsonl") if r["status"] == "ok"]
    assert len(done) == 2 and all(os.path.exists(r["output"]) for r in done)
    assert all(len(os.fsencode(Path(r["output"]).name)) <= 255 for r in done)


# --- one line instead of a traceback -------------------------------------------------------


def test_dump_shaders_naming_a_file_is_refused_before_the_image(glshade_gl, tmp_path):
    (tmp_path / "shaders").write_text("a file")
    p = render_zigzag(tmp_path / "x.png", "--dump-shaders", tmp_path / "shaders")
    one_error_line(p, "--dump-shaders", "exists and is not a directory")
    assert not (tmp_path / "x.png").exists()


def test_batch_out_naming_a_file_and_manifest_naming_a_folder(tmp_path):
    (tmp_path / "file").write_text("x")
    one_error_line(
        cli("batch", "builtin:zigzag", "-o", tmp_path / "file", "-q"),
        "exists and is not a directory",
    )
    (tmp_path / "m").mkdir()
    p = cli("batch", "builtin:zigzag", "-o", tmp_path / "out", "--manifest", tmp_path / "m", "-q")
    one_error_line(p, "--manifest", "is a directory")


@pytest.mark.parametrize("where", ["/proc/self", "/proc/self/glshade-out"])
def test_batch_into_a_folder_that_cannot_be_written(tmp_path, where):
    one_error_line(cli("batch", "builtin:zigzag", "-o", where, "-q"), "-o /proc/", "writ")


@pytest.mark.skipif(IS_ROOT, reason="root writes into a mode-555 folder; /proc covers it")
def test_batch_into_a_read_only_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o555)
    one_error_line(cli("batch", "builtin:zigzag", "-o", ro, "-q"), "not writable")


def test_bench_into_a_folder_that_cannot_be_made():
    one_error_line(cli("bench", "--quick", "-o", "/proc/self/glshade-bench"), "glshade-bench")


def test_a_full_disk_under_the_manifest_stops_the_batch_in_one_line(tmp_path):
    p = cli(
        "batch",
        tmp_path / "missing.obj",
        "builtin:zigzag",
        "-o",
        tmp_path / "out",
        "--manifest",
        "/dev/full",
        "--workers",
        "1",
        "-q",
    )
    one_error_line(p, "cannot write the manifest /dev/full", "No space left on device")


def test_explain_into_a_full_stdout(glshade_gl, tmp_path):
    p = render_zigzag(tmp_path / "x.png", "--explain", shell_suffix=">/dev/full")
    one_error_line(p, "cannot write to standard output", "No space left on device")


@pytest.mark.parametrize(
    "address", ["tcp://10.0.0.5", "10.0.0.5", "tcp://:8786", "tcp://h:99999", "http://h:8786"]
)
def test_a_scheduler_address_without_a_port_is_one_line(tmp_path, address):
    p = cli("batch", "builtin:zigzag", "-o", tmp_path, "--scheduler", address, "-q")
    one_error_line(p, f"--scheduler {address}")


def test_a_deeply_nested_toml_array_is_one_line(tmp_path):
    scene = tmp_path / "deep.toml"
    scene.write_text("[render]\nsize = " + "[" * 2000 + "]" * 2000 + "\n")
    one_error_line(cli("render", scene, "-o", tmp_path / "x.png"), "nests arrays or tables too")


@pytest.mark.parametrize("stderr", ["2>&-", "2>/dev/full"])
def test_a_batch_finishes_when_stderr_cannot_be_written(glshade_gl, tmp_path, stderr):
    out = tmp_path / "out"
    p = cli(
        "batch",
        "builtin:zigzag",
        "builtin:sphere",
        tmp_path / "missing.obj",
        "-o",
        out,
        "--size",
        "8x8",
        "--workers",
        "1",
        shell_suffix=stderr,
    )
    assert p.returncode == 1  # the missing input; the progress bar and messages are dropped
    got = {Path(r["output"]).name for r in rows(out / "manifest.jsonl") if r["status"] == "ok"}
    assert got == {"zigzag.png", "sphere.png"} and all((out / n).exists() for n in got)


def test_workers_beyond_the_cores_are_capped_and_said(glshade_gl, tmp_path):
    cores = len(os.sched_getaffinity(0))
    p = cli("batch", "builtin:zigzag", "-o", tmp_path, "--size", "8x8", "--workers", "1000")
    assert p.returncode == 0, p.stderr
    assert f"--workers 1000 capped at {cores}, the CPUs this process may use" in p.stderr
    # this process and the rest spawned (a pool renders in its parent too)
    assert f"; {cores} processes (this one and {cores - 1} spawn)" in p.stderr or cores == 1


# --- --debug, GLSHADE_DEBUG, and how main ends -----------------------------------------------


@pytest.mark.parametrize(
    "argv, env",
    [
        (["--debug", "render", "--mesh", "missing.obj", "-o", "x.png"], {}),
        (["render", "--mesh", "missing.obj", "-o", "x.png", "--debug"], {}),
        (["render", "--mesh", "missing.obj", "-o", "x.png"], {"GLSHADE_DEBUG": "1"}),
    ],
)
def test_debug_shows_the_traceback_above_the_line(argv, env):
    p = cli(*argv, env=env)
    assert p.returncode == 2
    assert p.stderr.startswith("Traceback (most recent call last):"), p.stderr
    assert p.stderr.strip().splitlines()[-1] == "glshade: error: missing.obj: no such file"
    quiet = cli("render", "--mesh", "missing.obj", "-o", "x.png")
    assert quiet.stderr == "glshade: error: missing.obj: no such file\n"


def test_a_bad_glshade_debug_value_is_one_line():
    p = cli("info", env={"GLSHADE_DEBUG": "maybe"})
    one_error_line(p, "GLSHADE_DEBUG='maybe' is not allowed")


def test_a_bug_is_one_line_with_status_70(monkeypatch, capsys):
    def broken(args):
        raise TypeError("a bug")

    monkeypatch.setattr("glshade.tools.cli.cmd_info", broken)
    assert main(["info"]) == 70
    err = capsys.readouterr().err
    assert err == (
        "glshade: internal error: TypeError: a bug (run with --debug or GLSHADE_DEBUG=1 for "
        "the traceback); please report it\n"
    )


@pytest.mark.parametrize(
    "exc, code, line",
    [
        (KeyboardInterrupt(), 130, "glshade: interrupted"),
        (
            OSError(28, "No space left on device", "/data/x.png"),
            2,
            "glshade: error: /data/x.png: No space left on device",
        ),
        (MemoryError(), 2, "glshade: error: out of memory"),
    ],
)
def test_how_main_ends(monkeypatch, capsys, exc, code, line):
    def raise_it(args):
        raise exc

    monkeypatch.setattr("glshade.tools.cli.cmd_info", raise_it)
    assert main(["info"]) == code
    err = capsys.readouterr().err
    assert err.startswith(line) and err.count("\n") == 1 and "Traceback" not in err
