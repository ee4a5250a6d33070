"""Which GPU a job runs on: ``--device N`` / ``GLSHADE_EGL_DEVICE`` pick the EGL device,
``glshade info`` lists the devices, ``batch --devices`` spreads its workers; an index
that does not exist is one error naming how many there are. (This machine has one EGL
device, Mesa llvmpipe: the index-0 path and the error are what can be checked here.)"""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import cli, one_error_line

from glshade.errors import BackendError, GlshadeError
from glshade.gpu import context


def _egl_or_skip():
    devices = context.egl_devices()
    if not devices:
        pytest.skip("no EGL on this machine (the device options are EGL's)")
    return devices


def test_the_devices_are_listed_with_their_renderer():
    devices = _egl_or_skip()
    assert [d["device"] for d in devices] == list(range(len(devices)))
    gl = context.create_context("egl", 0)
    try:
        assert gl.info["renderer"] == devices[0]["renderer"] and gl.info["device"] == 0
    finally:
        gl.release()
    p = cli("info", "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["egl_devices"] == devices
    text = cli("info").stdout
    assert f"egl device 0{' ' * 20}" in text and devices[0]["renderer"] in text


def test_a_device_that_does_not_exist_is_one_error_naming_how_many():
    n = len(_egl_or_skip())
    with pytest.raises(BackendError, match=rf"EGL device {n} does not exist: .* has {n} EGL"):
        context.create_context("auto", n)
    p = cli("render", "--builtin", "sphere", "-o", "x.png", "--device", str(n))
    one_error_line(p, f"EGL device {n} does not exist", f"{n} EGL device")
    p = cli("render", "--builtin", "sphere", "-o", "x.png", env={"GLSHADE_EGL_DEVICE": str(n)})
    one_error_line(p, f"EGL device {n} does not exist")
    p = cli("batch", "builtin:sphere", "-o", "/tmp/none", "--devices", f"0,{n}")
    one_error_line(p, f"EGL device {n} does not exist")


@pytest.mark.parametrize("value", ["one", "-1", "1.5"])
def test_a_bad_device_variable_is_one_error(value, monkeypatch):
    monkeypatch.setenv("GLSHADE_EGL_DEVICE", value)
    with pytest.raises(GlshadeError, match="GLSHADE_EGL_DEVICE=.* is not allowed; use a whole"):
        context.create_context()
    with pytest.raises(BackendError, match="osmesa, which has no devices"):
        context.create_context("osmesa", 0)


def test_device_zero_renders_as_the_default(tmp_path):
    _egl_or_skip()
    a, b = tmp_path / "a.npy", tmp_path / "b.npy"
    args = ["render", "--builtin", "sphere", "--size", "32x24", "--samples", "0"]
    assert cli(*args, "-o", a, "--backend", "egl").returncode == 0
    p = cli(*args, "-o", b, env={"GLSHADE_EGL_DEVICE": "0"})
    assert p.returncode == 0, p.stderr
    assert np.count_nonzero(np.load(a)[..., 3]) > 100
    assert np.load(a).tobytes() == np.load(b).tobytes()
    out = tmp_path / "batch"
    p = cli("batch", "builtin:sphere", "-o", out, "--views", "2", "--size", "16x16",
            "--devices", "0,0", "--workers", "2", "-q")  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "EGL devices 0,0" in p.stderr
    assert len(list(out.glob("*.png"))) == 2
