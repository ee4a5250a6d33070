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

Nothing creates a GL context at import, and the names below are imported on first use
(PEP 562), so that ``import glshade`` — which the pytest plugin does in every test run of a
project that has glshade installed — does not load trimesh, moderngl or pillow.
"""

from __future__ import annotations

import importlib

from .errors import BackendError, GlshadeError, MeshError, RenderError, SceneError

__version__ = "0.1.0"

#: public name -> the module that defines it
_EXPORTS = {
    "Mesh": "mesh",
    "builtin": "meshes",
    "load_mesh": "meshes",
    "Prepared": "renderer",
    "Renderer": "renderer",
    "RenderResult": "renderer",
    "render": "renderer",
    "ALL_METHODS": "scene",
    "METHODS": "scene",
    "Camera": "scene",
    "Light": "scene",
    "Material": "scene",
    "RenderSettings": "scene",
    "Scene": "scene",
    "SceneMesh": "scene",
    "from_mesh": "scene",
    "load_scene": "scenefile",
    "parse_scene": "scenefile",
}
_SUBMODULES = {
    "batch",
    "bench",
    "camera",
    "cli",
    "compare",
    "context",
    "controls",
    "cpu",
    "demo",
    "distributed",
    "errors",
    "explain",
    "gallery",
    "image",
    "keypoints",
    "mesh",
    "meshes",
    "metrics",
    "normals",
    "preprocess",
    "progress",
    "renderer",
    "scene",
    "scenefile",
    "setup",
    "shaders",
    "testing",
}

__all__ = ["BackendError", "GlshadeError", "MeshError", "RenderError", "SceneError", *_EXPORTS]


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module 'glshade' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS) | _SUBMODULES)
