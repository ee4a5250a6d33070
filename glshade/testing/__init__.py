"""Test helpers for projects that render with glshade, registered as a pytest plugin.

The plugin is registered through the ``pytest11`` entry point, so installing glshade is
enough: ``pytest`` then knows the fixtures and options below. Outside pytest the functions
work as plain asserts. Loading the plugin imports neither numpy nor any GL module; the
helpers below are imported on first use.

Fixtures
--------
glshade_renderer (session)
    One headless :class:`~glshade.gpu.renderer.Renderer` for the whole run. Where no GL
    backend works the tests that use it are *skipped with the reason and an install hint*
    — or fail, when the environment variable ``GLSHADE_REQUIRE_GL=1`` is set (CI sets it,
    so a broken GL can never pass as skipped).
glshade_gl (function)
    The same renderer, made current, with ``ctx.error == "GL_NO_ERROR"`` asserted before
    and after the test and every GL state a test can touch reset after it.
glshade_golden (function)
    ``glshade_golden(image, name=None, **tolerances)``: :func:`assert_matches_golden` with
    the goldens beside the requesting test's file.

Options
-------
``--glshade-update``
    Write the golden images that :func:`assert_matches_golden` compares against: new ones
    and those the image no longer matches; goldens that still match are kept. The summary
    counts new, changed and unchanged goldens and lists the written ones (merged over
    pytest-xdist workers). ``--glshade-update=missing`` writes only absent goldens.
    Goldens live in ``golden/`` beside the test file, as 8-bit PNG, named after the test
    unless a name is given.
``--glshade-summary=PATH``
    Where the run's HTML page of image failures goes (default
    ``<rootdir>/glshade-failures/summary.html``; removed by a run without failures, only
    if glshade wrote it).

At the end of a full run (nothing filtered, every test beside a ``golden/`` folder run and
passed) the goldens no test used are listed; ``--glshade-update`` removes them. A golden
that is not a readable image (a Git LFS pointer) fails its check saying so, and
``--glshade-update`` replaces it. Using ``ssim=`` without scikit-image (the extra
``glshade[ssim]``) is an error when the test module is collected.

Images compare in 8-bit steps (:func:`assert_image_close`) or by SSIM (``ssim=``); on a
mismatch the actual image, the expected image and a diff (heat map with a colour bar, the
tolerance marked) are written to ``glshade-failures/`` beside the test file, and removed
again once the comparison passes.

``GLSHADE_BACKEND`` (``auto``, ``egl``, ``osmesa``) picks the backend, validated by
:mod:`glshade.env` like every ``GLSHADE_*`` variable. :class:`GLObjectTracker` counts the GL
objects a context creates and never releases (the leak checks of ``benchmarks/memory.py``
and ``tests/test_batch.py``).
"""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

from glshade import env
from glshade.errors import EnvError
from glshade.testing import state
from glshade.testing.gl import glshade_gl, glshade_renderer  # noqa: F401  (fixtures)

#: public name -> the submodule that defines it (imported on first use, PEP 562)
_EXPORTS = {
    "GLObjectTracker": "gl",
    "make_renderer": "gl",
    "renderer_cache_sizes": "gl",
    "renderer_cached_objects": "gl",
    "rss_bytes": "gl",
    "ImageMismatch": "images",
    "assert_image_close": "images",
    "image_uint8": "images",
    "assert_matches_golden": "golden",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


@pytest.fixture
def glshade_golden(request):
    """``glshade_golden(image, name=None, **tolerances)``: the golden check, with goldens
    in ``golden/`` beside the requesting test's file."""
    from glshade.testing.golden import golden_checker

    return golden_checker(Path(request.path).parent / state.GOLDEN_DIR)


# --- pytest hooks ------------------------------------------------------------------------

_UPDATE_FLAG = "--glshade-update"


def pytest_addoption(parser) -> None:
    group = parser.getgroup("glshade")
    group.addoption(
        _UPDATE_FLAG,
        nargs="?",
        const="all",
        default=None,
        metavar="all|missing",
        dest="glshade_update",
        help="write the golden images of assert_matches_golden instead of comparing: "
        "new and changed ones (all, the default), or only absent ones (=missing)",
    )
    group.addoption(
        "--glshade-summary",
        default=None,
        metavar="PATH",
        dest="glshade_summary",
        help="the HTML page of the run's image failures "
        "(default: <rootdir>/glshade-failures/summary.html)",
    )


@pytest.hookimpl(tryfirst=True)
def pytest_load_initial_conftests(early_config, parser, args) -> None:
    # A bare --glshade-update must not take the next argument (a test path) as its
    # value: only --glshade-update=missing gives one. (The option has no argparse
    # choices, so that the parse before this hook, which does take the path, passes.)
    if _UPDATE_FLAG in args:
        import copy

        args[:] = [f"{_UPDATE_FLAG}=all" if a == _UPDATE_FLAG else a for a in args]
        early_config.known_args_namespace = parser.parse_known_args(
            args, namespace=copy.copy(early_config.option)
        )


def pytest_configure(config) -> None:
    try:
        env.check()
    except EnvError as exc:
        raise pytest.UsageError(f"glshade: {exc}") from None
    mode = config.getoption("glshade_update", None)
    if mode is not None and mode not in state.UPDATE_MODES:
        raise pytest.UsageError(
            f"glshade: --glshade-update={mode} is not allowed; use --glshade-update "
            "(all: new and changed goldens) or --glshade-update=missing"
        )
    state.push_config(config)


def pytest_unconfigure(config) -> None:
    state.pop_config(config)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    state.push_item(item)
    try:
        return (yield)
    finally:
        state.pop_item()


@pytest.hookimpl(wrapper=True)
def pytest_make_collect_report(collector):
    """A test module that compares with ``ssim=`` where scikit-image is missing is a
    collection error saying what to install, not a failure deep in each test."""
    report = yield
    if isinstance(collector, pytest.Module) and report.passed:
        from glshade.testing.needs import ssim_without_skimage

        why = ssim_without_skimage(Path(collector.path))
        if why:
            report.outcome = "failed"
            report.longrepr = why
            report.result = []
    return report


def pytest_runtest_logreport(report) -> None:
    """Each test's outcome, on the process that reports (the xdist controller, or the run
    itself): whether its goldens were surely reached, for the unused-golden check."""
    cfg = state.config()
    rec = state.record(cfg)
    if rec is None or state.is_worker(cfg) or report.when not in ("setup", "call", "teardown"):
        return
    if report.failed:
        rec.note_outcome(report.nodeid, "failed")
    elif report.skipped:
        rec.note_outcome(report.nodeid, "skipped")
    elif report.when == "call" or report.nodeid not in rec.outcomes:
        rec.note_outcome(report.nodeid, "passed")


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item) -> None:
    # each run of a test (pytest-rerunfailures runs one item's protocol again) starts with
    # its unnamed checks numbered from 0 and no golden checked yet
    state.fresh_run(item)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    report = yield
    rec = state.record(item.config)
    if rec is not None:
        pending = rec.pending.pop(item.nodeid, [])
        if report.failed:
            rec.failures.extend(pending)
    return report


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error) -> None:
    """pytest-xdist, on the controller: take a finished worker's record."""
    rec = state.record(node.config)
    wire = getattr(node, "workeroutput", {}).get("glshade")
    if rec is not None and wire:
        rec.merge(wire)


def pytest_sessionfinish(session, exitstatus) -> None:
    config = session.config
    rec = state.record(config)
    if rec is None:
        return
    if state.is_worker(config):
        config.workeroutput["glshade"] = rec.to_wire()
        return
    from glshade.testing import report, unused

    path = report.summary_path(config)
    if rec.failures:
        report.write_html(path, rec.failures)
    elif path.is_file() and report.is_summary(path):
        path.unlink()  # an earlier run's failures: stale now (never a file glshade did not write)
        try:
            path.parent.rmdir()  # only when now empty
        except OSError:
            pass
    if unused.full_run(config, session) and exitstatus != pytest.ExitCode.INTERRUPTED:
        found = unused.unused_goldens(rec, config)
        rec.unused = [str(p) for p in found]
        if found and state.update_mode() == "all":
            for p in found:
                p.unlink(missing_ok=True)
            rec.removed = True
    if rec.duplicates() and session.exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    rec = state.record(config)
    if rec is None:
        return
    from glshade.testing import report

    lines = report.terminal_lines(rec, state.update_mode(), report.summary_path(config))
    if lines:
        terminalreporter.section("glshade")
        for line in lines:
            terminalreporter.write_line(line)
