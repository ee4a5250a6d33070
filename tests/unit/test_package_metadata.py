"""What a wheel built from pyproject.toml holds: every subpackage of glshade, and the PEP 561
marker that tells a user's type checker to read glshade's own annotations."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
SETUPTOOLS = PYPROJECT["tool"]["setuptools"]


def test_py_typed_is_shipped():
    assert (ROOT / "glshade" / "py.typed").is_file()
    assert "py.typed" in SETUPTOOLS["package-data"]["glshade"]


def test_every_subpackage_is_listed():
    """An explicit package list drops a new folder silently (``glshade bench`` would fail
    with an ImportError from an installed wheel): each folder with an ``__init__.py`` is
    named."""
    found = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for init in (ROOT / "glshade").rglob("__init__.py")
    }
    assert found, "no package found under glshade/"
    missing = found - set(SETUPTOOLS["packages"])
    assert not missing, f"pyproject.toml's [tool.setuptools] packages lacks {sorted(missing)}"


def test_mypy_checks_the_package_in_ci():
    assert PYPROJECT["tool"]["mypy"]["files"] == ["glshade"]
    assert any(
        line.strip().endswith(".venv/bin/mypy")
        for line in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    )
    assert any(
        dep.startswith("mypy") for dep in PYPROJECT["project"]["optional-dependencies"]["test"]
    )
