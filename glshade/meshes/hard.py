"""The hard-case catalogue: small scenes that break naive normal and shading code.

Each function returns a :class:`HardCase`: a mesh plus the scene overrides that make it
hard (lights, material, camera) and what a correct renderer does with it (``expect``:
``"render"`` = an image with no NaN, no crash; ``"error"`` = a
:class:`~glshade.errors.GlshadeError` naming the problem). :func:`catalogue` lists them
all; ``glshade demo`` and the tests render them.

Overrides use the scene file's keys (SPEC §5): a light is
``{"type": "directional", "direction": (x, y, z)}`` or
``{"type": "point", "position": (x, y, z)}``; ``material`` holds any of ``color``,
``ambient``, ``diffuse``, ``specular``, ``shininess``, ``specular_color``; ``camera`` any
of ``projection``, ``eye``, ``target``, ``up``, ``fov``, ``height`` and ``near``. An empty
``lights`` tuple, empty ``material`` or ``camera = None`` means the scene's default
(auto-framed camera). Every mesh has at most a few hundred triangles.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from glshade.meshes.builtins import sphere, wave, zigzag
from glshade.meshes.mesh import Mesh


@dataclass(frozen=True, eq=False)
class HardCase:
    """One hard case: a mesh and the scene settings around it.

    Attributes
    ----------
    name : str
        Short identifier (``"sliver"``), unique in :func:`catalogue`.
    description : str
        What is hard about it and what a correct render shows.
    mesh : Mesh
    lights : tuple of dict
        Light overrides (scene-file keys); empty = the scene's default light.
    material : dict
        Material overrides (scene-file keys); empty = the default material.
    camera : dict or None
        Camera overrides (scene-file keys); None = frame the mesh automatically.
    expect : str
        ``"render"`` (must render, finite, no error) or ``"error"`` (must raise a
        GlshadeError with a clear message).
    """

    name: str
    description: str
    mesh: Mesh
    lights: tuple[dict, ...] = ()
    material: dict = field(default_factory=dict)
    camera: dict | None = None
    expect: str = "render"


def _front(eye_z: float = 4.0, **extra: object) -> dict:
    """A perspective camera on +z looking at the origin."""
    return {
        "projection": "perspective",
        "eye": (0.0, 0.0, eye_z),
        "target": (0.0, 0.0, 0.0),
        "up": (0.0, 1.0, 0.0),
        "fov": 40.0,
        **extra,
    }


def _sheet(name: str) -> Mesh:
    """A flat 2 x 2 square in the plane z = 0, normal +z, 4 x 4 cells (32 triangles)."""
    w = wave(amplitude=0.0, resolution=4)
    v = w.vertices.copy()
    v[:, 2] = 0.0  # 0 * sin(...) may be -0.0; make the plane exact
    return Mesh(v, w.faces, name=name)


def _default_light() -> dict:
    """The scene file's default light, spelled out (a fresh dict per case)."""
    return {"type": "directional", "direction": (-1.0, -1.0, -1.0)}


def zero_area() -> HardCase:
    """Zero-area triangles: a repeated index and three distinct collinear vertices."""
    w = wave(resolution=4)
    v, f = w.vertices, w.faces
    # a vertex used twice in one face, and a face on three collinear points of one grid row
    n = len(v)
    v = np.concatenate([v, [(v[0] + v[1]) / 2.0]])  # midpoint of the edge v0-v1
    extra = np.array([[5, 5, 6], [0, n, 1], [7, 7, 7]], dtype=np.int64)
    mesh = Mesh(v, np.concatenate([f, extra]), name="zero-area")
    return HardCase(
        "zero-area",
        "a wave grid plus three zero-area faces: (5, 5, 6) repeats an index, (0, mid, 1) "
        "lies on three collinear points, (7, 7, 7) is one point; they have no normal and "
        "must take no part in the vertex normals (no NaN anywhere)",
        mesh,
    )


def duplicate_vertices() -> HardCase:
    """The paper's sphere stored like an STL: three private vertices per triangle."""
    s = sphere()
    v = s.triangles.reshape(-1, 3)
    f = np.arange(len(v), dtype=np.int64).reshape(-1, 3)
    return HardCase(
        "duplicate-vertices",
        "the 136-triangle sphere with every vertex repeated once per face (408 vertices, "
        "none shared); welding by position must give the same smooth shading as sphere()",
        Mesh(v, f, name="duplicate-vertices", analytic=s.analytic),
    )


def sliver() -> HardCase:
    """A square fan around a vertex 1e-6 above one edge: one triangle of aspect ratio 2e6."""
    eps = 1e-6
    xy = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [0.0, -1.0 + eps]])
    z = 0.25 * (xy[:, 1] + 1.0) ** 2  # curved across the sliver's base, flat along it
    v = np.column_stack([xy, z])
    f = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]], dtype=np.int64)
    return HardCase(
        "sliver",
        "a fan of four triangles whose centre vertex sits 1e-6 above the base edge: the "
        "triangle (0, 1, 4) has longest edge 2 and height 1e-6 (aspect ratio "
        "longest edge / height = 2e6); its face normal comes from nearly parallel edges",
        Mesh(v, f, name="sliver"),
    )


def two_sided_sheet() -> HardCase:
    """Two coincident quads with opposite winding: vertex normals sum to zero."""
    v = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    f = np.array([[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]], dtype=np.int64)
    return HardCase(
        "two-sided-sheet",
        "a square stored twice on the same four vertices, once wound towards +z and once "
        "towards -z; the unit face normals around each vertex cancel exactly, so the "
        "vertex normal must fall back to the face normal instead of 0/0",
        Mesh(v, f, name="two-sided-sheet"),
    )


def _wedge(name: str, half_thickness: float, closed: bool) -> Mesh:
    """Two flaps meeting at the edge y = 0 and opening towards y = 1 by ±half_thickness."""
    h = half_thickness
    x = np.array([-1.0, 1.0])
    edge = np.column_stack([x, [0.0, 0.0], [0.0, 0.0]])  # 0, 1
    top = np.column_stack([x, [1.0, 1.0], [h, h]])  # 2, 3
    bottom = np.column_stack([x, [1.0, 1.0], [-h, -h]])  # 4, 5
    v = np.concatenate([edge, top, bottom])
    faces = [[0, 1, 3], [0, 3, 2], [0, 4, 5], [0, 5, 1]]  # top towards +z, bottom -z
    if closed:
        faces += [[2, 3, 5], [2, 5, 4], [0, 2, 4], [1, 5, 3]]  # back (+y) and the ends
    return Mesh(v, np.array(faces, dtype=np.int64), name=name)


def thin_wedge() -> HardCase:
    """A closed prism whose two long faces meet at an angle of about 1.1 degrees."""
    return HardCase(
        "thin-wedge",
        "a closed wedge (8 triangles) whose top and bottom faces meet along the edge y = 0 "
        "at 2 atan(0.01) = 1.15 degrees; the vertex normals on that edge average two "
        "almost antiparallel face normals",
        _wedge("thin-wedge", 0.01, closed=True),
        camera=_front(eye_z=4.0),
    )


def knife_edge() -> HardCase:
    """Two open flaps meeting at an edge with a dihedral angle of 2e-9 radians."""
    return HardCase(
        "knife-edge",
        "two flaps sharing the edge y = 0 that open by only ±1e-9 at y = 1: the face "
        "normals are antiparallel to 1e-9, so their sum is ~2e-9 long and normalizing it "
        "is ill-conditioned; the normal must stay finite and unit length",
        _wedge("knife-edge", 1e-9, closed=False),
        camera=_front(eye_z=4.0),
    )


def zero_length_edges() -> HardCase:
    """A wave grid with one interior vertex moved onto its neighbour (an uncleaned collapse)."""
    w = wave(resolution=4)
    v = w.vertices.copy()
    v[12] = v[13]  # centre vertex (2, 2) of the 5 x 5 grid moved onto (2, 3)
    return HardCase(
        "zero-length-edges",
        "the edge between vertices 12 and 13 has length 0 (two indices, one position); the "
        "two faces on it have zero area, and edge E = 0 must fall back to linear midpoints",
        Mesh(v, w.faces, name="zero-length-edges"),
    )


def unused_vertices() -> HardCase:
    """The zigzag plus vertices no face uses, far away from it."""
    z = zigzag()
    v = np.concatenate([z.vertices, [[100.0, 100.0, 100.0], [-50.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])
    return HardCase(
        "unused-vertices",
        "the zigzag with three vertices no face references, two of them far away; they "
        "must not change the normals, the bounds or the auto-framed camera",
        Mesh(v, z.faces, name="unused-vertices"),
    )


def non_manifold() -> HardCase:
    """Three quads ("pages") sharing one spine edge: an edge with three faces."""
    angles = np.deg2rad([0.0, 120.0, 240.0]) + np.deg2rad(30.0)
    d = np.column_stack([np.cos(angles), np.zeros(3), np.sin(angles)])  # (3, 3) page dirs
    spine = np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
    outer = spine[None, :, :] + d[:, None, :]  # (3 pages, 2 ends, 3)
    v = np.concatenate([spine, outer.reshape(-1, 3)])
    k = np.arange(3)
    o0, o1 = 2 + 2 * k, 3 + 2 * k
    f = np.concatenate([np.stack([0 * k, o0, o1], 1), np.stack([0 * k, o1, 0 * k + 1], 1)])
    return HardCase(
        "non-manifold",
        "three pages around the spine from (0, -1, 0) to (0, 1, 0): the spine edge belongs "
        "to three triangles, so 'the other face across an edge' is not unique",
        Mesh(v, f.astype(np.int64), name="non-manifold"),
        camera=_front(eye_z=4.0),
    )


def inconsistent_winding() -> HardCase:
    """The paper's sphere with the faces of its +x half wound inwards."""
    s = sphere()
    f = s.faces.copy()
    flip = s.triangles.mean(axis=1)[:, 0] > 0.0
    f[flip] = f[flip][:, ::-1]
    return HardCase(
        "inconsistent-winding",
        f"the 136-triangle sphere with the {int(flip.sum())} faces whose centroid has "
        "x > 0 reversed; mean vertex normals on the seam nearly cancel, and one-sided "
        "lighting shows the reversed half dark",
        Mesh(s.vertices, f, name="inconsistent-winding"),
    )


def offset_1e6() -> HardCase:
    """The paper's sphere translated by (1e6, 1e6, 1e6)."""
    s = sphere()
    c = np.array([1e6, 1e6, 1e6])
    target = tuple(c.tolist())
    eye = tuple((c + [0.0, 0.0, 4.0]).tolist())
    return HardCase(
        "offset-1e6",
        "the sphere centred at (1e6, 1e6, 1e6), where float32 has a spacing of 0.0625: "
        "positions cast to float32 without recentring lose the shape",
        Mesh(s.vertices + c, s.faces, name="offset-1e6"),
        camera={**_front(), "eye": eye, "target": target},
    )


def scaled_1e_6() -> HardCase:
    """The paper's sphere scaled to radius 1e-6."""
    s = sphere(radius=1e-6)
    return HardCase(
        "scaled-1e-6",
        "the sphere with radius 1e-6: edge lengths ~1e-6 and face-normal cross products "
        "~1e-12; fixed absolute epsilons (1e-9) misclassify every edge and face",
        s,
        camera=_front(eye_z=4e-6),
    )


def grazing_light() -> HardCase:
    """A flat sheet lit by a directional light exactly in its plane: N.L = 0."""
    return HardCase(
        "grazing-light",
        "the plane z = 0 (normal +z) lit along +x: N.L = 0 exactly, so the diffuse and "
        "specular terms are 0 and the sheet shows the ambient colour only, without speckle",
        _sheet("grazing-light"),
        lights=({"type": "directional", "direction": (1.0, 0.0, 0.0)},),
        camera=_front(),
    )


def light_behind() -> HardCase:
    """A flat sheet facing the camera, lit exactly from behind: N.L = -1."""
    return HardCase(
        "light-behind",
        "the plane z = 0 seen from +z with the light travelling towards +z (L = (0, 0, -1)): "
        "N.L = -1, and the highlight (H = normalize(L + V), L + V = 0) must be 0, not NaN",
        _sheet("light-behind"),
        lights=({"type": "directional", "direction": (0.0, 0.0, 1.0)},),
        camera=_front(),
    )


def shininess_1() -> HardCase:
    """The paper's sphere with shininess 1: a highlight as wide as the diffuse term."""
    return HardCase(
        "shininess-1",
        "shininess 1: the specular lobe covers the whole lit side; highlight culling must "
        "cull almost nothing",
        sphere(),
        lights=(_default_light(),),
        material={"shininess": 1.0},
    )


def shininess_10000() -> HardCase:
    """The paper's sphere with shininess 10000: a highlight far smaller than a triangle."""
    return HardCase(
        "shininess-10000",
        "shininess 10 000: cos^n underflows to 0 a few degrees off the peak, the highlight "
        "falls inside single triangles (where vertex sampling misses it) and culling must "
        "remove the specular term from nearly every triangle",
        sphere(),
        lights=(_default_light(),),
        material={"shininess": 10000.0},
    )


def ks_zero() -> HardCase:
    """The paper's sphere with no specular reflection (ks = 0)."""
    return HardCase(
        "ks-0",
        "ks = 0: the specular term vanishes, every triangle's highlight is culled, and the "
        "image must equal the diffuse-plus-ambient render",
        sphere(),
        lights=(_default_light(),),
        material={"specular": 0.0},
    )


def point_light_on_vertex() -> HardCase:
    """A point light placed exactly on a vertex of a wave: |L| = 0 there."""
    w = wave(resolution=8)
    k = 4 * 9 + 4  # the centre vertex (0, 0, 0) of the 9 x 9 grid
    return HardCase(
        "point-light-on-vertex",
        "a point light at the wave's centre vertex (0, 0, 0): position - p = 0 at that "
        "vertex, so L = normalize(0) must not become NaN (the vertex gets d = 0)",
        w,
        lights=({"type": "point", "position": tuple(w.vertices[k].tolist())},),
        camera=_front(),
    )


def camera_inside() -> HardCase:
    """The camera at the centre of the paper's sphere, looking down -z."""
    return HardCase(
        "camera-inside",
        "the eye at the centre of the sphere with a 90-degree field of view: every visible "
        "triangle is seen from its back (one-sided lighting, so it is dark except ambient) "
        "and the triangles all around the eye cross the near plane",
        sphere(),
        lights=(_default_light(),),
        camera={**_front(), "eye": (0.0, 0.0, 0.0), "target": (0.0, 0.0, -1.0), "fov": 90.0},
    )


def near_plane_cut() -> HardCase:
    """A sphere whose front cap lies closer to the eye than the near plane."""
    s = sphere(segments=16, rings=8)  # 224 faces, a vertex at (0, 0, 1)
    return HardCase(
        "near-plane-cut",
        "a 16 x 8 sphere seen from (0, 0, 2) with near = 1.05: the near plane z = 0.95 "
        "cuts the six triangles around the vertex (0, 0, 1) (and only those), so the "
        "clipper makes new vertices and the hole shows the inside of the back",
        s,
        camera=_front(eye_z=2.0, near=1.05),
    )


def edge_on() -> HardCase:
    """A unit cube seen along one of its axes by an orthographic camera."""
    i = np.arange(8)
    c = np.column_stack([i & 1, (i >> 1) & 1, (i >> 2) & 1]) - 0.5
    # corner index = 4 iz + 2 iy + ix; two triangles per face, counter-clockwise from outside
    quads = np.array(
        [
            [0, 2, 3, 1],  # z = -0.5
            [4, 5, 7, 6],  # z = +0.5
            [0, 1, 5, 4],  # y = -0.5
            [2, 6, 7, 3],  # y = +0.5
            [0, 4, 6, 2],  # x = -0.5
            [1, 3, 7, 5],  # x = +0.5
        ]
    )
    f = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]).astype(np.int64)
    return HardCase(
        "edge-on",
        "a unit cube seen by an orthographic camera along -z: its eight side triangles "
        "project to lines (zero screen area) and must produce no pixels and no NaN",
        Mesh(c, f, name="edge-on"),
        camera={
            "projection": "orthographic",
            "eye": (0.0, 0.0, 4.0),
            "target": (0.0, 0.0, 0.0),
            "up": (0.0, 1.0, 0.0),
            "height": 2.5,
        },
    )


def single_triangle() -> HardCase:
    """A mesh of one triangle, slightly tilted."""
    v = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.2], [0.0, 1.0, -0.1]])
    return HardCase(
        "single-triangle",
        "one triangle: every vertex normal is its face normal, every edge is a boundary "
        "edge, and the bounds are thin in one direction",
        Mesh(v, np.array([[0, 1, 2]], dtype=np.int64), name="single-triangle"),
    )


def light_direction_zero() -> HardCase:
    """A directional light of zero direction: a scene error, not a black image."""
    return HardCase(
        "light-direction-zero",
        "a directional light with direction (0, 0, 0) has no direction; building the "
        "scene must raise a SceneError naming light.direction",
        sphere(),
        lights=({"type": "directional", "direction": (0.0, 0.0, 0.0)},),
        expect="error",
    )


def shininess_zero() -> HardCase:
    """Shininess 0 is outside the allowed range (n > 0): a scene error."""
    return HardCase(
        "shininess-0",
        "shininess 0 would make pow(0, 0) undefined at the terminator; building the scene "
        "must raise a SceneError naming material.shininess",
        sphere(),
        material={"shininess": 0.0},
        expect="error",
    )


CASES: dict[str, Callable[[], HardCase]] = {
    "zero-area": zero_area,
    "duplicate-vertices": duplicate_vertices,
    "sliver": sliver,
    "two-sided-sheet": two_sided_sheet,
    "thin-wedge": thin_wedge,
    "knife-edge": knife_edge,
    "zero-length-edges": zero_length_edges,
    "unused-vertices": unused_vertices,
    "non-manifold": non_manifold,
    "inconsistent-winding": inconsistent_winding,
    "offset-1e6": offset_1e6,
    "scaled-1e-6": scaled_1e_6,
    "grazing-light": grazing_light,
    "light-behind": light_behind,
    "shininess-1": shininess_1,
    "shininess-10000": shininess_10000,
    "ks-0": ks_zero,
    "point-light-on-vertex": point_light_on_vertex,
    "camera-inside": camera_inside,
    "near-plane-cut": near_plane_cut,
    "edge-on": edge_on,
    "single-triangle": single_triangle,
    "light-direction-zero": light_direction_zero,
    "shininess-0": shininess_zero,
}
"""Hard-case name -> the function that builds it, in catalogue order."""


def catalogue() -> list[HardCase]:
    """Build every hard case.

    Returns
    -------
    list of HardCase
        One per entry of :data:`CASES`, in that order.
    """
    return [build() for build in CASES.values()]
