"""Helpers several test modules share: the command line as a subprocess, its one-line
refusals, a vertex-coloured PLY ball, and the lighting model's bounds.

``tests/conftest.py`` sits in this folder and pytest's default "prepend" import mode (no
``__init__.py``) puts the folder of a rootdir conftest on ``sys.path``, so a test module in
any layer (``tests/unit``, ``tests/gpu``, ``tests/cli``, ``tests/docs``) imports it as
``helpers``.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
"""The repository's root folder."""
EXAMPLES = ROOT / "examples"
"""The sample meshes and scripts that ship with the repository."""


def cli(*args, env=None, timeout=120, shell_suffix=None, **kw) -> subprocess.CompletedProcess:
    """Run ``python -m glshade ARGS`` (fails the test, not hangs, past ``timeout``).

    With ``shell_suffix`` (e.g. ``"2>&-"``) it runs through ``sh`` with that redirection;
    ``env`` is added to the current environment; ``kw`` goes to :func:`subprocess.run`.
    """
    argv = [sys.executable, "-m", "glshade", *map(str, args)]
    if shell_suffix is not None:
        argv = ["sh", "-c", "exec " + " ".join(map(shlex.quote, argv)) + " " + shell_suffix]
    return subprocess.run(
        argv,
        capture_output=True,
        text=True,
        errors="surrogateescape",
        timeout=timeout,
        env={**os.environ, **(env or {})},
        **kw,
    )


def one_error_line(p: subprocess.CompletedProcess, *words: str) -> str:
    """Exit 2, no traceback, stderr exactly one ``glshade: error:`` line containing ``words``."""
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr, p.stderr
    assert len(lines) == 1 and lines[0].startswith("glshade: error: "), p.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def vertex_coloured_ball(folder: Path) -> tuple[Path, np.ndarray]:
    """Write ``folder/ball.ply``: a level-2 icosphere coloured by direction.

    Returns
    -------
    path : Path
        The PLY file.
    rgb : (n, 3) uint8
        The sRGB-encoded vertex colours written, ``|vertex| * 255``.
    """
    import trimesh  # only the tests that write a ball pay for importing it

    ball = trimesh.creation.icosphere(subdivisions=2)
    rgb = (np.abs(ball.vertices) * 255).astype(np.uint8)  # colour by direction
    ball.visual.vertex_colors = np.column_stack([rgb, np.full(len(rgb), 255, np.uint8)])
    path = Path(folder) / "ball.ply"
    ball.export(path)
    return path, rgb


def lighting_bounds(scene) -> tuple[np.ndarray, np.ndarray]:
    """(3,) lower and upper per-channel bound of I for a one-mesh scene (SPEC §3):
    ``Cm ka <= I <= Cm ka + sum_l Il (kd Cm + ks Cs)``, Il = colour x intensity."""
    mat = scene.meshes[0].material
    cm, cs = np.asarray(mat.color), np.asarray(mat.specular_color)
    lo = cm * mat.ambient
    hi = lo + sum(
        (np.asarray(li.color) * li.intensity * (mat.diffuse * cm + mat.specular * cs)
         for li in scene.lights),
        np.zeros(3),
    )  # fmt: skip
    return lo, hi


def assert_finite_and_bounded(scene, color: np.ndarray, covered: np.ndarray) -> None:
    """Finite everywhere, the background where uncovered, alpha 1 and within
    :func:`lighting_bounds` where covered (``samples = 0``: every covered pixel is one
    surface sample)."""
    assert np.isfinite(color).all()
    bg = np.asarray(scene.render.background, dtype=np.float32)
    np.testing.assert_array_equal(color[~covered], np.broadcast_to(bg, color[~covered].shape))
    np.testing.assert_array_equal(color[covered, 3], 1.0)
    lo, hi = lighting_bounds(scene)
    rgb = color[covered, :3].astype(np.float64)
    slack = 1e-6 * (1.0 + hi)  # float32 rounding
    assert (rgb >= lo - slack).all(), (rgb.min(axis=0), lo)
    assert (rgb <= hi + slack).all(), (rgb.max(axis=0), hi)


#: phong's GLSL, for methods the tests register at run time (the scratch_method fixture)
PHONG_GLSL = """
smooth VARYING vec3 v_n;
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_n = in_normal * W; }
#elif defined FRAGMENT_SHADER
vec3 method_shade(vec3 b, vec3 p, float inv_w) {
    return shade_normal(normalize(v_n), p);
}
#endif
"""


#: the test plugin's tests: an image module the inner runs import
IMAGES = """
import numpy as np

def ramp(shift=0.0):
    rgba = np.ones((8, 10, 4), dtype=np.float32)
    rgba[..., 0] = np.linspace(0.0, 1.0, 10)[None, :]
    rgba[2, 3, 1] = 1.0 - shift
    return rgba
"""


def ramp(shift=0.0):
    """The ramp of :data:`IMAGES`, in this process."""
    ns: dict = {}
    exec(IMAGES, ns)
    return ns["ramp"](shift)


#: a closed tetrahedron, and a scene file in inline tables, for the batch's inputs
TETRA = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
SCENE = """
render = { method = "gouraud", size = [24, 16], samples = 0 }
camera = { projection = "orthographic", eye = [0, 0, 5], height = 3 }
meshes = [{ builtin = "torus", segments = 12, rings = 6 }]
"""  # inline tables: the same tables as [render], [camera] and [[meshes]] written out


# -- the camera, lights and material the methods' GPU tests share --------------------------

from glshade import Camera, Light, Material  # noqa: E402  (numpy only: no GL)

ORTHO = Camera("orthographic", eye=(0.4, 0.3, 4.0), height=2.4)
PERSP = Camera("perspective", eye=(0.4, 0.3, 4.0), fov=38)
#: a directional light and a coloured point light
LIGHTS = (
    Light(direction=(-1, -0.8, -2)),
    Light("point", position=(2, 2, 3), color=(0.6, 0.5, 0.4), intensity=0.9),
)
SHINY = Material(color=(0.8, 0.5, 0.3), ambient=0.1, diffuse=0.7, specular=0.5, shininess=16)
