"""The ground plane a scene asks for with ``[render] ground = true`` (``--ground``).

A square under the scene's bounding box: in the plane ``y = min y`` of the bounds (y is
up, as the default camera's ``up`` and glTF have it), centred under the box, its half
side :data:`MARGIN` times the box's bounding radius, facing up, made of
:data:`CELLS` × :data:`CELLS` quads so that a method that lights at the vertices
(gouraud) still resolves a shadow on it. Its material is a neutral matte grey
(:data:`MATERIAL`). It is one more mesh of the scene, named ``ground``: it is framed,
drawn, shadowed and evaluated by the oracle like any other.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from glshade.meshes.mesh import Mesh
from glshade.scene.lighting import Material
from glshade.scene.model import Scene, SceneMesh

#: Half side of the plane, in bounding radii of the scene's box.
MARGIN = 1.5
#: Quads along each side.
CELLS = 16
#: Neutral grey, matte: it takes shadows and shows no highlight.
MATERIAL = Material(color=(0.7, 0.7, 0.7), ambient=0.15, diffuse=0.8, specular=0.0)


def ground_mesh(bounds: np.ndarray, cells: int = CELLS, margin: float = MARGIN) -> Mesh:
    """The plane under ``bounds`` (2, 3) float64: (cells + 1)² vertices, 2 cells² faces
    wound counter-clockwise seen from above (+y)."""
    lo, hi = np.asarray(bounds, dtype=np.float64)
    centre = (lo + hi) / 2
    half = margin * max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    t = np.linspace(-half, half, cells + 1)
    x, z = np.meshgrid(centre[0] + t, centre[2] + t, indexing="xy")
    vertices = np.stack([x.ravel(), np.full(x.size, lo[1]), z.ravel()], axis=1)
    k = np.arange(cells * cells)
    i, j = k // cells, k % cells  # row along z, column along x
    a = i * (cells + 1) + j
    b, c, d = a + 1, a + cells + 1, a + cells + 2
    # +z down the rows: (a, c, b) turns counter-clockwise seen from +y
    faces = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])
    return Mesh(vertices, faces.astype(np.int64), name="ground")


def with_ground(scene: Scene) -> Scene:
    """``scene`` with its ground plane added when ``scene.render.ground`` asks for one
    (and ``ground`` then False, so that applying it twice adds one plane); else
    ``scene`` itself."""
    if not scene.render.ground:
        return scene
    plane = SceneMesh(ground_mesh(scene.bounds), normals="mean", material=MATERIAL)
    return replace(scene, meshes=(*scene.meshes, plane), render=replace(scene.render, ground=False))
