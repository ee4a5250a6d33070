"""What to render: the scene description (:mod:`.model`), its TOML reader (:mod:`.loader`)
and the camera maths (:mod:`.camera`).

The dataclasses of :mod:`.model` are re-exported here, so ``from glshade.scene import Scene``
is the short spelling.
"""

from glshade.scene.model import (
    ALL_METHODS,
    METHODS,
    REFERENCE,
    Camera,
    Light,
    Material,
    RenderSettings,
    Scene,
    SceneMesh,
    from_mesh,
)

__all__ = [
    "ALL_METHODS",
    "METHODS",
    "REFERENCE",
    "Camera",
    "Light",
    "Material",
    "RenderSettings",
    "Scene",
    "SceneMesh",
    "from_mesh",
]
