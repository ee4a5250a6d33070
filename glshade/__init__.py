"""glshade: headless OpenGL shading that makes interpolative shading methods measurable.

The data flow, module by module: :mod:`~glshade.meshes` (mesh) -> :mod:`~glshade.normals`
-> :mod:`~glshade.keypoints` -> :mod:`~glshade.controls` (control values) ->
:mod:`~glshade.setup` (variant and per-triangle data) -> :mod:`~glshade.renderer` (GPU
buffers, ``shaders/shade.glsl``) -> :class:`~glshade.renderer.RenderResult` (image).

Quick use::

    import glshade
    scene = glshade.load_scene("scene.toml")        # or build glshade.Scene(...)
    with glshade.Renderer() as r:                    # headless EGL, else OSMesa
        result = r.render(scene)
    result.save("out.png")                           # result.color: (h, w, 4) float32

Nothing creates a GL context at import.
"""

from .errors import BackendError, GlshadeError, MeshError, RenderError, SceneError
from .mesh import Mesh
from .meshes import builtin, load_mesh
from .renderer import Prepared, Renderer, RenderResult, render
from .scene import (
    ALL_METHODS,
    METHODS,
    Camera,
    Light,
    Material,
    RenderSettings,
    Scene,
    SceneMesh,
    from_mesh,
)
from .scenefile import load_scene, parse_scene

__version__ = "0.1.0"

__all__ = [
    "ALL_METHODS",
    "METHODS",
    "BackendError",
    "Camera",
    "GlshadeError",
    "Light",
    "Material",
    "Mesh",
    "MeshError",
    "Prepared",
    "RenderError",
    "RenderResult",
    "RenderSettings",
    "Renderer",
    "Scene",
    "SceneError",
    "SceneMesh",
    "builtin",
    "from_mesh",
    "load_mesh",
    "load_scene",
    "parse_scene",
    "render",
]
