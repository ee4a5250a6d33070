"""A textured model through the real file path: the Utah teapot as OBJ + MTL + PNG.

    python examples/textured_teapot.py [OUT_DIR] [SIZE]

No textured model ships with the repository, so this one is made here: the shipped
teapot (examples/teapot.obj, public domain) gets generated texture coordinates — a planar
projection along z, u and v the x and y extents scaled to [0, 1] — and a generated
256 x 256 texture (a checkerboard over a colour gradient). They are written as
``teapot-textured.obj`` with ``mtllib``/``usemtl``, ``teapot-textured.mtl`` (``Kd``, ``Ks``,
``Ns``, ``map_Kd``) and ``teapot-textured.png`` into OUT_DIR, then read back with
:func:`glshade.load_meshes` like any file and rendered with walia-singh and phong: the
texture multiplies the material colour per pixel, the MTL's Ks and Ns give the highlight,
and ``--explain``'s text lists what the file held.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image

import glshade
from glshade import Light, RenderSettings, Scene, SceneMesh

HERE = Path(__file__).resolve().parent


def write_textured_teapot(folder: Path) -> Path:
    """Write the teapot OBJ with planar texture coordinates, its MTL and PNG; the OBJ path."""
    teapot = glshade.load_mesh(HERE / "teapot.obj")
    v, f = teapot.vertices, teapot.faces
    lo, hi = v.min(axis=0), v.max(axis=0)
    uv = (v[:, :2] - lo[:2]) / (hi[:2] - lo[:2])  # planar along z, in [0, 1]
    n = 256
    y, x = np.mgrid[0:n, 0:n] / n
    checker = ((np.floor(x * 8) + np.floor(y * 8)) % 2)[..., None]
    gradient = np.stack([0.9 - 0.5 * y, 0.35 + 0.5 * x, 0.3 + 0.6 * y * x], axis=-1)
    rgb = gradient * (0.55 + 0.45 * checker)
    folder.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.round(rgb * 255).astype(np.uint8)).save(folder / "teapot-textured.png")
    (folder / "teapot-textured.mtl").write_text(
        "newmtl glaze\nKd 1 1 1\nKs 0.6 0.6 0.6\nNs 60\nmap_Kd teapot-textured.png\n"
    )
    lines = ["mtllib teapot-textured.mtl", "usemtl glaze"]
    lines += [f"v {a:.9g} {b:.9g} {c:.9g}" for a, b, c in v]
    lines += [f"vt {a:.9g} {b:.9g}" for a, b in uv]
    lines += [f"f {a}/{a} {b}/{b} {c}/{c}" for a, b, c in f + 1]
    path = folder / "teapot-textured.obj"
    path.write_text("\n".join(lines) + "\n")
    return path


def main(out: str = "textured-teapot", size: str = "640") -> list[Path]:
    folder = Path(out)
    parts = glshade.load_meshes(write_textured_teapot(folder))
    scene = Scene(
        meshes=tuple(SceneMesh(p, crease_angle=60.0) for p in parts),
        lights=(Light(direction=(-1, -1.2, -1.5)), Light(direction=(1, -0.3, -0.5), intensity=0.3)),
        render=RenderSettings(size=(int(size), int(size) * 3 // 4), samples=4),
    )
    written = []
    with glshade.Renderer() as r:
        for method in ("walia-singh", "phong"):
            result = r.render(scene.with_render(method=method), explain=method == "walia-singh")
            path = folder / f"teapot-textured-{method}.png"
            result.save(path)
            written.append(path)
            print(f"wrote {path}")
            if method == "walia-singh":
                print(result.explain())
    return written


if __name__ == "__main__":
    main(*sys.argv[1:3])
