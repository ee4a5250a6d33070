"""Method plugins (entry points of ``glshade.methods``) that cannot take glshade down: a
broken one is skipped with one warning naming its package and the reason and listed by
``glshade info``; a plugin's defines are its own; every requested method is measured or
refused with a reason."""

from __future__ import annotations

import argparse
import textwrap
import warnings

import numpy as np
import pytest

from glshade import Camera, Light, RenderSettings, Scene, SceneMesh, builtin
from glshade.errors import GlshadeError, RenderError
from glshade.methods import get_method, method_names, registry
from glshade.methods.registry import PluginWarning
from glshade.tools.cli import main
from glshade.tools.methods_info import methods_info, methods_text

PHONG_GLSL = """
smooth VARYING vec3 v_n;
#if defined VERTEX_SHADER
void method_vertex(vec3 position, float W) { v_n = in_normal * W; }
#elif defined FRAGMENT_SHADER
vec3 method_shade(vec3 b, vec3 p, float inv_w) { return shade_normal(normalize(v_n), p); }
#endif
"""

HEAD = """
import glshade

class Phongish(glshade.Method):
    description = "phong, from a plugin"
    glsl = "plug.glsl"
    vertex_normal = True
"""

#: the plugins: name -> (module body after HEAD, entry-point object, reason in the warning)
BROKEN = {
    "needy": (
        "class Needy(Phongish):\n    name = 'needy'\n    def __init__(self, x):\n        pass\n",
        "Needy",
        "TypeError",
    ),
    "noreplace": (
        "class NoReplace(Phongish):\n    name = 'noreplace'\n    replaces = None\n"
        "METHOD = NoReplace()\n",
        "METHOD",
        "replaces = None",
    ),
    "raising": (
        "class Raising(Phongish):\n    @property\n    def name(self):\n"
        "        raise RuntimeError('no name today')\nMETHOD = Raising.__new__(Raising)\n",
        "METHOD",
        "RuntimeError: no name today",
    ),
    "ghost": (None, "METHOD", "ModuleNotFoundError"),
}


def _install(tmp_path, name: str, body: str | None, obj: str) -> str:
    """A plugin package ``plug_<name>`` (distribution ``glshade-plug-<name>``) with its
    entry point, importable from ``tmp_path``; returns the distribution name."""
    module = f"plug_{name}"
    if body is not None:
        pkg = tmp_path / module
        pkg.mkdir()
        (pkg / "__init__.py").write_text(textwrap.dedent(HEAD) + body)
        (pkg / "plug.glsl").write_text(PHONG_GLSL)
    else:
        module = "no_such_module_at_all"
    dist_name = f"glshade-plug-{name}"
    dist = tmp_path / f"{dist_name.replace('-', '_')}-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist_name}\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[glshade.methods]\n{name} = {module}:{obj}\n")
    return dist_name


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """Install some plugins (name -> module body, object) and reload the registry; the
    registry is reloaded without them after the test."""

    def install(**specs):
        dists = {n: _install(tmp_path, n, body, obj) for n, (body, obj) in specs.items()}
        monkeypatch.syspath_prepend(str(tmp_path))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            registry.reload()
        return dists, [w for w in caught if issubclass(w.category, PluginWarning)]

    yield install
    monkeypatch.undo()
    registry.reload()


@pytest.mark.parametrize("name", list(BROKEN))
def test_a_broken_plugin_is_skipped_with_one_warning_naming_package_and_reason(plugins, name):
    body, obj, reason = BROKEN[name]
    dists, caught = plugins(**{name: (body, obj)})
    assert len(caught) == 1
    msg = str(caught[0].message)
    assert repr(dists[name]) in msg and reason in msg and repr(name) in msg
    assert name not in method_names()
    assert {"phong", "walia-singh", "pn-triangles"} <= set(method_names())  # the rest load
    assert reason in methods_info()["broken entry points"][name]
    assert f"{name:14s} NOT LOADED" in methods_text()
    with pytest.raises(GlshadeError, match=reason):
        RenderSettings(method=name)


def test_every_command_runs_beside_a_broken_plugin(plugins, tmp_path, capsys):
    plugins(**{n: BROKEN[n][:2] for n in BROKEN})
    out = tmp_path / "p.png"
    assert main(["render", "--builtin", "sphere", "--method", "phong", "--size", "24x24",
                 "-o", str(out)]) == 0  # fmt: skip
    assert out.stat().st_size > 100
    assert main(["info"]) == 0
    text = capsys.readouterr().out
    for n in BROKEN:
        assert f"{n:14s} NOT LOADED" in text


def test_a_requested_broken_plugin_is_refused_with_its_reason(plugins):
    from glshade.tools import bench

    plugins(needy=BROKEN["needy"][:2])
    p = argparse.ArgumentParser()
    bench.configure_parser(p)
    with pytest.raises(GlshadeError, match="--methods = 'needy': .*TypeError"):
        bench.run(p.parse_args(["--quick", "--methods", "phong,needy"]))


def _scene(method):
    return Scene(
        (SceneMesh(builtin("icosphere", level=2)),),
        (Light(direction=(-1, -1, -1)),),
        Camera("orthographic", eye=(0, 0, 4), height=2.4),
        RenderSettings(method=method, size=(32, 32), samples=0),
    )


def test_a_plugin_named_walia_leaves_walia_singh_alone(plugins, glshade_gl):
    before = glshade_gl.render(_scene("walia-singh")).color
    body = "class Walia(Phongish):\n    name = 'walia'\nMETHOD = Walia()\n"
    _, caught = plugins(walia=(body, "METHOD"))
    assert not caught
    assert get_method("walia").select_define == "PLUGIN_WALIA"
    assert get_method("walia-singh").select_define == "METHOD_WALIA"
    after = glshade_gl.render(_scene("walia-singh")).color
    assert np.array_equal(before, after)
    walia = glshade_gl.render(_scene("walia")).color
    assert np.array_equal(walia, glshade_gl.render(_scene("phong")).color)  # phong's GLSL


def test_a_plugin_cannot_take_a_builtin_define(plugins, glshade_gl):
    body = (
        "class Sneaky(Phongish):\n    name = 'sneaky'\n    define = 'METHOD_PHONG'\n"
        "    def defines(self, variant):\n        return {'N_DIR': 3}\nMETHOD = Sneaky()\n"
    )
    plugins(sneaky=(body, "METHOD"))
    assert get_method("sneaky").select_define == "PLUGIN_SNEAKY"  # its define= is ignored
    with pytest.raises(RenderError, match="define 'N_DIR' belongs to glshade"):
        glshade_gl.render(_scene("sneaky"))
    assert glshade_gl.render(_scene("phong")).mask.any()  # phong still selects phong


def test_bench_refuses_a_method_that_cannot_render_before_measuring(plugins, tmp_path):
    from glshade.tools import bench

    body = "class Typo(Phongish):\n    name = 'typo'\n    glsl = 'typo.glsl'\nMETHOD = Typo()\n"
    plugins(typo=(body, "METHOD"))
    (tmp_path / "plug_typo" / "typo.glsl").write_text(PHONG_GLSL.replace("p); }", "p) + x; }"))
    p = argparse.ArgumentParser()
    bench.configure_parser(p)
    args = p.parse_args(["--quick", "--methods", "phong,typo", "-o", str(tmp_path / "out")])
    with pytest.raises(GlshadeError, match="--methods: cannot measure typo: method 'typo'"):
        bench.run(args)
    assert not (tmp_path / "out" / "bench.json").exists()  # nothing half measured


def test_the_report_says_which_requested_methods_a_sweep_leaves_out(tmp_path):
    from glshade.tools import bench

    p = argparse.ArgumentParser()
    bench.configure_parser(p)
    out = tmp_path / "out"
    argv = ["--quick", "--size", "32", "--methods", "flat,hybrid", "--only", "resolution"]
    assert bench.run(p.parse_args([*argv, "--no-progress", "--no-plots", "-o", str(out)])) == 0
    text = (out / "summary.md").read_text()
    assert "Not measured: flat in the resolution sweep (lit once per triangle" in text
