"""What to render: the scene description (:mod:`.model`), its TOML reader (:mod:`.loader`)
and the camera and pose maths (:mod:`.camera`, :mod:`.poses`).

The names of :mod:`.model` are reachable here too, so ``from glshade.scene import Scene``
is the short spelling (PEP 562: looked up in :mod:`.model` on first use).
"""

from glshade.scene import model


def __getattr__(name: str):
    if name.startswith("__"):
        raise AttributeError(name)
    try:
        return getattr(model, name)
    except AttributeError:
        raise AttributeError(f"module 'glshade.scene' has no attribute {name!r}") from None


def __dir__() -> list[str]:
    return sorted(set(globals()) | {n for n in vars(model) if not n.startswith("_")})
