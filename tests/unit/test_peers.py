"""benchmarks/peers.py's table: ratios point the right way for rates and for times, and a
peer that is missing says so (the timing itself is a benchmark, never a test)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from helpers import ROOT

PATH = ROOT / "benchmarks" / "peers.py"


@pytest.fixture(scope="module")
def peers():
    spec = importlib.util.spec_from_file_location("peers", PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_table_ratios_and_missing_peers(peers):
    result = {
        "engines": ["glshade:walia-singh", "pyrender", "pyvista"],
        "jobs": [
            {
                "label": "views, frames/s",
                "unit": "fps",
                "cells": {
                    "glshade:walia-singh": {"median": 100.0},
                    "pyrender": {"median": 25.0},
                    "pyvista": None,
                },
            },
            {
                "label": "move, ms",
                "unit": "ms",
                "cells": {
                    "glshade:walia-singh": {"median": 200.0},
                    "pyrender": {"median": 800.0},
                    "pyvista": None,
                },
            },
        ],
    }
    rows = peers.table(result).splitlines()
    assert rows[2] == "| views, frames/s | 100.0 | 25.0 (0.25×) | not installed |"
    assert rows[3] == "| move, ms | 200.0 | 800.0 (0.25×) | not installed |"


def test_orbit_frames_the_mesh_at_the_field_of_view(peers):
    rng = np.random.default_rng(0)
    v = rng.normal(size=(500, 3)) + [1.0, 2.0, 3.0]
    eyes, target, radius = peers.orbit(v, 12)
    lo, hi = v.min(axis=0), v.max(axis=0)
    np.testing.assert_allclose(target, 0.5 * (lo + hi))
    d = np.linalg.norm(np.array(eyes) - target, axis=1)
    np.testing.assert_allclose(d, radius / np.sin(np.radians(peers.FOV / 2)) / 0.9)
    c2w = peers.look_at_c2w(eyes[3], target, (0, 1, 0))
    fwd = np.subtract(target, eyes[3])
    np.testing.assert_allclose(-c2w[:3, 2], fwd / np.linalg.norm(fwd))
    np.testing.assert_allclose(c2w[:3, :3].T @ c2w[:3, :3], np.eye(3), atol=1e-12)
