"""Reading a mesh file: glshade's numpy reader against the trimesh path it replaces.

    .venv/bin/python benchmarks/mesh_read.py                 # 9 in-process, 7 process rounds
    .venv/bin/python benchmarks/mesh_read.py --repeats 5 --processes 3

Files: the shipped bunny and teapot OBJ, and the bunny subdivided three times (235 136
triangles) as ``benchmarks/dataset_job.py`` writes it (a binary PLY exported by trimesh),
plus the same mesh as an ASCII PLY, an OBJ, an OBJ with a normal per vertex and a binary
STL. Two measures per file, both readers alternating within every round (the order flips
each round), medians reported:

- **parse**: ``glshade.load_meshes(F)`` in this process, trimesh imported beforehand, so
  the trimesh column is its parse alone (``GLSHADE_MESH_READER=trimesh``) and the native
  column the numpy reader's;
- **process**: ``python -c "import glshade; glshade.load_mesh(F)"`` as a fresh process
  timed wall-clock from here, start-up and imports included (trimesh's import with its
  scipy and networkx is the difference).

The "native" column says whether the numpy reader took the file (``declined``: trimesh
reads it both ways, and the two columns time the same thing).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from glshade.meshes.io import _checked, load_meshes  # noqa: E402
from glshade.meshes.native import READER_ENV, read_native  # noqa: E402
from glshade.meshes.policy import Loader, current  # noqa: E402

READERS = ("trimesh", "auto")


def _large_mesh(folder: Path) -> Path:
    spec = importlib.util.spec_from_file_location(
        "dataset_job", ROOT / "benchmarks" / "dataset_job.py"
    )
    assert spec is not None and spec.loader is not None
    job = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(job)
    return job.large_mesh(folder)


def corpus(folder: Path) -> dict[str, Path]:
    """Name -> file of every mesh measured (the large ones written into ``folder``)."""
    import trimesh

    big = _large_mesh(folder)
    tm = trimesh.load(big, force="mesh", process=False)
    ascii_ply = folder / "bunny-x64-ascii.ply"
    ascii_ply.write_bytes(trimesh.exchange.ply.export_ply(tm, encoding="ascii"))
    obj = folder / "bunny-x64.obj"
    obj.write_text(
        trimesh.exchange.obj.export_obj(tm, include_normals=False, include_texture=False)
    )
    assert tm.vertex_normals.shape == tm.vertices.shape  # computed: the export writes them
    obj_n = folder / "bunny-x64-normals.obj"
    obj_n.write_text(
        trimesh.exchange.obj.export_obj(tm, include_normals=True, include_texture=False)
    )
    stl = folder / "bunny-x64.stl"
    stl.write_bytes(trimesh.exchange.stl.export_stl(tm))
    return {
        "bunny.obj": ROOT / "examples" / "bunny.obj",
        "teapot.obj": ROOT / "examples" / "teapot.obj",
        "bunny x64, binary PLY": big,
        "bunny x64, ASCII PLY": ascii_ply,
        "bunny x64, OBJ": obj,
        "bunny x64, OBJ with normals (f a//a)": obj_n,
        "bunny x64, binary STL": stl,
    }


def _timed_load(path: Path, reader: str) -> float:
    os.environ[READER_ENV] = reader
    t0 = time.perf_counter()
    load_meshes(path)
    return time.perf_counter() - t0


def _timed_process(path: Path, reader: str) -> float:
    env = dict(os.environ, **{READER_ENV: reader})
    code = f"import glshade; glshade.load_mesh({str(path)!r})"
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=ROOT)
    return time.perf_counter() - t0


def _rounds(fn, path: Path, rounds: int) -> dict[str, float]:
    got: dict[str, list[float]] = {r: [] for r in READERS}
    for k in range(rounds):
        for reader in READERS if k % 2 == 0 else READERS[::-1]:
            got[reader].append(fn(path, reader))
    return {r: statistics.median(v) for r, v in got.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=9, help="in-process rounds per file")
    ap.add_argument("--processes", type=int, default=7, help="whole-process rounds per file")
    args = ap.parse_args(argv)
    from glshade.meshes.lazy import import_trimesh

    import_trimesh()  # the parse column times the parse, not the import
    work = Path(tempfile.mkdtemp(prefix="glshade-mesh-read-"))
    saved = os.environ.get(READER_ENV)
    try:
        files = corpus(work)
        print(
            "| file | triangles | MB | native | parse, trimesh | parse, native | ratio "
            "| process, trimesh | process, native | ratio |"
        )
        print("| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
        for name, path in files.items():
            ext, data = _checked(path)
            os.environ.pop(READER_ENV, None)
            took = read_native(path, ext, data, Loader(path, current(None, None))) is not None
            faces = sum(len(m.faces) for m in load_meshes(path))
            parse = _rounds(_timed_load, path, args.repeats)
            proc = _rounds(_timed_process, path, args.processes)
            print(
                f"| {name} | {faces} | {path.stat().st_size / 1e6:.2f} "
                f"| {'yes' if took else 'declined'} "
                f"| {parse['trimesh'] * 1e3:.1f} ms | {parse['auto'] * 1e3:.1f} ms "
                f"| {parse['auto'] / parse['trimesh']:.2f} "
                f"| {proc['trimesh']:.2f} s | {proc['auto']:.2f} s "
                f"| {proc['auto'] / proc['trimesh']:.2f} |"
            )
    finally:
        if saved is None:
            os.environ.pop(READER_ENV, None)
        else:
            os.environ[READER_ENV] = saved
        shutil.rmtree(work, ignore_errors=True)
    print(
        f"\nmedians; parse: {args.repeats} in-process rounds (trimesh imported first), "
        f"process: {args.processes} fresh `python -c` processes, readers alternating"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
