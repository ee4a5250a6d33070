"""Golden images: ``golden/<name>.png`` beside the test file, compared or (re)written.

The name defaults to the running test's id (see :func:`~glshade.testing.images.node_stem`);
a test's second and later unnamed checks get ``.1``, ``.2``, ... appended. Within one run a
golden file belongs to one check of one test: a second user fails with both test ids
(under pytest-xdist the controller finds users on different workers and fails the run).
"""

from __future__ import annotations

import os
from pathlib import Path

import glshade.testing.images as images
import glshade.testing.state as state
from glshade.errors import SceneError
from glshade.testing.state import update_mode

GOLDEN_DIR = state.GOLDEN_DIR

_COUNT = state.DEFAULT_NAMES
_USED = state.GOLDENS_USED


def _claim(path: Path, explicit: bool) -> None:
    """Note that the running test uses ``path``; fail on a second user."""
    __tracebackhide__ = True
    it, rec = state.item(), state.record()
    if it is None or rec is None:
        return
    key = str(path.resolve())
    used = it.stash.setdefault(_USED, set())
    if key in used:
        raise AssertionError(
            f"golden image {path} is checked twice in {it.nodeid}; give each check its own "
            "name (unnamed checks are numbered: name.1, name.2, ...)"
        )
    used.add(key)
    users = rec.users.setdefault(key, [])
    others = [u for u in users if u != it.nodeid]
    if it.nodeid not in users:
        users.append(it.nodeid)
    if others:
        how = "the name" if explicit else "the default name"
        raise AssertionError(
            f"golden image {path} is used by two tests: {others[0]} and {it.nodeid}; "
            f"give them different names ({how} {path.stem!r} is taken)"
        )


def _default_name() -> str:
    it = state.item()
    if it is None:
        raise SceneError("assert_matches_golden outside pytest needs a name and golden_dir=")
    k = it.stash.get(_COUNT, 0)
    it.stash[_COUNT] = k + 1
    stem = images.node_stem(it)
    return stem if k == 0 else f"{stem}.{k}"


def _note(outcome: str, path: Path) -> None:
    rec = state.record()
    if rec is not None:
        rec.goldens[outcome].append(str(path))


def assert_matches_golden(
    image,
    name: str | None = None,
    *,
    tol_8bit: int = 1,
    max_share: float = 0.0,
    ssim: float | None = None,
    encoding: str = "srgb",
    golden_dir: str | os.PathLike | None = None,
    update: bool | str | None = None,
) -> dict:
    """Compare an image with the golden ``golden/<name>.png`` beside the test file.

    ``pytest --glshade-update`` writes the goldens instead: new ones, and those the image
    no longer matches (*changed*); a golden the image still matches under the tolerances
    is kept as it is (*unchanged*), so a rerun does not churn files. ``--glshade-update=
    missing`` writes only absent goldens and compares the others. The run's summary lists
    new and changed goldens; commit them after a look.

    Parameters
    ----------
    image : RenderResult, CpuImage, ndarray or path
        See :func:`~glshade.testing.image_uint8`.
    name : str, optional
        The golden's file stem. Default: the running test's id, file-safe, parameters
        included (``test_mod.TestCls.test_fn[param]``); ``.1``, ``.2``, ... for a test's
        later unnamed checks.
    tol_8bit, max_share, ssim, encoding
        As :func:`~glshade.testing.assert_image_close`.
    golden_dir : path, optional
        Default: ``golden/`` beside the running test's file (required outside pytest).
    update : bool or {"all", "missing"}, optional
        Default: ``--glshade-update[=missing]``, else ``GLSHADE_UPDATE_GOLDENS``.

    Returns
    -------
    dict
        The comparison's statistics; in update mode ``{"written": path, "outcome": ...}``
        for a written golden, or the statistics plus ``"outcome": "unchanged"``.

    Raises
    ------
    AssertionError
        A missing golden (naming the command that writes it), a golden used by two tests
        (naming both), or an :class:`~glshade.testing.ImageMismatch`.
    """
    __tracebackhide__ = True  # a failure shows the test's line and the message
    images.check_tolerances(tol_8bit, max_share, ssim)
    explicit = name is not None
    if name is None:
        name = _default_name()
    if golden_dir is None:
        if state.item() is None:
            raise SceneError("assert_matches_golden outside pytest needs golden_dir=")
        golden_dir = images.default_dir(GOLDEN_DIR)
    path = Path(golden_dir) / f"{images.slug(name)}.png"
    _claim(path, explicit)
    mode = update_mode(update)
    failures = path.parent.parent / images.FAILURE_DIR
    exists = path.is_file()
    unreadable = _unreadable(path) if exists else None
    if unreadable is not None and mode is None:
        raise AssertionError(
            f"golden image {path} {unreadable}; `pytest --glshade-update` replaces it with "
            "the current output"
        )
    if mode is not None and unreadable is not None:  # replaced, whichever update mode
        images.write_png_u8(path, images.image_uint8(image, encoding))
        _note("changed", path)
        return {"written": path, "outcome": "changed", "replaced": unreadable}
    if mode == "all" and exists:
        a, e = images.image_uint8(image, encoding), images.image_uint8(path)
        if a.shape == e.shape:
            ok, stats, _, _ = images.measure(a, e, tol_8bit, max_share, ssim)
            if ok:
                _note("unchanged", path)
                if failures.is_dir():
                    images.remove_stale(failures, images.slug(name))
                return {**stats, "outcome": "unchanged"}
    if mode == "all" or (mode == "missing" and not exists):
        images.write_png_u8(path, images.image_uint8(image, encoding))
        outcome = "changed" if exists else "new"
        _note(outcome, path)
        if failures.is_dir():
            images.remove_stale(failures, images.slug(name))
        return {"written": path, "outcome": outcome}
    if not exists:
        raise AssertionError(
            f"golden image {path} does not exist; run `pytest --glshade-update=missing` "
            "to write it from the current output, look at it, then commit it"
        )
    return images.assert_image_close(
        image,
        path,
        tol_8bit=tol_8bit,
        max_share=max_share,
        ssim=ssim,
        name=name,
        encoding=encoding,
        out_dir=failures,
    )


def _unreadable(path: Path) -> str | None:
    """Why the golden ``path`` cannot be read as an image, or None when it can."""
    try:
        images.image_uint8(path)
    except images.UnreadableImage as exc:
        return exc.reason
    return None


def golden_checker(folder: Path):
    """``check(image, name=None, **tolerances)``: :func:`assert_matches_golden` with its
    goldens in ``folder`` (the ``glshade_golden`` fixture)."""

    def check(image, name: str | None = None, **kwargs) -> dict:
        __tracebackhide__ = True
        kwargs.setdefault("golden_dir", folder)
        return assert_matches_golden(image, name, **kwargs)

    return check
