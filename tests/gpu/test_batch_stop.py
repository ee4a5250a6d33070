"""An in-process batch stopped by Ctrl-C while files are being written in the background:
the manifest's last line per output must match the disk once ``run_jobs`` has raised —
also when the interrupt lands where the writer thread is being started, or while a slow
write is in flight. Deterministic stand-ins for the races that ``test_signals`` hits by
chance (a real signal lands anywhere)."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest

from glshade.tools import batch
from glshade.tools.batch import workers as workers_mod

SLOW = 0.4  # seconds each write sleeps before writing: the write is in flight at the stop


def slow_saves(monkeypatch) -> None:
    real = workers_mod._save

    def save(job, result):
        time.sleep(SLOW)
        real(job, result)

    monkeypatch.setattr(workers_mod, "_save", save)


def settled_disk(out: Path) -> tuple[set[str], set[str]]:
    """(outputs whose last manifest status is ok, PNGs on disk), after any stray write
    had the time to land; and no temporary file may be left."""
    time.sleep(3 * SLOW)
    last: dict[str, str] = {}
    mpath = out / "manifest.jsonl"
    if mpath.exists():
        for line in mpath.read_text().splitlines():
            row = json.loads(line)
            if row["output"]:
                last[row["output"]] = row["status"]
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")], "temporary files"
    return {o for o, s in last.items() if s == "ok"}, {str(p) for p in out.glob("*.png")}


def jobs_for(out: Path, n: int = 6):
    return batch.plan(
        batch.expand_inputs(["builtin:sphere"]), out, turntable=n, size=(24, 24), samples=0
    )


def test_interrupt_while_the_writer_thread_starts(glshade_gl, tmp_path, monkeypatch):
    # Ctrl-C lands in Thread.start() after the thread runs (it waits for it to start);
    # the thread then writes its file after run_many has left
    slow_saves(monkeypatch)
    real_start = threading.Thread.start
    fired = []

    def start(self):
        real_start(self)
        if self.name.startswith("glshade-write") and not fired:
            fired.append(self)
            raise KeyboardInterrupt

    monkeypatch.setattr(threading.Thread, "start", start)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        batch.run_jobs(jobs_for(out), workers=1, renderer=glshade_gl, progress=False, chunk_size=6)
    assert fired
    ok, on_disk = settled_disk(out)
    assert ok == on_disk


@pytest.mark.parametrize("at", [1, 2, 3])
def test_interrupt_from_the_next_render_waits_for_the_write(glshade_gl, tmp_path, monkeypatch, at):
    slow_saves(monkeypatch)
    real_render = workers_mod.Worker._render
    calls = []

    def render(self, scene, base, job):
        calls.append(job.output)
        if len(calls) == at + 1:
            raise KeyboardInterrupt
        return real_render(self, scene, base, job)

    monkeypatch.setattr(workers_mod.Worker, "_render", render)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        batch.run_jobs(jobs_for(out), workers=1, renderer=glshade_gl, progress=False, chunk_size=6)
    ok, on_disk = settled_disk(out)
    assert ok == on_disk
    # the write running at the stop was finished, not lost (one queued behind it is
    # skipped: the run stops rather than writes more)
    assert str(out / "sphere_v000.png") in on_disk


def test_a_second_interrupt_inside_the_settling_does_not_cut_it_short(
    glshade_gl, tmp_path, monkeypatch
):
    # the first Ctrl-C stops the run while writes are in flight; a second one lands in the
    # first stat of the settling: the manifest must still end true
    from glshade.tools.batch import runner

    slow_saves(monkeypatch)
    real_render = workers_mod.Worker._render
    calls = []

    def render(self, scene, base, job):
        calls.append(job.output)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real_render(self, scene, base, job)

    real_stat = runner._stat
    stats = []

    def stat(path):
        if len(calls) >= 3 and not stats:
            stats.append(path)
            raise KeyboardInterrupt
        return real_stat(path)

    monkeypatch.setattr(workers_mod.Worker, "_render", render)
    monkeypatch.setattr(runner, "_stat", stat)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        batch.run_jobs(jobs_for(out), workers=1, renderer=glshade_gl, progress=False, chunk_size=6)
    assert stats
    ok, on_disk = settled_disk(out)
    assert ok == on_disk and str(out / "sphere_v000.png") in on_disk
