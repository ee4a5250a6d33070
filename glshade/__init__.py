"""glshade: headless OpenGL shading that makes interpolative shading methods measurable.

The data flow, package by package: :mod:`~glshade.meshes` (mesh) -> :mod:`~glshade.geometry`
(normals -> keypoints -> control values -> per-triangle data, float64 numpy) ->
:mod:`~glshade.gpu` (buffers, GLSL, the renderer) -> :mod:`~glshade.imaging` (images);
:mod:`~glshade.methods` holds the shading methods (one object, module and GLSL file each);
:mod:`~glshade.scene` describes what to render and :mod:`~glshade.tools` holds the commands.

Quick use::

    import glshade
    scene = glshade.load_scene("scene.toml")        # or build glshade.Scene(...)
    with glshade.Renderer() as r:                    # headless EGL, else OSMesa
        result = r.render(scene)
    result.save("out.png")                           # result.color: (h, w, 4) float32

Nothing creates a GL context at import, and the names below are imported on first use
(PEP 562), so that ``import glshade`` — which the pytest plugin does in every test run of a
project that has glshade installed — does not load trimesh, moderngl or pillow.
"""

from __future__ import annotations

import importlib

from glshade.errors import (
    BackendError,
    EnvError,
    GlshadeError,
    MeshError,
    RenderError,
    SceneError,
)

__version__ = "0.1.0"

#: public name -> the module that defines it
_EXPORTS = {
    "Mesh": "meshes.mesh",
    "builtin": "meshes",
    "load_mesh": "meshes",
    "load_meshes": "meshes",
    "Prepared": "gpu.prepared",
    "Renderer": "gpu.renderer",
    "RenderResult": "gpu.result",
    "render": "gpu.defaults",
    "ALL_METHODS": "scene.model",
    "METHODS": "scene.model",
    "Camera": "scene.model",
    "Light": "scene.model",
    "Material": "scene.model",
    "RenderSettings": "scene.model",
    "Scene": "scene.model",
    "SceneMesh": "scene.model",
    "from_mesh": "scene.model",
    "load_scene": "scene.loader",
    "parse_scene": "scene.loader",
    "Method": "methods.base",
    "LightingModel": "methods.lighting",
    "ModelMaterial": "methods.lighting",
    "register_method": "methods.registry",
}
#: looked up anew on every access (the method registry can grow)
_LIVE = {"ALL_METHODS", "METHODS"}
#: the stage packages, imported on first attribute access
_SUBMODULES = {
    "cpu",
    "env",
    "errors",
    "geometry",
    "gpu",
    "imaging",
    "meshes",
    "methods",
    "scene",
    "testing",
    "tools",
}

__all__ = [
    "BackendError",
    "EnvError",
    "GlshadeError",
    "MeshError",
    "RenderError",
    "SceneError",
    *_EXPORTS,
]


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module 'glshade' has no attribute {name!r}")
    if name not in _LIVE:
        globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS) | _SUBMODULES)
