"""Reproduce the paper's Figure 3: the 8-triangle zigzag, every method side by side.

    python examples/figure3.py [OUT.png]

Gouraud and Phong see a flat plane (every interior vertex normal is exactly (0, 0, 1));
Lee-Jen's biquadratic normal interpolation and Walia-Singh's biquadratic intensity
interpolation show the zigzag. The lower row is |difference| against lee-jen.
"""

import sys

import glshade
from glshade.tools.compare import compare
from glshade.tools.demo import figure3_scene


def main(out: str = "figure3.png") -> None:
    with glshade.Renderer() as r:
        res = compare(figure3_scene(), against="lee-jen", renderer=r)
    res.save(out)
    for method, s in res.stats.items():
        print(f"{method:12s} RMSE vs lee-jen {255 * s['rmse']:6.2f}/255")
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
