"""Where a mesh goes in the scene: ``translate``, ``rotate``, ``scale`` or ``matrix`` (SPEC §7).

The three keys compose as T·R·S (scale first, then rotate, then translate) for column
vectors; ``matrix`` (4x4, rows as written in the scene file) replaces all three. Normals
transform by the inverse transpose of the linear part, and a mirroring matrix (negative
determinant) also reverses the faces so that the winding keeps pointing outwards.
Rotations come from pyrr (whose matrices act on row vectors, hence the transposes).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import pyrr

from glshade.errors import SceneError
from glshade.meshes.mesh import Mesh


def _numbers(where: str, value: object, n: int) -> np.ndarray:
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise SceneError(f"{where} = {value!r} must be a list of {n} numbers")
    a = list(value)
    if len(a) != n:
        raise SceneError(f"{where} = {a!r} must have {n} numbers, not {len(a)}")
    for i, x in enumerate(a):
        if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
            raise SceneError(f"{where}[{i}] = {x!r} must be a number")
        if not math.isfinite(float(x)):
            raise SceneError(f"{where}[{i}] = {x!r} must be finite")
    return np.asarray(a, dtype=np.float64)


def placement_matrix(
    translate: object = None,
    rotate: object = None,
    scale: object = None,
    matrix: object = None,
    where: str = "meshes",
) -> np.ndarray | None:
    """The 4x4 float64 model matrix of the placement keys, or None when none is given.

    Parameters
    ----------
    translate : [x, y, z], optional
    rotate : [ax, ay, az, degrees], optional
        Axis (any length > 0) and angle, right-handed.
    scale : s or [sx, sy, sz], optional
        Every factor > 0.
    matrix : 4x4 nested lists (rows), optional
        Exclusive with the other three; affine (last row 0, 0, 0, 1) and invertible.
    where : str
        The prefix of the keys in messages (``"meshes"`` gives ``meshes.scale``).
    """
    given = [
        k
        for k, v in (("translate", translate), ("rotate", rotate), ("scale", scale))
        if v is not None
    ]
    if matrix is not None:
        if given:
            raise SceneError(
                f"{where}.matrix cannot be combined with {', '.join(given)}; give either "
                "matrix or translate/rotate/scale"
            )
        if isinstance(matrix, (str, bytes)) or not isinstance(matrix, (Sequence, np.ndarray)):
            raise SceneError(f"{where}.matrix = {matrix!r} must be 4 rows of 4 numbers")
        rows = list(matrix)
        if len(rows) != 4:
            raise SceneError(f"{where}.matrix must have 4 rows, not {len(rows)}")
        m = np.stack([_numbers(f"{where}.matrix[{i}]", r, 4) for i, r in enumerate(rows)])
        if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise SceneError(
                f"{where}.matrix last row = {m[3].tolist()} must be [0, 0, 0, 1] "
                "(an affine transform)"
            )
        det = float(np.linalg.det(m[:3, :3]))
        size = float(np.abs(m[:3, :3]).max())
        if not abs(det) > 1e-12 * size**3:
            raise SceneError(
                f"{where}.matrix = {m.tolist()} is not invertible (determinant {det:g}); "
                "it would flatten the mesh"
            )
        return m
    if not given:
        return None
    out = np.eye(4)
    if scale is not None:
        if isinstance(scale, (int, float, np.integer, np.floating)) and not isinstance(scale, bool):
            s = _numbers(f"{where}.scale", [scale], 1).repeat(3)
            shown = f"{scale!r}"
        else:
            s = _numbers(f"{where}.scale", scale, 3)
            assert isinstance(scale, (Sequence, np.ndarray))  # _numbers refuses anything else
            shown = f"{list(scale)!r}"
        if not (s > 0.0).all():
            raise SceneError(
                f"{where}.scale = {shown} must be > 0 (use rotate to turn a mesh, "
                "matrix for a mirror)"
            )
        out = np.diag([*s, 1.0]) @ out
    if rotate is not None:
        r = _numbers(f"{where}.rotate", rotate, 4)
        axis = r[:3]
        length = float(np.linalg.norm(axis))
        if not length > 0.0:
            raise SceneError(
                f"{where}.rotate = {r.tolist()} has a zero axis; give [ax, ay, az, degrees]"
            )
        rot = np.eye(4)
        rot[:3, :3] = pyrr.matrix33.create_from_axis_rotation(axis / length, math.radians(r[3])).T
        out = rot @ out
    if translate is not None:
        t = np.eye(4)
        t[:3, 3] = _numbers(f"{where}.translate", translate, 3)
        out = t @ out
    return out


def place(mesh: Mesh, matrix: np.ndarray | None) -> Mesh:
    """``mesh`` moved by a 4x4 model matrix: positions by it, file normals by the inverse
    transpose of its linear part, faces reversed when it mirrors."""
    if matrix is None:
        return mesh
    linear = matrix[:3, :3]
    vertices = mesh.vertices @ linear.T + matrix[:3, 3]
    normals = mesh.normals
    if normals is not None:
        normals = normals @ np.linalg.inv(linear)  # rows n -> (M^-T n)^T
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = np.where(length > 0.0, normals / np.where(length > 0.0, length, 1.0), 0.0)
    faces = mesh.faces if np.linalg.det(linear) > 0.0 else mesh.faces[:, ::-1].copy()
    analytic: dict = {}  # the exact surface no longer matches unless moved with it; keep none
    return replace(mesh, vertices=vertices, faces=faces, normals=normals, analytic=analytic)
