"""Shadow maps planned in numpy: which lights get one, and each map's view-projection.

A light with ``shadows = true`` gets a map only where something in the scene can occlude
what it lights. The rule (:func:`can_occlude`): a scene of one closed convex mesh cannot
shadow itself beyond its terminator, where N·L already darkens it, so it makes no map;
any other scene (two meshes or more, an open mesh, a concave one) does. Convexity is
trimesh's ``is_convex`` (watertight, consistently wound, every edge convex), done once per
plan.

The matrices are in the shader's frame, ``(p - offset) / scale`` (as the positions go
up), so they multiply ``in_position`` directly:

- a **directional** light: orthographic along the light, fitted to the scene's bounding
  box (its eight corners seen from the light, square texels, a few texels of margin);
- a **spot** light: perspective from its position along its axis, the field of view its
  cone (``2 × outer_angle``); a cone wider than :data:`MAX_SPOT_ANGLE` takes a point
  light's six faces instead, as a perspective map that wide wastes its texels;
- a **point** light: six 90° faces (+x, -x, +y, -y, +z, -z) in one atlas 3 × 2 faces
  wide; each face's frustum is widened so that a few texels of margin lie past its edge
  and the filter never reads the neighbouring face (:data:`FACE_MARGIN`).

``texel`` is what the shader's normal offset scales with: a directional map's texel in
frame units, a perspective one's per unit of distance from the light.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: Widest spot cone (half-angle, degrees) drawn as one perspective map.
MAX_SPOT_ANGLE = 60.0
#: Texels of margin past each cube face's edge (the filter reaches 1.5).
FACE_MARGIN = 3
#: The six cube faces: (forward, up), in the shader's face order.
FACES = (
    ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ((0.0, 1.0, 0.0), (0.0, 0.0, -1.0)),
    ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0)),
)


@dataclass(frozen=True)
class ShadowMap:
    """One light's shadow map, as planned.

    Attributes
    ----------
    light : int
        The light's index in the shader's order (directional, point, spot).
    kind : {"orthographic", "perspective", "cube"}
    views : (k, 4, 4) float64
        View-projection of each face in the shader's frame (k = 1, or 6 for a cube).
    size : int
        Texels along a face's side.
    texel : float
        A texel in frame units (orthographic), or per unit of distance (perspective).
    source : (4,) float64
        Towards the light: ``(L, 0)`` for a directional light (unit, from the surface),
        ``(position, 1)`` in the frame for a point or spot light.
    """

    light: int
    kind: str
    views: np.ndarray
    size: int
    texel: float
    source: np.ndarray

    @property
    def atlas(self) -> tuple[int, int]:
        """(width, height) of the depth texture: one face, or 3 × 2 faces."""
        return (3 * self.size, 2 * self.size) if self.kind == "cube" else (self.size, self.size)


@dataclass(frozen=True)
class ShadowDecision:
    """Whether light ``light`` (shader order) gets a map, and why or why not."""

    light: int
    made: bool
    reason: str
    map: ShadowMap | None = None


def is_closed_convex(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """Whether a mesh (vertices (n, 3) float64, faces (m, 3) int) is closed and convex
    (trimesh's ``is_convex``: watertight, consistently wound, no reflex edge), once its
    vertices are merged by position."""
    import trimesh

    if len(faces) < 4:
        return False
    mesh = trimesh.Trimesh(np.asarray(vertices), np.asarray(faces), process=True)
    return bool(mesh.is_watertight and mesh.is_convex)


def can_occlude(meshes: Sequence[tuple[np.ndarray, np.ndarray]]) -> tuple[bool, str]:
    """Whether anything in a scene of ``meshes`` ((vertices, faces) each, world) can
    shadow what a light lights, and the reason in words."""
    if len(meshes) > 1:
        return True, f"{len(meshes)} meshes can shadow one another"
    vertices, faces = meshes[0]
    if is_closed_convex(vertices, faces):
        return False, (
            "the scene is one closed convex mesh, which cannot shadow itself beyond its "
            "terminator (N·L already darkens it)"
        )
    return True, "the mesh is open or concave: it can shadow itself"


def look_at(eye: np.ndarray, forward: np.ndarray, up: np.ndarray) -> np.ndarray:
    """(4, 4) float64 view matrix looking from ``eye`` along unit ``forward``."""
    f = forward / np.linalg.norm(forward)
    s = np.cross(f, up)
    if np.linalg.norm(s) < 1e-6:  # up along the axis: any other up
        s = np.cross(f, (1.0, 0.0, 0.0) if abs(f[0]) < 0.9 else (0.0, 0.0, 1.0))
    s = s / np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def _ortho(x0: float, x1: float, y0: float, y1: float, n: float, f: float) -> np.ndarray:
    m = np.eye(4)
    m[0, 0], m[1, 1], m[2, 2] = 2 / (x1 - x0), 2 / (y1 - y0), -2 / (f - n)
    m[:3, 3] = -(x1 + x0) / (x1 - x0), -(y1 + y0) / (y1 - y0), -(f + n) / (f - n)
    return m


def _perspective(tan_half: float, n: float, f: float) -> np.ndarray:
    m = np.zeros((4, 4))
    m[0, 0] = m[1, 1] = 1.0 / tan_half
    m[2, 2], m[2, 3] = -(f + n) / (f - n), -2 * f * n / (f - n)
    m[3, 2] = -1.0
    return m


def _corners(bounds: np.ndarray) -> np.ndarray:
    """(8, 3) float64 corners of a (2, 3) box."""
    idx = np.array([[i >> k & 1 for k in range(3)] for i in range(8)])
    return np.where(idx == 1, bounds[1], bounds[0])


def _range(light_pos: np.ndarray, corners: np.ndarray, bounds: np.ndarray) -> tuple[float, float]:
    """Near and far of a perspective map from ``light_pos``: the box's farthest corner,
    and its nearest point (a thousandth of far where the light is inside the box)."""
    far = float(np.linalg.norm(corners - light_pos, axis=1).max()) * 1.01
    nearest = np.clip(light_pos, bounds[0], bounds[1])
    near = max(far * 1e-3, 0.9 * float(np.linalg.norm(nearest - light_pos)))
    return near, far


def directional_map(index: int, to_light: np.ndarray, bounds: np.ndarray, size: int) -> ShadowMap:
    """The orthographic map of a directional light with unit ``to_light`` (3,) fitted to
    ``bounds`` (2, 3) (frame units)."""
    corners = _corners(bounds)
    centre = bounds.mean(axis=0)
    radius = float(np.linalg.norm(bounds[1] - bounds[0])) / 2 + 1e-9
    view = look_at(centre + to_light * 2 * radius, -to_light, np.array([0.0, 1.0, 0.0]))
    v = corners @ view[:3, :3].T + view[:3, 3]
    lo, hi = v.min(axis=0), v.max(axis=0)
    side = float((hi[:2] - lo[:2]).max()) * (1 + 8 / size) + 1e-9
    mid = (hi[:2] + lo[:2]) / 2
    pad = 0.01 * radius
    proj = _ortho(mid[0] - side / 2, mid[0] + side / 2, mid[1] - side / 2, mid[1] + side / 2,
                  -hi[2] - pad, -lo[2] + pad)  # fmt: skip
    source = np.array([*to_light, 0.0])
    return ShadowMap(index, "orthographic", (proj @ view)[None], size, side / size, source)


def cube_map(index: int, position: np.ndarray, bounds: np.ndarray, size: int) -> ShadowMap:
    """The six faces of a point light at ``position`` (3,) (frame units)."""
    near, far = _range(position, _corners(bounds), bounds)
    tan_half = 1.0 / (1.0 - 2.0 * FACE_MARGIN / size)
    proj = _perspective(tan_half, near, far)
    views = np.stack([proj @ look_at(position, np.array(f), np.array(u)) for f, u in FACES])
    source = np.array([*position, 1.0])
    return ShadowMap(index, "cube", views, size, 2 * tan_half / size, source)


def spot_map(
    index: int, position: np.ndarray, axis: np.ndarray, outer: float, bounds: np.ndarray, size: int
) -> ShadowMap:
    """The perspective map of a spot light (``outer`` its cone's half-angle in degrees),
    or a cube's six faces for a cone wider than :data:`MAX_SPOT_ANGLE`."""
    if outer > MAX_SPOT_ANGLE:
        return cube_map(index, position, bounds, size)
    near, far = _range(position, _corners(bounds), bounds)
    tan_half = math.tan(math.radians(outer)) * (1 + 2.0 * FACE_MARGIN / size)
    view = look_at(position, axis, np.array([0.0, 1.0, 0.0]))
    proj = _perspective(tan_half, near, far)
    source = np.array([*position, 1.0])
    return ShadowMap(index, "perspective", (proj @ view)[None], size, 2 * tan_half / size, source)


def plan_shadows(
    lights: Sequence,
    meshes: Sequence[tuple[np.ndarray, np.ndarray]],
    bounds: np.ndarray,
    offset: np.ndarray,
    scale: float,
    size: int,
) -> tuple[ShadowDecision, ...]:
    """Per light (in the shader's order), whether it gets a map and the map.

    Parameters
    ----------
    lights : sequence of Light
        In the shader's order.
    meshes : sequence of ((n, 3) float64, (m, 3) int)
        Every mesh's world vertices and faces.
    bounds : (2, 3) float64
        The scene's bounding box (world).
    offset : (3,) float64
    scale : float
        The shader's frame: ``(p - offset) / scale``.
    size : int
        ``render.shadow_map_size``.
    """
    asked = [li.shadows for li in lights]
    if not any(asked):
        return tuple(ShadowDecision(i, False, "shadows off") for i in range(len(lights)))
    occludes, why = can_occlude(meshes)
    fb = (np.asarray(bounds, dtype=np.float64) - offset) / scale
    out = []
    for i, li in enumerate(lights):
        if not li.shadows:
            out.append(ShadowDecision(i, False, "shadows off"))
            continue
        if not occludes:
            out.append(ShadowDecision(i, False, why))
            continue
        if li.type == "directional":
            m = directional_map(i, li.to_light, fb, size)
        else:
            pos = (np.asarray(li.position, dtype=np.float64) - offset) / scale
            if li.type == "point":
                m = cube_map(i, pos, fb, size)
            else:
                m = spot_map(i, pos, li.axis, li.outer_angle, fb, size)
        faces = " (6 faces)" if m.kind == "cube" else ""
        out.append(ShadowDecision(i, True, f"{m.kind} map {size}²{faces}: {why}", m))
    return tuple(out)


def replan(
    decisions: Sequence[ShadowDecision],
    lights: Sequence,
    bounds: np.ndarray,
    offset: np.ndarray,
    scale: float,
) -> tuple[ShadowDecision, ...]:
    """The same decisions for moved lights (same types, in the shader's order): each map
    planned again for its light, the reasons kept."""
    fb = (np.asarray(bounds, dtype=np.float64) - offset) / scale
    out = []
    for d in decisions:
        if d.map is None:
            out.append(d)
            continue
        li, size = lights[d.light], d.map.size
        if li.type == "directional":
            m = directional_map(d.light, li.to_light, fb, size)
        else:
            pos = (np.asarray(li.position, dtype=np.float64) - offset) / scale
            m = (
                cube_map(d.light, pos, fb, size)
                if li.type == "point"
                else spot_map(d.light, pos, li.axis, li.outer_angle, fb, size)
            )
        out.append(ShadowDecision(d.light, True, d.reason, m))
    return tuple(out)
