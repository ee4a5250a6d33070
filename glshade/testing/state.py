"""What one pytest run of the plugin remembers: its config, the running test, the goldens it
wrote and used, the image failures of its tests.

Runs nest (``pytester`` runs pytest inside a test, in the same process), so configs and
running tests are stacks and each run's record lives in its own config's stash. Under
pytest-xdist each worker fills its own :class:`Record` and sends it, as plain lists and
dicts, through ``config.workeroutput``; the controller merges them
(:meth:`Record.merge`) before it reports.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from glshade import env
from glshade.errors import SceneError

#: the folder of failure files, beside each test file (the HTML summary: in the rootdir's)
FAILURE_DIR = "glshade-failures"
#: the folder of golden images, beside each test file
GOLDEN_DIR = "golden"
UPDATE_MODES = ("all", "missing")
#: golden outcomes of an update run, in report order
GOLDEN_OUTCOMES = ("new", "changed", "unchanged")


@dataclass
class Record:
    """The plugin's memory of one run (one process; merged on the xdist controller).

    Attributes
    ----------
    goldens : dict[str, list[str]]
        Update outcome (``new``, ``changed``, ``unchanged``) to golden paths.
    users : dict[str, list[str]]
        Golden path to the ids of the tests that used it (compared or wrote it).
    failures : list[dict]
        Image comparisons that failed in a failing test: ``nodeid``, ``name``,
        ``message``, ``files`` (kind to path), ``stats``.
    pending : dict[str, list[dict]]
        Failures of the test now running, kept only if the test then fails.
    outcomes : dict[str, str]
        Test id to ``passed``, ``failed`` or ``skipped`` (the controller's view, from the
        reports; every phase must pass for ``passed``).
    unused : list[str]
        Goldens no test of a full run used (found at the session's end).
    removed : bool
        Whether those were removed (``--glshade-update`` on a full run).
    """

    goldens: dict[str, list[str]] = field(default_factory=lambda: {k: [] for k in GOLDEN_OUTCOMES})
    users: dict[str, list[str]] = field(default_factory=dict)
    failures: list[dict] = field(default_factory=list)
    pending: dict[str, list[dict]] = field(default_factory=dict)
    outcomes: dict[str, str] = field(default_factory=dict)
    unused: list[str] = field(default_factory=list)
    removed: bool = False

    def note_outcome(self, nodeid: str, outcome: str) -> None:
        """Keep the worst outcome of a test's phases (failed, then skipped, then passed)."""
        rank = {"passed": 0, "skipped": 1, "failed": 2}
        if rank[outcome] >= rank.get(self.outcomes.get(nodeid, "passed"), 0):
            self.outcomes[nodeid] = outcome

    def to_wire(self) -> dict:
        """Plain data for xdist's ``workeroutput``."""
        return {"goldens": self.goldens, "users": self.users, "failures": self.failures}

    def merge(self, wire: dict) -> None:
        """Add a worker's :meth:`to_wire` data."""
        for outcome, paths in wire.get("goldens", {}).items():
            self.goldens.setdefault(outcome, []).extend(paths)
        for path, ids in wire.get("users", {}).items():
            mine = self.users.setdefault(path, [])
            mine.extend(i for i in ids if i not in mine)
        self.failures.extend(wire.get("failures", []))

    def duplicates(self) -> dict[str, list[str]]:
        """Golden paths used by more than one test, with their test ids."""
        return {p: ids for p, ids in sorted(self.users.items()) if len(ids) > 1}


_KEY = pytest.StashKey[Record]()
#: per test run: how many unnamed golden checks it made, and the goldens it checked
DEFAULT_NAMES = pytest.StashKey[int]()
GOLDENS_USED = pytest.StashKey[set]()
_CONFIGS: list = []
_ITEMS: list = []


def push_config(config) -> None:
    config.stash[_KEY] = Record()
    _CONFIGS.append(config)


def pop_config(config) -> None:
    if config in _CONFIGS:
        _CONFIGS.remove(config)


def config():
    """The innermost running pytest config, or None outside pytest."""
    return _CONFIGS[-1] if _CONFIGS else None


def record(cfg=None) -> Record | None:
    """The :class:`Record` of ``cfg`` (default: the innermost run), or None."""
    cfg = cfg if cfg is not None else config()
    return cfg.stash.get(_KEY, None) if cfg is not None else None


def item():
    """The test now running (innermost run), or None."""
    return _ITEMS[-1] if _ITEMS else None


def push_item(it) -> None:
    _ITEMS.append(it)


def fresh_run(it) -> None:
    """Forget the golden checks of an earlier run of the same test (a rerun)."""
    for key in (DEFAULT_NAMES, GOLDENS_USED):
        if key in it.stash:
            del it.stash[key]


def pop_item() -> None:
    _ITEMS.pop()


def is_worker(cfg) -> bool:
    """Whether ``cfg`` is a pytest-xdist worker's config."""
    return hasattr(cfg, "workerinput")


def update_mode(update: bool | str | None = None) -> str | None:
    """The update mode in force: ``"all"``, ``"missing"`` or None (compare).

    ``update`` (an argument of :func:`assert_matches_golden`) wins; then
    ``--glshade-update[=missing]``; then ``GLSHADE_UPDATE_GOLDENS``.
    """
    if update is not None:
        if update is True:
            return "all"
        if update is False:
            return None
        if update in UPDATE_MODES:
            return update
        raise SceneError(f"update = {update!r} is not allowed; use True, False, 'all' or 'missing'")
    cfg = config()
    option = cfg.getoption("glshade_update", None) if cfg is not None else None
    if option:
        return option
    return env.get("GLSHADE_UPDATE_GOLDENS")
