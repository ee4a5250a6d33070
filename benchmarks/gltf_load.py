"""Load time of glTF files: a deep node chain and a 1M-triangle GLB.

    python benchmarks/gltf_load.py                      # depth 700, 1M triangles, 5 runs
    python benchmarks/gltf_load.py --depth 2000 --triangles 250000 --runs 3

Each file is written once into a temporary folder, then read ``--runs`` times with
:func:`glshade.meshes.load_meshes`; the median and the fastest wall-clock time are
printed. Only ``load_meshes`` is used, so the script runs against any glshade version
(``/path/to/other/.venv/bin/python benchmarks/gltf_load.py`` measures that checkout):

- **chain**: a ``.gltf`` (base64 buffer) of ``--depth`` nested nodes, each translating by
  0.01, with one quad at the bottom (the shape of exporters' rigs and CAD assemblies);
- **glb**: a ``.glb`` of a ``--triangles`` triangle grid with normals and texture
  coordinates, one node.
"""

from __future__ import annotations

import argparse
import base64
import json
import statistics
import struct
import tempfile
import time
from pathlib import Path

import numpy as np


def _chain(path: Path, depth: int) -> Path:
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], "<f4")
    idx = np.array([0, 1, 2, 0, 2, 3], "<u4")
    body = v.tobytes() + idx.tobytes()
    nodes = [{"children": [k + 1], "translation": [0.01, 0, 0]} for k in range(depth)]
    nodes.append({"mesh": 0})
    doc = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": 4,
                "type": "VEC3",
                "min": [-1, -1, 0],
                "max": [1, 1, 0],
            },
            {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 24},
        ],
        "buffers": [
            {
                "byteLength": len(body),
                "uri": "data:application/octet-stream;base64," + base64.b64encode(body).decode(),
            }
        ],
    }
    path.write_text(json.dumps(doc))
    return path


def _grid_glb(path: Path, triangles: int) -> Path:
    n = max(2, int(np.sqrt(triangles / 2.0)) + 1)  # n x n vertices, 2 (n-1)^2 triangles
    t = np.linspace(0.0, 1.0, n)
    u, w = np.meshgrid(t, t)
    pos = np.column_stack([u.ravel() * 2 - 1, w.ravel() * 2 - 1, 0.1 * np.sin(6 * u.ravel())])
    nrm = np.tile([0.0, 0.0, 1.0], (n * n, 1))
    uv = np.column_stack([u.ravel(), w.ravel()])
    k = np.arange(n - 1)
    a = (k[:, None] * n + k[None, :]).ravel()
    faces = np.concatenate(
        [np.column_stack([a, a + 1, a + n + 1]), np.column_stack([a, a + n + 1, a + n])]
    )
    blobs = [pos.astype("<f4").tobytes(), nrm.astype("<f4").tobytes(), uv.astype("<f4").tobytes()]
    blobs.append(faces.astype("<u4").tobytes())
    views, offset = [], 0
    for b in blobs:
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(b)})
        offset += len(b)
    body = b"".join(blobs)
    count = n * n
    doc = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [
            {
                "primitives": [
                    {"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3}
                ]
            }
        ],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": count,
                "type": "VEC3",
                "min": pos.min(0).tolist(),
                "max": pos.max(0).tolist(),
            },
            {"bufferView": 1, "componentType": 5126, "count": count, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": count, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5125, "count": faces.size, "type": "SCALAR"},
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": len(body)}],
    }
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    body += b"\0" * (-len(body) % 4)
    total = 12 + 8 + len(js) + 8 + len(body)
    with open(path, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, total))
        f.write(struct.pack("<II", len(js), 0x4E4F534A) + js)
        f.write(struct.pack("<II", len(body), 0x004E4942) + body)
    return path


def _time(path: Path, runs: int) -> tuple[float, float, int]:
    from glshade.meshes import load_meshes

    times, tris = [], 0
    for _ in range(runs):
        t0 = time.perf_counter()
        parts = load_meshes(path)
        times.append(time.perf_counter() - t0)
        tris = sum(len(p.faces) for p in parts)
    return statistics.median(times), min(times), tris


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--depth", type=int, default=700)
    p.add_argument("--triangles", type=int, default=1_000_000)
    p.add_argument("--runs", type=int, default=5)
    args = p.parse_args(argv)
    import glshade

    print(f"glshade {glshade.__version__} from {Path(glshade.__file__).parent}")
    with tempfile.TemporaryDirectory() as tmp:
        chain = _chain(Path(tmp) / "chain.gltf", args.depth)
        glb = _grid_glb(Path(tmp) / "grid.glb", args.triangles)
        for label, path in ((f"chain of {args.depth} nodes", chain), ("grid GLB", glb)):
            med, best, tris = _time(path, args.runs)
            size = path.stat().st_size / 2**20
            print(
                f"{label:24s} {tris:>9d} triangles {size:7.2f} MiB  "
                f"median {med * 1e3:9.1f} ms  best {best * 1e3:9.1f} ms  ({args.runs} runs)"
            )


if __name__ == "__main__":
    main()
