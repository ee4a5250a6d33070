"""docs/batch.md's dataset section: its one command makes the folder its numpy script
reads, and the script's reprojection check passes (run here at a smaller size)."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import cli

ROOT = Path(__file__).resolve().parents[2]


def _block(text: str, marker: str, lang: str) -> str:
    m = re.search(rf"<!-- {marker} -->\s*```{lang}\n(.*?)```", text, re.S)
    assert m, f"docs/batch.md lacks the {marker} block"
    return m.group(1)


@pytest.mark.parametrize("page", ["README.md", "docs/batch.md"])
def test_the_dataset_command_and_its_numpy_check(tmp_path, page):
    doc = (ROOT / page).read_text()
    command = _block(doc, "dataset-command", "sh").replace("\\\n", " ")
    argv = shlex.split(command)
    assert argv[:2] == ["glshade", "batch"]
    # the same command, smaller: fewer views, fewer pixels (the check does not depend on it)
    argv[argv.index("--views") + 1] = "24"
    argv[argv.index("--size") + 1] = "96x96"
    argv[2] = str(ROOT / argv[2])
    p = cli(*argv[1:], "-q", cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr
    script = tmp_path / "check.py"
    script.write_text(_block(doc, "dataset-check", "python"))
    run = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr
    if page == "docs/batch.md":
        share = int(re.match(r"(\d+)% of view a's pixels land", run.stdout).group(1))
        assert share >= 80, run.stdout
    else:  # one pixel, reprojected: the script asserts it lands on view b's surface
        assert run.stdout.startswith("view b: pixel"), run.stdout


def test_the_python_example_imports_what_it_uses():
    doc = (ROOT / "docs" / "batch.md").read_text()
    assert "from glshade.tools import batch" in doc and "from glshade import batch" not in doc
    from glshade.tools import batch

    for name in ("plan", "expand_inputs", "run_jobs"):
        assert callable(getattr(batch, name))
