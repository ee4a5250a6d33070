"""glshade.env: every GLSHADE_* variable read in one place, each bad value a one-line error."""

from __future__ import annotations

from glshade.tools import cli


def test_the_cli_refuses_a_bad_variable_before_doing_anything(monkeypatch, capsys):
    monkeypatch.setenv("GLSHADE_BACKEND", "vulkan")
    assert cli.main(["info"]) == 2
    err = capsys.readouterr().err
    assert err == (
        "glshade: error: GLSHADE_BACKEND='vulkan' is not allowed; use one of: auto, egl, osmesa\n"
    )
