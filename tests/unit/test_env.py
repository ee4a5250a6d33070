"""glshade.env: every GLSHADE_* variable read in one place, each bad value a one-line error."""

from __future__ import annotations

import re

import pytest
from helpers import ROOT

from glshade import env
from glshade.errors import EnvError, GlshadeError


def test_defaults_when_unset_or_blank():
    assert env.get("GLSHADE_BACKEND", {}) == "auto"
    assert env.get("GLSHADE_BACKEND", {"GLSHADE_BACKEND": "  "}) == "auto"
    assert env.get("GLSHADE_REQUIRE_GL", {}) is False
    assert env.get("GLSHADE_THREADS", {}) is None
    assert env.get("GLSHADE_UPDATE_GOLDENS", {}) is None


@pytest.mark.parametrize(
    ("name", "text", "value"),
    [
        ("GLSHADE_BACKEND", "EGL", "egl"),
        ("GLSHADE_BACKEND", " osmesa ", "osmesa"),
        ("GLSHADE_REQUIRE_GL", "1", True),
        ("GLSHADE_REQUIRE_GL", "true", True),
        ("GLSHADE_REQUIRE_GL", "Off", False),
        ("GLSHADE_THREADS", "3", 3),
        ("GLSHADE_UPDATE_GOLDENS", "1", "all"),
        ("GLSHADE_UPDATE_GOLDENS", "missing", "missing"),
        ("GLSHADE_UPDATE_GOLDENS", "0", None),
    ],
)
def test_allowed_values_parse(name, text, value):
    assert env.get(name, {name: text}) == value


@pytest.mark.parametrize(
    ("name", "text", "allowed"),
    [
        ("GLSHADE_BACKEND", "vulkan", "one of: auto, egl, osmesa"),
        ("GLSHADE_REQUIRE_GL", "2", "1 or 0 (also true/false, yes/no, on/off)"),
        ("GLSHADE_THREADS", "0", "a whole number from 1 up"),
        ("GLSHADE_THREADS", "many", "a whole number from 1 up"),
        ("GLSHADE_UPDATE_GOLDENS", "yes", "1 or all (write every golden), missing"),
    ],
)
def test_bad_values_name_variable_value_and_allowed_values(name, text, allowed):
    with pytest.raises(EnvError) as info:
        env.get(name, {name: text})
    message = str(info.value)
    assert message.startswith(f"{name}={text!r} is not allowed; use {allowed}")
    assert "\n" not in message and isinstance(info.value, GlshadeError)


def test_check_refuses_unknown_names_and_lists_the_known_ones():
    with pytest.raises(EnvError) as info:
        env.check({"GLSHADE_BAKEND": "egl", "HOME": "/root"})
    message = str(info.value)
    assert message.startswith("unknown environment variable GLSHADE_BAKEND; glshade reads ")
    for name in ("GLSHADE_BACKEND", "GLSHADE_REQUIRE_GL", "GLSHADE_THREADS"):
        assert name in message
    values = env.check({"GLSHADE_THREADS": "2", "PATH": "/bin"})
    assert values["GLSHADE_THREADS"] == 2 and values["GLSHADE_BACKEND"] == "auto"
    with pytest.raises(EnvError, match="GLSHADE_BACKEND='gl' is not allowed"):
        env.check({"GLSHADE_BACKEND": "gl"})


def test_every_declared_variable_is_described():
    rows = env.describe()
    assert [r[0] for r in rows] == sorted(env.VARIABLES)
    assert all(allowed and doc for _, allowed, doc in rows)


def test_the_plugin_refuses_a_bad_backend_instead_of_skipping(pytester, monkeypatch):
    monkeypatch.delenv("GLSHADE_REQUIRE_GL", raising=False)
    monkeypatch.setenv("GLSHADE_BACKEND", "vulkan")
    pytester.makepyfile(
        test_gl="""
        def test_needs_gl(glshade_renderer):
            pass
        """
    )
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(
        ["*glshade: GLSHADE_BACKEND='vulkan' is not allowed; use one of: auto, egl, osmesa*"]
    )
    assert "skipped" not in result.stdout.str()


def test_docs_testing_md_lists_every_declared_variable():

    doc = (ROOT / "docs" / "testing.md").read_text()
    rows = re.findall(r"^\| `(GLSHADE_[A-Z_]+)` \|", doc, flags=re.M)
    assert rows == sorted(env.VARIABLES)
