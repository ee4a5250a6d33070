"""Hypothesis strategies for random scenes, shared by the numpy and the GL property tests
(tests/unit/test_properties_numpy.py, tests/gpu/test_properties.py)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from glshade.meshes.mesh import Mesh
from glshade.scene.model import Camera, Light, Material, RenderSettings, Scene, SceneMesh

SIZE = (24, 24)

unit_floats = st.floats(-1.0, 1.0, allow_nan=False, width=64)


@st.composite
def heightfields(draw, max_cells: int = 5) -> Mesh:
    """A jittered (nx x ny)-cell grid z = f(x, y) in [-1, 1]^2, random diagonals."""
    nx, ny = draw(st.integers(1, max_cells)), draw(st.integers(1, max_cells))
    shape = (ny + 1, nx + 1)
    y, x = np.meshgrid(np.linspace(-1, 1, ny + 1), np.linspace(-1, 1, nx + 1), indexing="ij")
    jitter = draw(arrays(np.float64, shape + (2,), elements=st.floats(-0.3, 0.3)))
    x = x + jitter[..., 0] / nx
    y = y + jitter[..., 1] / ny
    z = draw(arrays(np.float64, shape, elements=st.floats(-0.6, 0.6)))
    v = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    a = (i * (nx + 1) + j).ravel()
    b, c, d = a + 1, a + nx + 1, a + nx + 2
    flip = draw(arrays(bool, a.shape))
    t1 = np.where(flip[:, None], np.stack([a, b, c], 1), np.stack([a, b, d], 1))
    t2 = np.where(flip[:, None], np.stack([b, d, c], 1), np.stack([a, d, c], 1))
    return Mesh(v, np.concatenate([t1, t2]), name="heightfield")


@st.composite
def soups(draw) -> Mesh:
    """A few random vertices and faces on them: degenerate, repeated, non-manifold,
    inconsistently wound faces all allowed."""
    n = draw(st.integers(3, 8))
    v = draw(arrays(np.float64, (n, 3), elements=unit_floats))
    m = draw(st.integers(1, 10))
    f = draw(arrays(np.int64, (m, 3), elements=st.integers(0, n - 1)))
    return Mesh(v, f, name="soup")


@st.composite
def generic_heightfields(draw) -> Mesh:
    """A heightfield with generic (seeded random) heights: no exactly flat patches, so no
    exact ties of the terminator (see :func:`terminator_margin`)."""
    nx, ny = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    y, x = np.meshgrid(np.linspace(-1, 1, ny + 1), np.linspace(-1, 1, nx + 1), indexing="ij")
    x = x + rng.uniform(-0.3, 0.3, x.shape) / nx
    y = y + rng.uniform(-0.3, 0.3, y.shape) / ny
    z = rng.uniform(-0.6, 0.6, x.shape)
    v = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    a = (i * (nx + 1) + j).ravel()
    b, c, d = a + 1, a + nx + 1, a + nx + 2
    return Mesh(v, np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)]))


meshes = st.one_of(heightfields(), soups())
colors = st.tuples(*[st.floats(0.0, 1.0)] * 3)
directions = st.tuples(*[unit_floats] * 3).filter(lambda d: np.linalg.norm(d) > 1e-3)
directional = st.builds(
    Light, st.just("directional"), direction=directions, color=colors,
    intensity=st.floats(0.0, 2.0),
)  # fmt: skip
point = st.builds(
    Light, st.just("point"), position=st.tuples(*[st.floats(-3.0, 3.0)] * 3), color=colors,
    intensity=st.floats(0.0, 2.0),
)  # fmt: skip
lights = st.lists(st.one_of(directional, point), min_size=0, max_size=3).map(tuple)
shininess = st.one_of(st.sampled_from([1.0, 5.0, 40.0, 1000.0, 10000.0]), st.floats(0.5, 1e4))
materials = st.builds(
    Material, color=colors, ambient=st.floats(0.0, 1.0), diffuse=st.floats(0.0, 1.0),
    specular=st.floats(0.0, 1.0), shininess=shininess, specular_color=colors,
)  # fmt: skip
cameras = st.one_of(
    st.none(),
    st.builds(
        Camera, st.just("orthographic"), eye=st.just((0.2, -0.3, 5.0)), target=st.just((0, 0, 0)),
        height=st.floats(1.0, 4.0),
    ),
    st.builds(
        Camera, st.just("perspective"), eye=st.tuples(unit_floats, unit_floats,
        st.floats(2.0, 5.0)), target=st.just((0, 0, 0)), fov=st.floats(20.0, 90.0),
    ),
)  # fmt: skip


@st.composite
def scenes(draw, mesh_strategy=meshes, method=None) -> Scene:
    bary = draw(st.sampled_from(["perspective", "screen"]))
    render = RenderSettings(method=method or "walia-singh", size=SIZE, samples=0, barycentrics=bary)
    mesh = draw(mesh_strategy)
    # screen barycentrics only with the auto-framed camera, which clips no triangle (gouraud
    # would hit the Mesa bug of
    # test_screen_barycentrics_on_triangles_clipped_by_the_frustum)
    camera = None if bary == "screen" else draw(cameras)
    return Scene((SceneMesh(mesh, material=draw(materials)),), draw(lights), camera, render)
