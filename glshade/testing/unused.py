"""Goldens that no test uses any more: found at the end of a full run, listed in the
summary, and removed by ``--glshade-update`` (as syrupy treats unused snapshots).

Only a run that can know is trusted: no ``-k``, ``-m``, ``--deselect``, ``--lf`` or
test-id selection, not interrupted; and a ``golden/`` folder counts only when every test
file beside it (pytest's ``python_files`` patterns) ran and all of its tests passed — a
test that failed or was skipped may not have reached its golden check.
"""

from __future__ import annotations

import fnmatch
from pathlib import Path

from glshade.testing.state import GOLDEN_DIR, Record


def full_run(config, session) -> bool:
    """Whether the run selected every collected test (nothing filtered, not stopped)."""
    opt = config.option
    if getattr(opt, "keyword", "") or getattr(opt, "markexpr", ""):
        return False
    if getattr(opt, "deselect", None) or getattr(opt, "lf", False) or getattr(opt, "nf", False):
        return False
    if any("::" in str(a) for a in config.args):
        return False
    return not (session.shouldstop or session.shouldfail)


def _folders(rec: Record, config) -> dict[Path, list[str]]:
    """Each folder of the run's test files -> the ids of its tests."""
    root = Path(config.rootpath)
    out: dict[Path, list[str]] = {}
    for nodeid in rec.outcomes:
        file = root / nodeid.split("::", 1)[0]
        out.setdefault(file.parent.resolve(), []).append(nodeid)
    return out


def unused_goldens(rec: Record, config) -> list[Path]:
    """The goldens (``<folder>/golden/*.png``) beside the run's test files that no test
    used, in the folders whose every test file ran and passed."""
    patterns = config.getini("python_files")
    root = Path(config.rootpath).resolve()
    used = {str(Path(p).resolve()) for p in rec.users}
    unused: list[Path] = []
    for folder, ids in sorted(_folders(rec, config).items()):
        golden = folder / GOLDEN_DIR
        if not golden.is_dir():
            continue
        if any(rec.outcomes[i] != "passed" for i in ids):
            continue
        ran = {(root / i.split("::", 1)[0]).resolve() for i in ids}
        files = [p.resolve() for p in folder.iterdir() if p.is_file() and p.suffix == ".py"]
        tests = {p for p in files if any(fnmatch.fnmatch(p.name, pat) for pat in patterns)}
        if not tests <= ran:
            continue  # a test file beside it did not run: its goldens are unknown
        unused += [p for p in sorted(golden.glob("*.png")) if str(p.resolve()) not in used]
    return unused
