"""Headless context creation: backends, and the one error when none works."""

import pytest

from glshade.errors import BackendError
from glshade.gpu import context


def test_auto_lists_every_attempt_and_what_to_install(monkeypatch):
    def fail(name):
        raise RuntimeError(f"{name} says no")

    monkeypatch.setattr(context, "_create", fail)
    with pytest.raises(BackendError) as info:
        context.create_context("auto")
    msg = str(info.value)
    assert "egl: RuntimeError: egl says no" in msg
    assert "osmesa: RuntimeError: osmesa says no" in msg
    assert msg.index("egl:") < msg.index("osmesa:")  # tried in that order
    assert "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri" in msg and "libosmesa6" in msg


def test_unknown_backend_is_a_clear_error():
    with pytest.raises(BackendError, match="backend = 'vulkan' is not allowed; use one of"):
        context.create_context("vulkan")


def test_a_missing_osmesa_library_is_reported_with_its_name():
    with pytest.raises(BackendError, match="libOSMesa not found"):
        context.OSMesaLoader("libOSMesa-does-not-exist.so")
