"""Every shading method by name: the built-in ones, the entry-point group
``glshade.methods``, and :func:`register_method` at run time.

Loaded on first lookup (not at import): the built-in modules, then each entry point of the
group (its name is the method's name everywhere). Built-in modules are loaded by name here,
like the entry points, so that the scene model can validate a method name through this
module without importing the methods' numpy setup.
"""

from __future__ import annotations

import copy
import importlib
import threading
import warnings
from importlib import metadata

from glshade.errors import SceneError
from glshade.methods.base import Method, check_method

GROUP = "glshade.methods"
#: the reference method: exact analytic normals (needs an analytic builtin mesh)
REFERENCE = "reference"
#: built-in method modules, in the order of SPEC §3, then the other built-in ones (each
#: defines METHOD, an instance)
BUILTIN_MODULES = (
    "glshade.methods.flat",
    "glshade.methods.gouraud",
    "glshade.methods.phong",
    "glshade.methods.lee_jen",
    "glshade.methods.walia_singh",
    "glshade.methods.reference",
    # from the literature beyond the seed paper
    "glshade.methods.pn_triangles",
    "glshade.methods.bishop_weimer",
)


class MethodError(SceneError):
    """A method cannot be registered or found (name clash, bad object, unknown name)."""


class PluginWarning(UserWarning):
    """An installed method plugin (an entry point of ``glshade.methods``) was skipped: it
    does not import, cannot be made into a method, or its method is malformed or clashes.
    One a plugin; ``glshade info`` lists them with the reason."""


_lock = threading.RLock()
_methods: dict[str, Method] = {}
_broken: dict[str, str] = {}  # entry-point name -> why it could not be loaded
# ``reference-<model>``: the reference lit with a method's own lighting model, made on
# first use (reference_for) and not listed among the methods
_derived: dict[str, Method] = {}
_loaded = False


def _add(method: object, origin: str) -> Method:
    try:
        m = check_method(method)
    except ValueError as exc:
        raise MethodError(f"cannot register a method from {origin}: {exc}") from None
    old = _methods.get(m.name)
    if old is not None and old is not m:
        raise MethodError(
            f"method {m.name!r} from {origin} clashes with the one from {old.origin}; "
            "rename one of them"
        )
    if old is None:
        m.origin = origin
        _methods[m.name] = m
    return m


def _load() -> None:
    global _loaded
    if _loaded:
        return
    with _lock:
        if _loaded:
            return
        for module in BUILTIN_MODULES:
            _add(importlib.import_module(module).METHOD, "builtin")
        for ep in sorted(metadata.entry_points(group=GROUP), key=lambda e: e.name):
            dist = getattr(ep.dist, "name", None) or "?"
            why = _load_entry_point(ep, f"entry point {ep.value} ({dist})")
            if why is not None:  # a broken plugin must not break glshade: skip it, say why
                _broken[ep.name] = why
                warnings.warn(
                    f"glshade: skipped the method plugin {ep.name!r} of package {dist!r}: {why}",
                    PluginWarning,
                    stacklevel=3,
                )
        _loaded = True


def _load_entry_point(ep, origin: str) -> str | None:
    """Load and register one entry point; None when it worked, else why not (whatever the
    plugin's code raises: its import, its constructor, its attributes, its checks)."""
    try:
        obj = ep.load()
    except Exception as exc:
        return f"{origin} failed to load: {type(exc).__name__}: {exc}"
    try:
        if isinstance(obj, type) and issubclass(obj, Method):
            obj = obj()
        if isinstance(obj, Method) and obj.name != ep.name:
            return f"{origin} is named {obj.name!r}; the entry-point name must be the method's name"
        _add(obj, origin)
    except MethodError as exc:
        return str(exc)
    except Exception as exc:  # a constructor that needs arguments, a property that raises
        return f"{origin} is not a usable method: {type(exc).__name__}: {exc}"
    return None


def reload() -> None:
    """Forget every method and load the built-in ones and the entry points again (after a
    ``pip install`` of a method package into the running interpreter; run-time
    registrations are dropped)."""
    global _loaded
    with _lock:
        _methods.clear()
        _broken.clear()
        _derived.clear()
        _loaded = False
    _load()


def register_method(method: Method, *, replace: bool = False) -> Method:
    """Register a method at run time; it is then accepted everywhere a built-in one is.

    Parameters
    ----------
    method : Method
        An instance (or a subclass, instantiated with no arguments).
    replace : bool
        Replace an earlier method of the same name that was itself registered at run time
        (a notebook re-running its cell); a built-in or entry-point method is never replaced.

    Returns
    -------
    Method
        The registered instance (``origin`` is ``"register_method"``).

    Raises
    ------
    MethodError
        (a :class:`~glshade.errors.SceneError`) A bad object or name, or a name already
        taken; the message names both origins of a clash.

    See Also
    --------
    unregister_method : remove it again.

    Examples
    --------
    A method is registered once per process; here a shipped one under a second name:

    >>> import glshade
    >>> from glshade.methods.related import Schlick
    >>> class BroadSchlick(Schlick):
    ...     name = "broad-schlick"
    ...     description = "Schlick's specular under a second name"
    ...     package = "glshade.methods"  # where its GLSL file, schlick.glsl, lives
    >>> method = glshade.register_method(BroadSchlick(), replace=True)
    >>> method.origin, "broad-schlick" in glshade.METHODS
    ('register_method', True)
    >>> glshade.RenderSettings(method="broad-schlick").method
    'broad-schlick'
    >>> glshade.methods.registry.unregister_method("broad-schlick")
    """
    _load()
    with _lock:
        if replace and isinstance(method, Method):
            old = _methods.get(method.name)
            if old is not None and old.origin == "register_method":
                del _methods[method.name]
        return _add(method, "register_method")


def unregister_method(name: str) -> None:
    """Remove a method registered with :func:`register_method` (tests, notebooks)."""
    _load()
    with _lock:
        m = _methods.get(name)
        if m is None or m.origin != "register_method":
            raise MethodError(f"method {name!r} was not registered with register_method")
        del _methods[name]


def get_method(name: object, where: str = "method") -> Method:
    """The method called ``name`` (or ``name`` itself, a registered Method), or a
    MethodError naming ``where`` and what is allowed (``name`` may be any value a user
    wrote)."""
    _load()
    if isinstance(name, Method):
        if _methods.get(name.name) is not name:
            raise MethodError(
                f"{where}: method {name.name!r} is not registered; "
                "call glshade.register_method(method) first"
            )
        return name
    m = _methods.get(name) if isinstance(name, str) else None
    if m is not None:
        return m
    if isinstance(name, str) and name.startswith(REFERENCE + "-"):
        m = _derived_reference(name)
        if m is not None:
            return m
    if isinstance(name, str) and name in _broken:
        raise MethodError(f"{where} = {name!r}: {_broken[name]}")
    raise MethodError(f"{where} = {name!r} is not allowed; use one of: {', '.join(_methods)}")


def check_name(name: object, where: str = "method") -> str:
    """``name`` if it names a registered method, else a MethodError (the one validation
    the scene model, the CLI, compare, bench and batch call)."""
    return get_method(name, where).name


def method_names(reference: bool = True, builtin: bool = False) -> tuple[str, ...]:
    """Names of every registered method, built-in first; without ``reference`` when
    ``reference=False`` (the methods that shade any mesh); only the built-in ones (the five
    of SPEC §3, ``reference``, ``pn-triangles``, ``bishop-weimer``) with ``builtin=True``."""
    _load()
    return tuple(
        n
        for n, m in _methods.items()
        if (reference or n != REFERENCE) and (not builtin or m.origin == "builtin")
    )


def all_methods() -> tuple[Method, ...]:
    """Every registered method object, built-in first."""
    _load()
    return tuple(_methods.values())


def broken_entry_points() -> dict[str, str]:
    """Entry points of the group that could not be loaded, and why (for ``glshade info``)."""
    _load()
    return dict(_broken)


def method_for_defines(defines: dict) -> Method:
    """The method whose selecting define is in a variant's ``defines``."""
    _load()
    found = [m for m in (*_methods.values(), *_derived.values()) if defines.get(m.select_define)]
    if len(found) != 1:
        raise MethodError(
            f"defines {sorted(defines)} select {len(found)} methods; exactly one is needed"
        )
    return found[0]


def reference_for(method: object) -> str:
    """The name of the method that ``method``'s errors are measured against: ``reference``
    (the exact normals) lit with ``method``'s lighting model — ``reference`` itself for
    the stock model (SPEC §3), else ``reference-<model name>``, made here on first use.

    Raises
    ------
    MethodError
        ``method`` is not registered, or ``reference-<model name>`` is already the name
        of a method of its own.
    """
    m = get_method(method, "--methods")
    model = m.lighting_model
    if model.stock:
        return REFERENCE
    name = f"{REFERENCE}-{model.name}"
    with _lock:
        if name in _methods:
            raise MethodError(
                f"method {m.name!r}: the reference of its lighting model {model.name!r} would be "
                f"{name!r}, the name of another method ({_methods[name].origin}); rename the "
                "lighting model"
            )
        have = _derived.get(name)
        if have is None or have.lighting_model != model:  # new, or re-registered changed
            ref = copy.copy(get_method(REFERENCE))
            ref.name, ref.define = name, None
            ref.description = f"exact analytic normals lit with the lighting model {model.name!r}"
            ref.lighting_model = model
            ref.origin = f"the reference of {m.name!r}'s lighting model"
            _derived[name] = ref
    return name


def _derived_reference(name: str) -> Method | None:
    """``reference-<model>`` for a model some registered method declares, or None."""
    if name in _derived:
        return _derived[name]
    for m in list(_methods.values()):
        if f"{REFERENCE}-{m.lighting_model.name}" == name and not m.lighting_model.stock:
            return get_method(reference_for(m))
    return None
