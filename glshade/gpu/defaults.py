"""``glshade.render`` and the process-wide renderer it uses, one per thread
(:func:`default_renderer`): a scene to an image in one call, with no renderer to manage."""

from __future__ import annotations

from glshade.gpu.renderer import Renderer
from glshade.gpu.result import RenderResult
from glshade.gpu.threads import PerThread
from glshade.scene.model import Scene

#: One process-wide renderer per thread (a GL context belongs to one thread at a time).
_defaults: PerThread[Renderer, str] = PerThread(
    Renderer, lambda r, backend: r.ctx is None or (backend != "auto" and r.backend != backend)
)


def default_renderer(backend: str = "auto") -> Renderer:
    """This thread's process-wide renderer, made on first use in the thread.

    Nothing is created at import; another thread gets its own, and asking for another
    backend than the one held makes a new one.

    Parameters
    ----------
    backend : {"auto", "egl", "osmesa"}

    Returns
    -------
    Renderer
    """
    return _defaults.get(backend)


def release_default() -> None:
    """Release this thread's :func:`default_renderer`: a thread that is done rendering
    frees its context (the next :func:`render` in it makes a new one)."""
    r = _defaults.peek()
    if r is not None:
        r.release()


def render(
    scene: Scene,
    backend: str = "auto",
    *,
    explain: bool = False,
    unnormalized_lee_jen: bool = False,
    variant_overrides: dict | None = None,
    outputs: str | tuple[str, ...] | None = None,
    normal_space: str = "world",
    color: str = "float",
) -> RenderResult:
    """Render a scene with this thread's process-wide renderer.

    Works from any thread: each thread has its own context (:func:`default_renderer`),
    made on the first call and kept for the next; :func:`release_default` frees it.

    Parameters
    ----------
    scene : Scene
        What to render (:func:`glshade.load_scene` reads one from TOML,
        :func:`glshade.from_mesh` builds one around a mesh).
    backend : {"auto", "egl", "osmesa"}
        The headless backend: ``"auto"`` tries EGL, then OSMesa.
    explain : bool
        Also count, per pixel, which triangles' work was culled (one extra pass); see
        :meth:`RenderResult.explain`.
    unnormalized_lee_jen : bool
        ``lee-jen`` without its final normalization (tests).
    variant_overrides : dict, optional
        Force fields of the shader variant (tests and the bench).
    outputs : str or tuple of str, optional
        Extra outputs besides colour, by name (``"depth,normal,id,triangle,mask"``); in
        ``result.outputs``.
    normal_space : {"world", "camera"}
        The axes of the ``normal`` output.
    color : {"float", "srgb8", "linear8"}
        ``"float"``: the linear float RGBA in ``result.color``; ``"srgb8"`` /
        ``"linear8"``: encoded to 8 bits on the GPU, in ``result.color8`` only.

    Returns
    -------
    RenderResult
        Colour, depth, the outputs asked for, and ``info`` on what was compiled.

    Raises
    ------
    BackendError
        No headless GL context could be made (the message says what to install).
    SceneError
        ``scene`` is not a Scene, or an option is not allowed.
    RenderError
        The settings exceed the GL's limits, the GL refused a buffer or target, or a
        shader failed to compile.

    See Also
    --------
    Renderer : an explicit context, and the prepare / draw / relight / read steps.

    Examples
    --------
    >>> import glshade
    >>> scene = glshade.from_mesh(glshade.builtin("torus"), method="walia-singh")
    >>> result = glshade.render(scene)                            # doctest: +SKIP
    >>> result.color.dtype, result.color.ndim                     # doctest: +SKIP
    (dtype('float32'), 3)
    >>> result.save("torus.png")                                  # doctest: +SKIP
    """
    return default_renderer(backend).render(
        scene,
        explain=explain,
        unnormalized_lee_jen=unnormalized_lee_jen,
        variant_overrides=variant_overrides,
        outputs=outputs,
        normal_space=normal_space,
        color=color,
    )
