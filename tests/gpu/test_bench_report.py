"""The bench's report: report.html (self-contained), tables that show only what was
measured, spread beside medians, readable plots; and compare's heat scales."""

from __future__ import annotations

import argparse
import base64
import re

import numpy as np
import pytest
from helpers import EXAMPLES

from glshade import Camera, Light, Material, RenderSettings, Scene, SceneMesh, builtin
from glshade.errors import GlshadeError, SceneError
from glshade.tools import bench
from glshade.tools.bench import plots, report, tables
from glshade.tools.cli import main


def _row(method, frame=10.0, **kw):
    row = {
        "method": method,
        "against": "reference",
        "surface": "sphere",
        "level": 8,
        "triangles": 100,
        "size": 64,
        "lights": 1,
        "frame_ms": frame,
        "frame_ms_min": frame - 1.5,
        "frame_ms_max": frame + 2.5,
        "samples": 3,
        "setup_s": 1e-3,
        "err_rmse": 2 / 255,
        "err_max": 9 / 255,
        "err_p99": 5 / 255,
        "err_over_step": 0.25,
        "tri_texture": False,
        "bytes_per_tri": 48,
        "relight_s": 2e-4,
    }
    row.update(kw)
    return row


def _results(rows, **meta):
    m = {
        "methods": sorted({r["method"] for r in rows}),
        "machine": "llvmpipe (test), 2 cores",
        "platform": "Linux-test",
        "numpy": "2",
        "config": {"size": 64, "rounds": 3, "frames": 1},
        "baseline_frame_ms": 0.5,
        "renderer_limits": {"renderer": "llvmpipe (LLVM 15)", "version": "4.5 Mesa"},
        "command": "glshade bench --quick -o out",
    }
    m.update(meta)
    return {"meta": m, "tessellation": rows}


def test_no_lee_jen_column_when_lee_jen_was_not_measured():
    rows = [_row("phong"), _row("pn-triangles", ratio_phong=1.1)]
    text = tables.summary_markdown(bench.report.add_analysis(_results(rows)))
    assert "/ lee-jen" not in text and "nan" not in text
    assert "/ phong" in text  # phong was measured: its ratio column stays
    rows += [_row("lee-jen", ratio_phong=1.2, ratio_lee_jen=1.0)]
    assert "/ lee-jen" in tables.summary_markdown(bench.report.add_analysis(_results(rows)))


def test_medians_come_with_their_range():
    text = tables.summary_markdown(bench.report.add_analysis(_results([_row("phong", 12.0)])))
    assert "12.00 (10.50–14.50)" in text  # median (fastest–slowest round)


def test_a_mesh_run_says_what_its_errors_are_against_and_has_no_internal_targets():
    mesh_rows = [_row("phong", against="phong", surface="teapot"), _row("hybrid", against="phong")]
    setup = [
        {
            "method": "phong",
            "camera": "auto",
            "triangles": 992,
            "setup_tri_per_s": 2e6,
            "numpy_setup_s_min": 992 / 3e6,
            "numpy_setup_s_max": 992 / 1e6,
            "relight_applies": False,
            "peak_bytes_per_tri": 100.0,
            "upload_bytes_per_tri": 48.0,
            "prepare_tri_per_s": 1e6,
            "gl_relight_tri_per_s": 5e6,
        }
    ]
    results = {"meta": _results([])["meta"], "mesh": mesh_rows, "mesh-setup": setup}
    text = tables.summary_markdown(results)
    assert "against `phong`" in text and "RMSE vs phong" in text
    assert "reference" not in text  # no builtin sweep ran: nothing was against reference
    assert "Targets on" not in text and "2-core" not in text
    assert "2.00 (1.00–3.00)" in text  # setup throughput with its range


def test_walia_singh_sentences_only_when_it_was_measured():
    rows = [_row("phong"), _row("lee-jen", ratio_phong=1.0, ratio_lee_jen=1.0)]
    results = bench.report.add_analysis(_results(rows))
    results["lights"] = [_row("phong", lights=n) for n in (1, 2)]
    text = tables.summary_markdown(results)
    assert "walia-singh" not in text


def test_report_html_is_one_self_contained_page(tmp_path):
    rows = [_row(m, 10.0 + i, level=lv, triangles=100 * lv, err_rmse=(3 - i) / 255 / lv)
            for i, m in enumerate(("phong", "pn-triangles")) for lv in (1, 2, 4)]  # fmt: skip
    results = bench.report.add_analysis(_results(rows))
    heat = {"sphere-2": [(m, np.zeros((8, 8)), np.ones((8, 8, 4))) for m in ("phong", "pn")]}
    report.write_all(results, heat, tmp_path, plots=True)
    page = (tmp_path / "report.html").read_text()
    assert page.startswith("<!doctype html>")
    # nothing it points at lives outside the file: every src is a data URI
    srcs = re.findall(r'src="([^"]*)"', page)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert not re.findall(r'href="', page)
    # the error plots and the heat maps, embedded as the PNGs written beside it
    embedded = {base64.b64decode(s.split(",", 1)[1]) for s in srcs}
    for name in ("bench-error-time.png", "bench-error-triangles.png", "errors/sphere-2.png"):
        assert (tmp_path / name).read_bytes() in embedded, name
    assert "glshade bench --quick -o out" in page  # the command line
    assert "llvmpipe (LLVM 15)" in page and "4.5 Mesa" in page  # the GL renderer
    assert "<table>" in page and "pn-triangles" in page and "10.00 (8.50–12.50)" in page


def test_error_time_plot_labels_a_range_under_a_decade():
    matplotlib = pytest.importorskip("matplotlib", reason="the bench plots need matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([8.0, 13.0, 21.0, 38.0], [1, 2, 3, 4])
    ax.set_xscale("log")
    plots._plain_log_ticks(matplotlib, ax)
    fig.canvas.draw()
    lo, hi = ax.get_xlim()
    shown = [t.get_text() for t in ax.get_xticklabels() if lo <= t.get_position()[0] <= hi]
    plt.close(fig)
    assert {"10", "20"} <= set(shown)


def test_heat_map_tiles_are_titled_by_method_so_no_title_is_cut(tmp_path, monkeypatch):
    got = {}
    import glshade.imaging.grid as image

    real = image.grid

    def spy(images, labels=None, **kw):
        got["labels"], got["rows"] = list(labels), kw.get("row_titles")
        return real(images, labels, **kw)

    monkeypatch.setattr(image, "grid", spy)
    tiles = [(m, np.zeros((128, 128)), np.ones((128, 128, 4))) for m in ("bishop-weimer", "pn")]
    plots.write_heatmaps({"wave-8": tiles}, tmp_path)
    assert got["labels"] == ["bishop-weimer", "pn", "bishop-weimer", "pn"]
    assert got["rows"] == ["wave-8", "error 0-8/255"]
    from PIL import Image, ImageDraw

    draw = ImageDraw.Draw(Image.new("RGB", (8, 8)))
    font = image._load_font(12)
    assert all(draw.textlength(t, font=font) <= 128 for t in got["labels"])


def _args(*argv):
    p = argparse.ArgumentParser()
    bench.configure_parser(p)
    return p.parse_args(list(argv))


def test_bench_refuses_reference_on_a_mesh_file_instead_of_dropping_it(tmp_path):

    mesh = EXAMPLES / "teapot.obj"
    argv = ["--quick", "--no-progress", "--mesh", str(mesh), "--methods", "reference,phong"]
    with pytest.raises(GlshadeError, match="reference needs the exact normals"):
        bench.run(_args(*argv, "-o", str(tmp_path / "b")))


def test_bench_command_line_is_recorded():
    args = _args("--quick", "--methods", "phong,pn-triangles", "-o", "my dir")
    assert bench.cli.command_line(args) == (
        "glshade bench --quick --methods phong,pn-triangles -o 'my dir'"
    )


def test_quick_bench_of_the_literature_methods_writes_report_html(tmp_path, capsys):
    out = tmp_path / "DIR"
    argv = ["bench", "--quick", "--methods", "pn-triangles,bishop-weimer,walia-singh"]
    argv += ["--no-progress", "--only", "tessellation,lights", "-o", str(out)]
    assert main(argv) == 0
    page = (out / "report.html").read_text()
    for m in ("pn-triangles", "bishop-weimer", "walia-singh"):
        assert f"<td>{m}</td>" in page
    assert "/ lee-jen" not in page and "/ phong" not in page and ">nan<" not in page
    assert page.count("data:image/png;base64,") >= 3
    assert "glshade bench --quick --only tessellation,lights" in page


# -- compare's heat scales -----------------------------------------------------------------


def _sphere_scene():
    return Scene(
        (SceneMesh(builtin("sphere"), material=Material(specular=0.5, shininess=20)),),
        (Light(direction=(-1, -1, -1)),),
        Camera("orthographic", eye=(0, 0, 4), height=2.4),
        RenderSettings(size=(48, 48), samples=0),
    )


def test_compare_scales_each_column_to_itself_by_default(glshade_gl):
    from glshade.tools.compare import compare

    scene = _sphere_scene()
    res = compare(scene, ["flat", "phong"], "reference", renderer=glshade_gl)
    for m in ("flat", "phong"):
        assert res.scales[m] == pytest.approx(res.stats[m]["max"])
    assert res.stats["flat"]["max"] > 2 * res.stats["phong"]["max"]  # flat is far off...
    shared = compare(scene, ["flat", "phong"], "reference", renderer=glshade_gl, scale="shared")
    assert set(shared.scales.values()) == {res.stats["flat"]["max"]}  # ...and would dim phong
    robust = compare(scene, ["flat", "phong"], "reference", renderer=glshade_gl, scale="robust")
    ref = res.images["reference"].mask
    for m in ("flat", "phong"):
        vals = res.diffs[m][res.images[m].mask & ref]
        assert robust.scales[m] == pytest.approx(np.percentile(vals, 99.0))
    fixed = compare(scene, ["flat", "phong"], "reference", renderer=glshade_gl, vmax=4 / 255)
    assert set(fixed.scales.values()) == {4 / 255}
    with pytest.raises(SceneError, match="heat-map scale 'log'"):
        compare(scene, ["phong"], "reference", renderer=glshade_gl, scale="log")


def test_compare_cli_takes_the_heat_scale(tmp_path, capsys):
    out = tmp_path / "g.png"
    argv = ["compare", "--builtin", "sphere", "--size", "32x32", "--methods", "flat,phong"]
    assert main([*argv, "--heat-scale", "robust", "-o", str(out)]) == 0
    assert out.stat().st_size > 500
