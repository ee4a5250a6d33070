"""glshade: headless OpenGL shading that makes interpolative shading methods measurable."""

from .errors import BackendError, GlshadeError, MeshError, RenderError, SceneError
from .mesh import Mesh
from .scene import Camera, Light, Material, RenderSettings, Scene, SceneMesh

__version__ = "0.1.0"

__all__ = [
    "BackendError",
    "Camera",
    "GlshadeError",
    "Light",
    "Material",
    "Mesh",
    "MeshError",
    "RenderError",
    "RenderSettings",
    "Scene",
    "SceneError",
    "SceneMesh",
]
