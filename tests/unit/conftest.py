"""tests/unit stays numpy only: a unit test that makes a GL context fails, naming where it
belongs, and collecting only unit tests must not import moderngl (so the inner loop runs
on a machine without Mesa or a GL driver)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from glshade.gpu import context as _context

UNIT = Path(__file__).resolve().parent


@pytest.fixture(autouse=True)
def _no_gl_context(monkeypatch):
    """Where glshade makes a moderngl context, fail instead (a test of the no-GL paths
    patches it again, with its own simulated failure)."""

    def refuse(*args, **kwargs):
        pytest.fail(
            "a test in tests/unit made a GL context: it belongs in tests/gpu", pytrace=False
        )

    monkeypatch.setattr(_context, "_create", refuse)


def pytest_collection_finish(session) -> None:
    paths = {Path(item.path).resolve() for item in session.items}
    only_unit = paths and all(UNIT in p.parents for p in paths)
    if only_unit and "moderngl" in sys.modules:
        raise pytest.UsageError(
            "collecting tests/unit imported moderngl: a unit test module (or what it "
            "imports at module level) reaches GL code; import it inside a tests/gpu test"
        )
