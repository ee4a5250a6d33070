"""The command line under signals: SIGTERM and SIGINT to ``batch`` (a spawn pool and in
process) and to ``bench``, SIGKILL to one pool worker and to the batch itself.

Each run is started in its own session, so "a process of the run" is any process of that
session. After the signal: no process of the run is left 10 s after the parent exits, no
temporary file is left, the manifest parses and its last line per output matches the
disk (``ok`` exactly where the file is), and a resumed run finishes the whole set. Tiny
scenes; every wait polls with a timeout (a loaded 2-core machine is slow, never wrong).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # each test runs a batch or bench to a signal: tens of seconds

VIEWS = 240  # enough work that the signal lands mid-run, little enough to resume quickly
# a 40k-triangle sphere: each view's relight (the lights turn with the camera) takes a few
# ms, so the run lasts seconds even where the read-back and the writes are fast, and a
# parent slowed by a loaded machine still gets the signal before the workers are done
MESH = "builtin:sphere:segments=200,rings=100"
ARGS = [MESH, "--turntable", str(VIEWS), "--size", "48x48", "--samples", "0"]


def _as_from_a_terminal() -> None:
    """In the child before exec: SIGINT at its default, as a command typed at a terminal
    gets it. A test run started in the background by a non-interactive shell inherits
    SIGINT ignored, and Python (so glshade) rightly keeps an inherited ignore."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(*args, out: Path, pipes: bool = True) -> subprocess.Popen:
    stream = subprocess.PIPE if pipes else subprocess.DEVNULL
    return subprocess.Popen(
        [sys.executable, "-m", "glshade", *map(str, args)],
        stdout=stream,
        stderr=stream,
        text=True,
        start_new_session=True,  # its session id is its pid: how its processes are found
        cwd=out.parent,
        preexec_fn=_as_from_a_terminal,
    )


def session(sid: int) -> list[tuple[int, int, str]]:
    """``(pid, ppid, cmdline)`` of the live (not zombie) processes of session ``sid``."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            cmd = (
                Path(f"/proc/{entry}/cmdline")
                .read_bytes()
                .replace(b"\0", b" ")
                .decode(errors="replace")
            )
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[3]) == sid and fields[0] != "Z":
            found.append((int(entry), int(fields[1]), cmd))
    return found


def wait_for(condition, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout} s waiting for {what}")


def catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler for ``sig`` (its SigCgt mask in /proc)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    (mask,) = [line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:")]
    return bool(int(mask, 16) >> (int(sig) - 1) & 1)


def manifest_rows(path: Path) -> list[dict]:
    """Every line must parse: a manifest cut mid-line is a failure."""
    return [json.loads(line) for line in path.read_text().splitlines()]


def lines_written(path: Path, n: int):
    return lambda: path.exists() and path.read_text().count("\n") >= n


def check_disk_matches(out: Path) -> dict[str, str]:
    """The manifest's last status per output is ``ok`` exactly for the files on disk, and
    no temporary file is left. Returns the last statuses."""
    last: dict[str, str] = {}
    for row in manifest_rows(out / "manifest.jsonl"):
        if row["output"]:
            last[row["output"]] = row["status"]
    on_disk = {str(p) for p in out.glob("*.png")}
    assert {o for o, s in last.items() if s == "ok"} == on_disk
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")], "temporary files left"
    return last


@pytest.fixture
def runs():
    """The runs a test starts; whatever is left of them is killed at the end."""
    started: list[subprocess.Popen] = []
    yield started
    for p in started:
        for pid, _, _ in session(p.pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        if p.poll() is None:
            p.kill()
        p.communicate()


def stop_and_check(p: subprocess.Popen, sig: int, code: int, last_line: str) -> None:
    """Send ``sig`` to the run's parent only (as ``kill PID`` does), wait for it, and check
    its status, its last line and that no process of the run is left within 10 s."""
    os.kill(p.pid, sig)
    try:
        _, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail(f"the run did not end within 60 s of {signal.Signals(sig).name}")
    assert p.returncode == code, err
    assert "Traceback" not in err, err
    assert err.strip().splitlines()[-1] == last_line, err
    wait_for(lambda: not session(p.pid), 10, "the run's processes to end")


def resume_finishes(out: Path, *extra) -> None:
    p = subprocess.run(
        [sys.executable, "-m", "glshade", "batch", *ARGS, "-o", str(out), "-q", *extra],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr
    last = check_disk_matches(out)
    assert len(last) == VIEWS and set(last.values()) == {"ok"}


@pytest.mark.parametrize(
    "sig, code, line",
    [
        (signal.SIGTERM, 143, "glshade: terminated (SIGTERM)"),
        (signal.SIGINT, 130, "glshade: interrupted"),
    ],
)
@pytest.mark.parametrize("workers", ["2", "1"])
def test_batch_stops_whole_under_a_signal_and_resumes(
    glshade_gl, tmp_path, runs, sig, code, line, workers
):
    out = tmp_path / "out"
    p = start("batch", *ARGS, "-o", out, "--workers", workers, "--chunk-size", "2", "-q", out=out)
    runs.append(p)
    wait_for(lines_written(out / "manifest.jsonl", 4), 180, "the first records")
    if workers == "2":
        assert len(session(p.pid)) >= 3  # the parent and its two pool workers at least
    stop_and_check(p, sig, code, line)
    last = check_disk_matches(out)
    assert 0 < len(last) <= VIEWS  # all when the workers were done before the parent
    resume_finishes(out, "--workers", workers)


def test_sigkill_of_one_worker_costs_only_its_chunk(glshade_gl, tmp_path, runs):
    out = tmp_path / "out"
    p = start("batch", *ARGS, "-o", out, "--workers", "2", "--chunk-size", "4", "-q", out=out)
    runs.append(p)
    wait_for(lines_written(out / "manifest.jsonl", 4), 180, "the first records")
    workers = [pid for pid, ppid, _ in session(p.pid) if ppid == p.pid]
    victim = next(pid for pid, _, cmd in session(p.pid) if pid in workers and "spawn_main" in cmd)
    os.kill(victim, signal.SIGKILL)
    _, err = p.communicate(timeout=600)
    assert p.returncode == 1, err  # the killed chunk's jobs failed; the rest finished
    assert "Traceback" not in err
    last = check_disk_matches(out)  # a job written before the kill is ok, not an error
    assert len(last) == VIEWS
    failed = [o for o, s in last.items() if s == "error"]
    assert 0 < len(failed) <= 4 * 2 * 2  # at most the chunks in flight (2 per worker)
    wait_for(lambda: not session(p.pid), 10, "the run's processes to end")
    resume_finishes(out, "--workers", "2")


def test_sigkill_of_the_batch_takes_its_workers_along(glshade_gl, tmp_path, runs):
    out = tmp_path / "out"
    # no pipes: orphans would hold them open, and the check below is the one that counts
    p = start(
        "batch", *ARGS, "-o", out, "--workers", "2", "--chunk-size", "2", "-q", out=out, pipes=False
    )
    runs.append(p)
    wait_for(lines_written(out / "manifest.jsonl", 4), 180, "the first records")
    os.kill(p.pid, signal.SIGKILL)
    p.wait(timeout=60)
    # SIGTERM from the kernel (PR_SET_PDEATHSIG); a worker busy in the GL or still starting
    # runs its handler late on a loaded machine, hence more than the 10 s above
    wait_for(lambda: not session(p.pid), 40, "the orphaned workers to end")
    # records may be lost with the parent; nothing on disk is partial, and resuming
    # records what was found and renders the rest
    assert not [x.name for x in out.iterdir() if x.name.startswith(".")]
    rows = manifest_rows(out / "manifest.jsonl")[:-1]  # the last line may be cut short
    assert all(r["status"] in ("ok", "error") for r in rows)
    resume_finishes(out, "--workers", "2")


@pytest.mark.parametrize(
    "sig, code, line",
    [
        (signal.SIGTERM, 143, "glshade: terminated (SIGTERM)"),
        (signal.SIGINT, 130, "glshade: interrupted"),
    ],
)
def test_bench_stops_under_a_signal_and_leaves_no_partial_set(
    glshade_gl, tmp_path, runs, sig, code, line
):
    out = tmp_path / "bench"
    p = start("bench", "-o", out, "--no-plots", out=out)  # the full bench: minutes
    runs.append(p)
    # the CLI's handlers are in place (its imports can take seconds on a loaded machine),
    # then a second into the measurements (the outputs come at the end)
    wait_for(lambda: catches(p.pid, signal.SIGTERM) or p.poll() is not None, 120, "handlers")
    time.sleep(1)
    if p.poll() is not None:
        pytest.fail(f"bench ended before the signal: {p.communicate()[1]}")
    stop_and_check(p, sig, code, line)
    names = sorted(x.name for x in out.iterdir()) if out.exists() else []
    assert names in ([], ["bench.csv", "bench.json", "summary.md"]), names
