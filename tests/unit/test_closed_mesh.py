"""glshade.geometry.closed: which meshes are closed and outward-wound (``cull = "auto"``'s
half of the question), against meshes whose answer is known by construction."""

from __future__ import annotations

import numpy as np
import pytest

from glshade import Mesh, builtin, load_mesh
from glshade.geometry.closed import _components, beyond_near, closed_outward, mesh_closed
from tests.helpers import EXAMPLES

# a tetrahedron wound counter-clockwise seen from outside (normals outward)
TETRA_V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def _outward_normals_agree(v, f):
    """The face normals point away from the centroid on average (independent check)."""
    t = v[f]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    return float(np.einsum("ij,ij->i", n, t.mean(axis=1) - v.mean(axis=0)).sum()) > 0


def test_the_tetrahedron_is_closed_and_outward():
    assert _outward_normals_agree(TETRA_V, TETRA_F)
    assert closed_outward(TETRA_V, TETRA_F)
    assert not closed_outward(TETRA_V, TETRA_F[:, ::-1])  # inside out


@pytest.mark.parametrize("name", ["sphere", "icosphere", "torus"])
def test_closed_builtins_and_their_mirror(name):
    m = builtin(name)
    assert closed_outward(m.vertices, m.faces)
    assert not closed_outward(m.vertices, m.faces[:, ::-1])


def test_real_meshes():
    bunny = load_mesh(EXAMPLES / "bunny.obj")  # the closed (hole-filled) bunny
    assert closed_outward(bunny.vertices, bunny.faces)
    teapot = load_mesh(EXAMPLES / "teapot.obj")  # open at the lid and spout
    assert not closed_outward(teapot.vertices, teapot.faces)


def test_a_hole_a_doubled_face_or_a_flipped_face_is_not_closed():
    m = builtin("sphere", segments=12, rings=7)
    v, f = m.vertices, m.faces
    assert closed_outward(v, f)
    assert not closed_outward(v, f[1:])  # one face removed: an open boundary
    assert not closed_outward(v, np.vstack([f, f[:1]]))  # a face twice
    flipped = f.copy()
    flipped[5] = flipped[5, ::-1]  # one face wound the other way
    assert not closed_outward(v, flipped)
    assert not closed_outward(v, f[:0])


def test_split_vertices_at_one_position_are_welded():
    # every corner its own vertex (as a file with per-corner normals or UV seams has it)
    v = TETRA_V[TETRA_F.ravel()]
    f = np.arange(len(v)).reshape(-1, 3)
    assert closed_outward(v, f)


def test_zero_area_faces_are_left_out():
    v = np.vstack([TETRA_V, TETRA_V[1:2]])  # vertex 4 sits on vertex 1
    f = np.vstack([TETRA_F, [[1, 4, 2]]])  # a face with two corners at one position
    assert closed_outward(v, f)


def test_every_piece_must_be_outward():
    far = TETRA_V + 5.0
    v = np.vstack([TETRA_V, far])
    both = np.vstack([TETRA_F, TETRA_F + 4])
    assert closed_outward(v, both)
    one_inverted = np.vstack([TETRA_F, TETRA_F[:, ::-1] + 4])
    assert not closed_outward(v, one_inverted)
    # the inverted piece is far smaller than the other: a total volume would hide it
    tiny = TETRA_V * 0.01 + 5.0
    v2 = np.vstack([TETRA_V * 10.0, tiny])
    assert not closed_outward(v2, np.vstack([TETRA_F, TETRA_F[:, ::-1] + 4]))


def test_a_sheet_of_two_coincident_layers():
    # a square as two layers of opposite winding: closed and of zero volume where the two
    # are cut along different diagonals (whichever side is seen, its front layer covers
    # the pixels of the culled one); with one diagonal shared by four faces, not manifold
    v = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    top = np.array([[0, 1, 2], [0, 2, 3]])
    other_cut = np.array([[0, 1, 3], [1, 2, 3]])
    assert closed_outward(v, np.vstack([top, other_cut[:, ::-1]]))
    assert not closed_outward(v, np.vstack([top, top[:, ::-1]]))
    assert not closed_outward(v, top)


def test_components_count_disjoint_cycles():
    # k cycles of different lengths, vertex labels shuffled: k pieces, each one label
    rng = np.random.default_rng(3)
    sizes = [3, 50, 7, 1000, 2]
    a, b, piece, start = [], [], [], 0
    for k, s in enumerate(sizes):
        ids = np.arange(start, start + s)
        a.append(ids)
        b.append(np.roll(ids, -1))
        piece += [k] * s
        start += s
    perm = rng.permutation(start)
    a, b = perm[np.concatenate(a)], perm[np.concatenate(b)]
    label = _components(start, a, b)
    truth = np.empty(start, dtype=int)
    truth[perm] = piece
    for k in range(len(sizes)):
        assert len(np.unique(label[truth == k])) == 1
    assert len(np.unique(label)) == len(sizes)


def test_mesh_closed_is_computed_once_per_mesh(monkeypatch):
    from glshade.geometry import closed

    m = builtin("torus")
    calls = []
    real = closed.closed_outward
    monkeypatch.setattr(closed, "closed_outward", lambda v, f: calls.append(1) or real(v, f))
    assert mesh_closed(m) and mesh_closed(m)
    assert len(calls) == 1


CUBE = Mesh(
    np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)]),
    np.array([[0, 7, 3]]),  # corners (-1,-1,-1), (1,1,1), (-1,1,1): the whole box used
    name="cube corners",
)


def _nearest_depth(mesh, eye, forward):
    with np.errstate(invalid="ignore", over="ignore"):
        return ((mesh.used_vertices - eye) @ forward).min()


@pytest.mark.parametrize(
    ("eye", "forward", "near", "expect"),
    [
        ((0.0, 0.0, 5.0), (0.0, 0.0, -1.0), 0.1, True),  # the nearest vertex at depth 4
        ((0.0, 0.0, 5.0), (0.0, 0.0, -1.0), 3.999, True),
        ((0.0, 0.0, 5.0), (0.0, 0.0, -1.0), 4.001, False),  # the near plane cuts it
        ((0.0, 0.0, 0.5), (0.0, 0.0, -1.0), 0.01, False),  # the eye within
        ((0.0, 0.0, -5.0), (0.0, 0.0, -1.0), 0.1, False),  # behind the eye
        ((1e300, 0.0, 0.0), (-1.0, 0.0, 0.0), 1.0, True),
        ((np.nan, 0.0, 0.0), (-1.0, 0.0, 0.0), 1.0, False),
    ],
)
def test_beyond_near_on_the_box_bound(eye, forward, near, expect):
    eye, forward = np.array(eye), np.array(forward)
    got = beyond_near(CUBE, eye, forward, near)
    assert got is expect
    assert got == bool(
        np.isfinite(_nearest_depth(CUBE, eye, forward) - near)
        and _nearest_depth(CUBE, eye, forward) > near
    )


def test_beyond_near_on_the_sphere_bound():
    # a sphere seen along a diagonal: its box's corner is nearer than any vertex, and a
    # near plane between the corner and the sphere is proved clear by the sphere bound
    s = builtin("sphere", segments=64, rings=33)
    forward = -np.ones(3) / np.sqrt(3.0)
    eye = -4.0 * forward
    nearest = _nearest_depth(s, eye, forward)
    corner = 4.0 - np.sqrt(3.0) * np.abs(s.vertices).max()
    assert corner < nearest - 0.5
    assert beyond_near(s, eye, forward, 0.5 * (corner + nearest))
    assert beyond_near(s, eye, forward, nearest - 0.01)
    assert not beyond_near(s, eye, forward, nearest + 0.01)
