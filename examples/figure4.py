"""Reproduce the paper's Figure 4: the 136-triangle sphere (17 segments x 5 rings).

    python examples/figure4.py [OUT.png]

Every method beside the exact-normal reference, with |difference| heat maps (0..12/255).
"""

import sys

import glshade
from glshade.tools.compare import compare
from glshade.tools.demo import figure4_scene


def main(out: str = "figure4.png") -> None:
    scene = figure4_scene()
    assert len(scene.meshes[0].mesh.faces) == 136
    with glshade.Renderer() as r:
        res = compare(scene, against="reference", renderer=r, vmax=12 / 255)
    res.save(out)
    for method, s in res.stats.items():
        print(
            f"{method:12s} RMSE vs reference {255 * s['rmse']:6.2f}/255  "
            f"max {255 * s['max']:6.2f}/255"
        )
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
