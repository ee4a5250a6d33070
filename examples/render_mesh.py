"""Render a real mesh file (default: the shipped Stanford bunny) with walia-singh and phong.

    python examples/render_mesh.py [MESH] [OUT_PREFIX]

Writes OUT_PREFIX-walia-singh.png, OUT_PREFIX-phong.png and prints what was compiled in.
"""

import sys
from pathlib import Path

import glshade
from glshade import Light, Material, RenderSettings, Scene, SceneMesh

HERE = Path(__file__).resolve().parent


def main(mesh_path: str = str(HERE / "bunny.obj"), prefix: str = "bunny") -> None:
    mesh = glshade.load_mesh(mesh_path)
    scene = Scene(
        meshes=(SceneMesh(mesh, material=Material(color=(0.75, 0.6, 0.45), shininess=25)),),
        lights=(
            Light(direction=(-1, -1.5, -1)),
            Light("point", position=(0.3, 0.3, 0.4), intensity=0.4),
        ),
        render=RenderSettings(size=(640, 480), samples=4),
    )
    with glshade.Renderer() as r:
        for method in ("walia-singh", "phong"):
            result = r.render(scene.with_render(method=method), explain=method == "walia-singh")
            out = f"{prefix}-{method}.png"
            result.save(out)
            print(f"wrote {out}")
            if method == "walia-singh":
                print(result.explain())


if __name__ == "__main__":
    main(*sys.argv[1:3])
