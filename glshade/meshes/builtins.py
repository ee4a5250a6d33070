"""Builtin meshes: the paper's zigzag (Figure 3) and sphere (Figure 4), and analytic shapes.

Every builtin returns a :class:`~glshade.meshes.mesh.Mesh` whose triangles are wound
counter-clockwise seen from outside (from +z for the open sheets), built with vectorized
numpy. The analytic ones carry an ``analytic`` dict describing the exact surface:

- sphere, icosphere: ``{"kind": "sphere", "center": (0.0, 0.0, 0.0), "radius": r}``
- torus: ``{"kind": "torus", "center": (0.0, 0.0, 0.0), "axis": (0.0, 1.0, 0.0),
  "major": R, "minor": r}``
- wave: ``{"kind": "wave", "amplitude": a, "frequency": k}`` for ``z = a sin(kx) sin(ky)``

The zigzag is piecewise planar and has no analytic surface (its ``analytic`` is empty).

Conventions: y is up. The sphere's poles lie on the y axis, so the default camera (on +z,
looking down -z) sees the equator; the torus's axis is y, so its ring lies in the x-z plane.
Parameters are checked and a bad one raises :class:`~glshade.errors.SceneError` naming the
mesh, the parameter, its value and what is allowed.
"""

from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Callable

import numpy as np

from glshade.errors import SceneError
from glshade.meshes.mesh import Mesh

# Upper bounds on the counts keep a typo (``segments = 170000``) from allocating gigabytes.
_MAX_SEGMENTS = 4096
_MAX_RESOLUTION = 2048
_MAX_LEVEL = 7


def _whole(mesh: str, name: str, value: object, lo: int, hi: int) -> int:
    """``value`` as an int in ``[lo, hi]``, or SceneError."""
    x = float(value) if isinstance(value, numbers.Real) and not isinstance(value, bool) else None
    if x is None or not (math.isfinite(x) and x.is_integer() and lo <= x <= hi):
        raise SceneError(
            f"{mesh}: {name} = {value!r} must be a whole number >= {lo} (and at most {hi})"
        )
    return int(x)


def _real(mesh: str, name: str, value: object, positive: bool = False) -> float:
    """``value`` as a finite float (``> 0`` when ``positive``), or SceneError."""
    x = float(value) if isinstance(value, numbers.Real) and not isinstance(value, bool) else None
    if x is None or not math.isfinite(x) or (positive and not x > 0):
        what = "a finite number > 0" if positive else "a finite number"
        raise SceneError(f"{mesh}: {name} = {value!r} must be {what}")
    return x


def _grid_faces(rows: int, cols: int, wrap_rows: bool, wrap_cols: bool) -> np.ndarray:
    """Two triangles per cell of a ``rows x cols`` vertex grid indexed ``r * cols + c``.

    Returns
    -------
    faces : (k, 3) int64
        For cell corners a = (r, c), b = (r, c+1), c' = (r+1, c+1), d = (r+1, c) the
        triangles (a, b, c') and (a, c', d): counter-clockwise when the column index runs
        along the first tangent and the row index along the second. With ``wrap_*`` the
        last row/column connects back to the first (closed surfaces share seam vertices).
    """
    nr = rows if wrap_rows else rows - 1
    nc = cols if wrap_cols else cols - 1
    rg, cg = np.meshgrid(np.arange(nr), np.arange(nc), indexing="ij")
    r, c = rg.ravel(), cg.ravel()
    r1 = (r + 1) % rows
    c1 = (c + 1) % cols
    a, b, cc, d = r * cols + c, r * cols + c1, r1 * cols + c1, r1 * cols + c
    tri = np.stack([np.stack([a, b, cc], axis=1), np.stack([a, cc, d], axis=1)], axis=1)
    return tri.reshape(-1, 3).astype(np.int64)


def zigzag() -> Mesh:
    """The paper's Figure 3: four planar quads folded in a zigzag, eight triangles.

    Vertices at x = -2, -1, 0, 1, 2 on the rows y = -1 (indices 0..4) and y = 1 (indices
    5..9), with z = -0.5, 0.5, -0.5, 0.5, -0.5 by column. Quad k spans columns k and k+1;
    its diagonal runs from (x_k, -1) to (x_k+1, 1) for even k and from (x_k, 1) to
    (x_k+1, -1) for odd k. Each interior vertex then belongs to as many triangles of the
    quad on its left as of the quad on its right, so the mean of the unit face normals
    around it is exactly (0, 0, 1): Gouraud and Phong shade the zigzag like a flat plane.
    All triangles are counter-clockwise seen from +z (face normals have z > 0).

    Returns
    -------
    Mesh
        10 vertices, 8 faces, ``name = "zigzag"``, empty ``analytic``.
    """
    x = np.arange(5, dtype=np.float64) - 2.0
    z = np.where(np.arange(5) % 2 == 0, -0.5, 0.5)
    bottom = np.stack([x, np.full(5, -1.0), z], axis=1)
    top = np.stack([x, np.full(5, 1.0), z], axis=1)
    vertices = np.concatenate([bottom, top])
    k = np.arange(4)
    b0, b1, t0, t1 = k, k + 1, k + 5, k + 6
    # even quads: diagonal b0-t1; odd quads: diagonal t0-b1
    even = np.stack([np.stack([b0, b1, t1], 1), np.stack([b0, t1, t0], 1)], axis=1)
    odd = np.stack([np.stack([b0, b1, t0], 1), np.stack([b1, t1, t0], 1)], axis=1)
    faces = np.where((k % 2 == 0)[:, None, None], even, odd).reshape(-1, 3)
    return Mesh(vertices, faces, name="zigzag")


def sphere(segments: int = 17, rings: int = 5, radius: float = 1.0) -> Mesh:
    """A UV sphere centred at the origin with its poles on the y axis.

    Parameters
    ----------
    segments : int
        Vertices around each latitude ring (longitude steps), >= 3.
    rings : int
        Latitude bands from pole to pole, >= 2. The two cap bands have ``segments``
        triangles each and the ``rings - 2`` others ``2 * segments``; the default 17 x 5
        is the paper's 136-triangle sphere of Figure 4.
    radius : float
        > 0. Every vertex lies at this distance from the origin.

    Returns
    -------
    Mesh
        ``2 + (rings - 1) * segments`` vertices, ``2 * segments * (rings - 1)`` faces wound
        counter-clockwise seen from outside; ``analytic = {"kind": "sphere", "center":
        (0.0, 0.0, 0.0), "radius": radius}``. Longitude 0 faces +z.
    """
    segments = _whole("sphere", "segments", segments, 3, _MAX_SEGMENTS)
    rings = _whole("sphere", "rings", rings, 2, _MAX_SEGMENTS)
    radius = _real("sphere", "radius", radius, positive=True)

    phi = np.pi * np.arange(1, rings) / rings  # polar angle from +y of each inner ring
    theta = 2.0 * np.pi * np.arange(segments) / segments
    sp, cp = np.sin(phi)[:, None], np.cos(phi)[:, None]
    ring = np.stack(
        np.broadcast_arrays(sp * np.sin(theta), cp, sp * np.cos(theta)), axis=-1
    ).reshape(-1, 3)
    vertices = radius * np.concatenate([[[0.0, 1.0, 0.0]], ring, [[0.0, -1.0, 0.0]]])

    south = len(vertices) - 1
    i = np.arange(segments)
    i1 = (i + 1) % segments
    first, last = 1, 1 + (rings - 2) * segments  # start index of the first and last ring
    top = np.stack([np.zeros_like(i), first + i, first + i1], axis=1)
    bottom = np.stack([last + i1, last + i, np.full_like(i, south)], axis=1)
    # bands between inner rings: grid rows = rings (descending y), columns = longitude;
    # (a, b, c', d) with b = next longitude and d = next ring down is clockwise from
    # outside, so the grid triangles are reversed.
    band = _grid_faces(rings - 1, segments, wrap_rows=False, wrap_cols=True)[:, ::-1] + first
    faces = np.concatenate([top, band, bottom]).astype(np.int64)
    analytic = {"kind": "sphere", "center": (0.0, 0.0, 0.0), "radius": radius}
    return Mesh(vertices, faces, name="sphere", analytic=analytic)


def icosphere(level: int = 2, radius: float = 1.0) -> Mesh:
    """A subdivided icosahedron projected onto the sphere (``trimesh.creation.icosphere``).

    Parameters
    ----------
    level : int
        Subdivisions, 0..7; the mesh has ``20 * 4**level`` faces.
    radius : float
        > 0.

    Returns
    -------
    Mesh
        Faces wound counter-clockwise seen from outside; ``analytic = {"kind": "sphere",
        "center": (0.0, 0.0, 0.0), "radius": radius}``.
    """
    level = _whole("icosphere", "level", level, 0, _MAX_LEVEL)
    radius = _real("icosphere", "radius", radius, positive=True)
    from glshade.meshes.lazy import import_trimesh

    creation = import_trimesh("trimesh.creation")  # only here: it brings scipy, networkx
    ico = creation.icosphere(subdivisions=level, radius=radius)
    vertices = np.array(ico.vertices, dtype=np.float64)
    # project again so every vertex is at ``radius`` to rounding, whatever trimesh did
    vertices *= radius / np.linalg.norm(vertices, axis=1, keepdims=True)
    analytic = {"kind": "sphere", "center": (0.0, 0.0, 0.0), "radius": radius}
    return Mesh(vertices, np.array(ico.faces, dtype=np.int64), name="icosphere", analytic=analytic)


def torus(major: float = 1.0, minor: float = 0.35, segments: int = 48, rings: int = 24) -> Mesh:
    """A ring torus around the y axis, centred at the origin (the ring lies in the x-z plane).

    The vertex at major angle u and minor angle v is
    ``((major + minor cos v) cos u, minor sin v, (major + minor cos v) sin u)``; it satisfies
    ``(sqrt(x² + z²) - major)² + y² = minor²``. Seam vertices are shared, so the mesh is
    closed.

    Parameters
    ----------
    major : float
        Distance from the axis to the centre of the tube, > 0.
    minor : float
        Tube radius, ``0 < minor < major`` (a ring torus; larger would self-intersect).
    segments : int
        Steps around the axis (major angle), >= 3.
    rings : int
        Steps around the tube (minor angle), >= 3.

    Returns
    -------
    Mesh
        ``segments * rings`` vertices, ``2 * segments * rings`` faces wound counter-clockwise
        seen from outside; ``analytic = {"kind": "torus", "center": (0.0, 0.0, 0.0),
        "axis": (0.0, 1.0, 0.0), "major": major, "minor": minor}``.
    """
    major = _real("torus", "major", major, positive=True)
    minor = _real("torus", "minor", minor, positive=True)
    if not minor < major:
        raise SceneError(
            f"torus: minor = {minor!r} must be smaller than major = {major!r} "
            "(a larger tube would intersect itself)"
        )
    segments = _whole("torus", "segments", segments, 3, _MAX_SEGMENTS)
    rings = _whole("torus", "rings", rings, 3, _MAX_SEGMENTS)

    u = 2.0 * np.pi * np.arange(segments) / segments
    v = 2.0 * np.pi * np.arange(rings) / rings
    rho = major + minor * np.cos(v)[None, :]  # distance from the axis, (1, rings)
    x = rho * np.cos(u)[:, None]
    z = rho * np.sin(u)[:, None]
    y = np.broadcast_to(minor * np.sin(v)[None, :], x.shape)
    vertices = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    # grid rows = major angle u, columns = minor angle v: (b = next v, d = next u) is
    # counter-clockwise seen from outside.
    faces = _grid_faces(segments, rings, wrap_rows=True, wrap_cols=True)
    analytic = {
        "kind": "torus",
        "center": (0.0, 0.0, 0.0),
        "axis": (0.0, 1.0, 0.0),
        "major": major,
        "minor": minor,
    }
    return Mesh(vertices, faces, name="torus", analytic=analytic)


def wave(
    amplitude: float = 0.25, frequency: float = 3.0, size: float = 2.0, resolution: int = 16
) -> Mesh:
    """The height field ``z = amplitude * sin(frequency x) * sin(frequency y)``.

    Full of inflections: the case where the adaptive midpoint rule picks the quadratic
    (serpentine) edges.

    Parameters
    ----------
    amplitude : float
        Any finite number (0 gives a flat sheet).
    frequency : float
        Any finite number, in radians per world unit.
    size : float
        Side of the square ``[-size/2, size/2]²`` in x and y, > 0.
    resolution : int
        Cells per side, 1..2048.

    Returns
    -------
    Mesh
        ``(resolution + 1)**2`` vertices, index ``iy * (resolution + 1) + ix`` with x and y
        increasing with ``ix`` and ``iy``; ``2 * resolution**2`` faces, counter-clockwise
        seen from +z. ``analytic = {"kind": "wave", "amplitude": a, "frequency": k}``.
    """
    amplitude = _real("wave", "amplitude", amplitude)
    frequency = _real("wave", "frequency", frequency)
    size = _real("wave", "size", size, positive=True)
    resolution = _whole("wave", "resolution", resolution, 1, _MAX_RESOLUTION)

    t = np.linspace(-size / 2.0, size / 2.0, resolution + 1)
    y, x = np.meshgrid(t, t, indexing="ij")
    z = amplitude * np.sin(frequency * x) * np.sin(frequency * y)
    vertices = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    faces = _grid_faces(resolution + 1, resolution + 1, wrap_rows=False, wrap_cols=False)
    analytic = {"kind": "wave", "amplitude": amplitude, "frequency": frequency}
    return Mesh(vertices, faces, name="wave", analytic=analytic)


BUILTINS: dict[str, Callable[..., Mesh]] = {
    "zigzag": zigzag,
    "sphere": sphere,
    "icosphere": icosphere,
    "torus": torus,
    "wave": wave,
}
"""Builtin mesh name -> the function that builds it."""


def _lookup(name: object) -> Callable[..., Mesh]:
    if not isinstance(name, str) or name not in BUILTINS:
        raise SceneError(
            f"builtin = {name!r} is not a builtin mesh; choose one of {', '.join(BUILTINS)}"
        )
    return BUILTINS[name]


def builtin_parameters(name: str) -> dict[str, object]:
    """The parameters a builtin mesh takes, with their defaults.

    Parameters
    ----------
    name : str
        A key of :data:`BUILTINS`.

    Returns
    -------
    dict
        Parameter name -> default value, in signature order (empty for ``zigzag``).

    Raises
    ------
    SceneError
        ``name`` is not a builtin.
    """
    params = inspect.signature(_lookup(name)).parameters.values()
    return {p.name: p.default for p in params}


def builtin(name: str, **params: object) -> Mesh:
    """Build the builtin mesh ``name`` with ``params``.

    Parameters
    ----------
    name : str
        A key of :data:`BUILTINS`: zigzag, sphere, icosphere, torus, wave.
    **params
        That builtin's parameters (see :func:`builtin_parameters`).

    Returns
    -------
    Mesh
        ``vertices`` (n, 3) float64 and ``faces`` (m, 3) int64, wound counter-clockwise seen
        from outside; the analytic builtins carry their exact surface in ``analytic``, which
        the ``reference`` method shades with.

    Raises
    ------
    SceneError
        Unknown name, unknown parameter (the message lists the allowed ones) or a bad value.

    Examples
    --------
    >>> import glshade
    >>> sphere = glshade.builtin("sphere", segments=17, rings=5)  # the paper's Figure 4
    >>> sphere.vertices.shape, sphere.faces.shape
    ((70, 3), (136, 3))
    >>> sphere.analytic["kind"], glshade.builtin("zigzag").faces.shape
    ('sphere', (8, 3))
    >>> glshade.builtin("sphere", size=2)
    Traceback (most recent call last):
    ...
    glshade.errors.SceneError: sphere: unknown parameter size; allowed: segments, rings, radius
    """
    func = _lookup(name)
    allowed = builtin_parameters(name)
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        options = ", ".join(allowed) if allowed else "none"
        raise SceneError(
            f"{name}: unknown parameter{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(unknown)}; allowed: {options}"
        )
    return func(**params)
