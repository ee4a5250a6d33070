"""A batch on an external Dask cluster whose scheduler goes away mid-job: the run ends
within seconds with one line naming the scheduler, and its manifest is true."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest


def _wait_for(predicate, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.2)
    pytest.fail(f"timed out waiting for {what}")


def test_a_lost_scheduler_ends_the_batch_with_one_line(tmp_path):
    pytest.importorskip("distributed", reason="the glshade[distributed] extra is not installed")
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    info = tmp_path / "scheduler.json"
    procs = []
    try:
        sched = subprocess.Popen(
            [dask, "scheduler", "--scheduler-file", str(info), "--port", "0", "--no-dashboard"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        procs.append(sched)
        _wait_for(info.exists, 60, "the scheduler file")
        _wait_for(lambda: "address" in info.read_text(), 10, "the scheduler address")
        address = json.loads(info.read_text())["address"]
        worker = subprocess.Popen(
            [dask, "worker", address, "--nthreads", "1", "--no-dashboard", "--nworkers", "1"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        procs.append(worker)
        out = tmp_path / "out"
        run = subprocess.Popen(
            [sys.executable, "-m", "glshade", "batch", "builtin:sphere:segments=12,rings=6",
             "--views", "400", "--size", "24x24", "--samples", "0", "-o", str(out),
             "--scheduler", address, "--chunk-size", "2", "-q"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        procs.append(run)
        manifest = out / "manifest.jsonl"
        _wait_for(
            lambda: manifest.exists() and manifest.read_text().count("\n") >= 4,
            120,
            "the first records",
        )
        sched.send_signal(signal.SIGKILL)
        t0 = time.monotonic()
        try:
            _, err = run.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            pytest.fail("the batch did not end within 30 s of losing its scheduler")
        took = time.monotonic() - t0
        assert took < 20, took
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "Dask scheduler" in lines[0] and "lost" in lines[0], err
        assert address in lines[0]
        assert run.returncode != 0
        # the manifest is true: every ok line's file is there
        recs = [json.loads(x) for x in manifest.read_text().splitlines() if x.strip()]
        last = {r["output"]: r for r in recs}
        assert any(r["status"] == "ok" for r in last.values())
        for r in last.values():
            assert (r["status"] == "ok") == os.path.exists(r["output"]), r
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait(timeout=30)
