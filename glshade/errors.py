"""The one exception family for errors a user can cause.

Every error glshade raises on bad input derives from :class:`GlshadeError`; the CLI prints
its message on one line and exits with status 2. Anything else escaping is a bug.
"""

from __future__ import annotations


class GlshadeError(Exception):
    """Base class of every error a user can cause (bad file, bad value, no GL backend)."""


class SceneError(GlshadeError, ValueError):
    """A scene description (TOML file, CLI option, API argument) is invalid."""


class MeshError(GlshadeError, ValueError):
    """A mesh cannot be read or cannot be shaded (empty, NaN/Inf, bad indices)."""


class BackendError(GlshadeError, RuntimeError):
    """No headless OpenGL context could be created, or the GL cannot do what was asked."""


class RenderError(GlshadeError, RuntimeError):
    """A render request exceeds what the context supports (size, samples, shader limits)."""


class EnvError(GlshadeError, ValueError):
    """A ``GLSHADE_*`` environment variable is unknown or has a value that is not allowed."""
