"""Input files that are not what they say: special files, links, declared sizes, and OBJ
details (relative indices, index overflow, encodings, file names) — glshade.files and
glshade.meshes.filechecks, through load_mesh, load_scene and the CLI."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from helpers import cli, one_error_line

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


cli = functools.partial(cli, timeout=60)


# --- special files: refused, never read ---------------------------------------------------


@pytest.fixture
def fifo(tmp_path):
    def make(name):
        path = tmp_path / name
        os.mkfifo(path)
        return path

    return make


@pytest.mark.parametrize("name", ["pipe.obj", "pipe.ply"])
def test_a_fifo_mesh_is_refused_without_blocking(fifo, tmp_path, name):
    p = cli("render", "--mesh", fifo(name), "-o", tmp_path / "x.png", timeout=30)
    one_error_line(p, name, "is a named pipe (FIFO), not a regular mesh file")


def test_a_fifo_scene_file_is_refused_without_blocking(fifo):
    p = cli("render", fifo("scene.toml"), "-o", "never-written.png", timeout=30)
    one_error_line(p, "scene.toml", "is a named pipe (FIFO), not a regular scene file")


@pytest.mark.parametrize("name", ["zero.obj", "zero.stl", "zero.toml"])
def test_a_symlink_to_dev_zero_is_refused_without_reading(tmp_path, name):
    link = tmp_path / name
    link.symlink_to("/dev/zero")
    args = [link] if name.endswith(".toml") else ["--mesh", link]
    p = cli("render", *args, "-o", tmp_path / "x.png", timeout=30)
    one_error_line(p, name, "is a character device, not a regular")
    assert not (tmp_path / "x.png").exists()


def test_batch_reports_a_link_loop_as_a_loop(tmp_path):
    from glshade.tools import batch

    loop = tmp_path / "loop.obj"
    loop.symlink_to(loop)
    p = cli("batch", loop, "-o", tmp_path / "out", "--workers", "1", "-q", timeout=120)
    assert p.returncode == 1, p.stderr
    rows = (tmp_path / "out" / batch.MANIFEST).read_text().splitlines()
    assert len(rows) == 1 and "is a symbolic link loop" in rows[0]
    assert "no such file" not in rows[0]


# --- the memory budget ---------------------------------------------------------------------


def sparse_ply(path, n_vertices):
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {n_vertices}\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode()
    with open(path, "wb") as f:  # a hole where the vertices would be: no disk used
        f.write(header)
        f.seek(len(header) + 12 * n_vertices)
        f.write(bytes([3]) + np.array([0, 1, 2], "<i4").tobytes())
    return path


def test_a_declared_20m_vertex_ply_is_refused_before_allocating(tmp_path):
    path = sparse_ply(tmp_path / "sparse.ply", 20_000_000)
    code = textwrap.dedent(
        f"""
        from glshade.errors import MeshError
        from glshade.meshes import load_mesh
        try:
            load_mesh({str(path)!r})
        except MeshError as e:
            print(e)
        # VmHWM: this process's own peak (ru_maxrss would include the parent's at fork)
        hwm = [x for x in open("/proc/self/status") if x.startswith("VmHWM:")][0]
        print(int(hwm.split()[1]) // 1024)
        """
    )
    p = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "GLSHADE_MAX_MEMORY": "1G"},
    )
    message, peak_mb = p.stdout.strip().splitlines()
    assert "20000000 declared vertices and 1 faces" in message
    assert "needs about 2.79 GiB, more than the memory budget of 1 GiB" in message  # 150 B each
    assert "GLSHADE_MAX_MEMORY" in message
    # refused from the header: the process never read the vertices (trimesh takes 2.7 GB)
    assert int(peak_mb) < 300, peak_mb  # ~110 MB: Python, numpy, trimesh; the file is 229 MB


@pytest.mark.slow
def test_a_file_name_that_is_not_utf8_renders(glshade_gl, tmp_path):
    name = os.fsdecode(b"caf\xe9.obj")
    (tmp_path / name).write_text(TRI)
    p = cli("render", "--mesh", tmp_path / name, "-o", tmp_path / "x.png", "--size", "8x8")
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "x.png").stat().st_size > 0
    out = tmp_path / "b"
    p = cli("batch", tmp_path / name, "-o", out, "--workers", "1", "--size", "8x8")
    assert p.returncode == 0, p.stderr
    assert sorted(os.listdir(out)) == ["caf.png", "manifest.jsonl"]
    import json

    (row,) = [json.loads(x) for x in (out / "manifest.jsonl").read_text().splitlines()]
    assert os.fsencode(row["input"]) == os.fsencode(str(tmp_path / name))  # the same bytes
    listing = cli("batch", tmp_path / name, "-o", out, "--dry-run").stdout
    assert os.fsencode(str(tmp_path / name)) in os.fsencode(listing)


def test_a_fifo_as_poses_file_is_refused_without_blocking(fifo, tmp_path):
    p = cli(
        "batch", "builtin:zigzag", "-o", tmp_path / "out", "--poses", fifo("poses.json"), timeout=30
    )
    one_error_line(p, "--poses", "poses.json: is a named pipe (FIFO), not a regular poses file")
