"""What to render: the scene description (:mod:`.model`), its TOML reader (:mod:`.loader`)
and the camera maths (:mod:`.camera`).

The dataclasses of :mod:`.model` are re-exported here, so ``from glshade.scene import Scene``
is the short spelling.
"""

from glshade.scene import model as _model
from glshade.scene.model import (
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


def __getattr__(name: str):
    """``METHODS`` and ``ALL_METHODS`` from the method registry (see :mod:`.model`)."""
    if name in ("METHODS", "ALL_METHODS"):
        return getattr(_model, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
