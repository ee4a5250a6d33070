"""Shading methods as objects: the registry, hybrid and schlick (SPEC §6), and the clear
errors of a method that is wrong (name clash, bad GLSL, no numpy evaluation)."""

import numpy as np
import pytest
from helpers import PHONG_GLSL

import glshade
from glshade import Light, Material, RenderSettings, cpu
from glshade.errors import SceneError
from glshade.methods import MethodError, get_method, method_names, registry

# -- the registry -------------------------------------------------------------------------


def test_registry_lists_the_builtin_six_then_the_entry_points_with_their_origin():
    names = method_names()
    assert names[:6] == ("flat", "gouraud", "phong", "lee-jen", "walia-singh", "reference")
    assert {"hybrid", "schlick"} <= set(names)
    assert get_method("walia-singh").origin == "builtin"
    assert get_method("hybrid").origin.startswith("entry point glshade.methods.related:HYBRID")
    assert glshade.ALL_METHODS == names
    assert "reference" not in glshade.METHODS


def test_an_unknown_method_names_every_allowed_one():
    with pytest.raises(SceneError, match="render.method = 'cubic' is not allowed; use one of: "):
        RenderSettings(method="cubic")
    with pytest.raises(MethodError, match="schlick"):
        get_method("cubic")


def test_a_name_clash_is_refused_naming_both_origins(scratch_method, tmp_path):
    class Copy(glshade.Method):
        name = "phong"
        glsl = "phong.glsl"

    with pytest.raises(MethodError, match="'phong' from register_method clashes with .*builtin"):
        glshade.register_method(Copy())
    scratch_method("twice", PHONG_GLSL, tmp_path=tmp_path)

    class Again(glshade.Method):
        name = "twice"

    with pytest.raises(MethodError, match="clashes"):
        glshade.register_method(Again())


@pytest.mark.parametrize(
    ("name", "attrs", "match"),
    [
        ("Bad Name", {}, "lower-case letters"),
        ("ok", {"position": "sometimes"}, "position = 'sometimes'"),
        ("ok", {"replaces": frozenset({"ambient"})}, "replaces \\['ambient'\\]"),
    ],
)
def test_a_malformed_method_is_refused_with_what_is_wrong(name, attrs, match):
    cls = type("M", (glshade.Method,), {"name": name, **attrs})
    with pytest.raises(MethodError, match=match):
        glshade.register_method(cls())


def test_a_broken_entry_point_is_a_note_in_info_and_an_error_when_used(tmp_path, monkeypatch):
    dist = tmp_path / "brokenplugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: brokenplugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[glshade.methods]\nghost = no_such_module:METHOD\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        with pytest.warns(registry.PluginWarning, match="'ghost' of package 'brokenplugin'"):
            registry.reload()
        assert "ghost" not in method_names()
        why = registry.broken_entry_points()["ghost"]
        assert "no_such_module:METHOD (brokenplugin) failed to load: ModuleNotFoundError" in why
        with pytest.raises(MethodError, match="render.method = 'ghost': entry point"):
            RenderSettings(method="ghost")
        from glshade.tools.methods_info import methods_text

        assert "ghost          NOT LOADED" in methods_text()
    finally:
        monkeypatch.undo()
        registry.reload()
    assert "ghost" not in registry.broken_entry_points()


def test_schlick_rational_term_at_known_points():
    # x / (n - n x + x): 0 at 0, 1 at 1, and with n = 16 at x = 0.9: 0.9 / 2.5 = 0.36
    # (x^n = 0.185): the oracle's lighting with that term, on N = H
    L = Light(direction=(0.0, 0.0, -1.0))
    mat = Material(color=(0, 0, 0), ambient=0.0, diffuse=0.0, specular=1.0, shininess=16)
    n = 16.0
    term = lambda x: x / (n - n * x + x)  # noqa: E731
    for x, want in ((1.0, 1.0), (0.9, 0.36)):
        N = np.array([[np.sqrt(1 - x * x), 0.0, x]])
        got = cpu.lighting(N, np.zeros((1, 3)), (L,), mat, None, np.array([0, 0, 1.0]), False,
                           specular_term=term)  # fmt: skip
        assert got[0, 0] == pytest.approx(want, rel=1e-12)
