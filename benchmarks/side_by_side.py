"""Summarize ``benchmarks/against_commit.sh`` runs: base against head, round by round.

    python benchmarks/side_by_side.py OUT

Reads ``OUT/base-N/bench.json`` and ``OUT/head-N/bench.json`` and prints, per tree and
round, walia-singh's frame time divided by Phong's and by Lee-Jen's for each light count
(the lights sweep), and the numpy setup and relight throughput of the setup sweep.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _load(out: Path) -> dict[tuple[str, int], dict]:
    runs = {}
    for p in sorted(out.glob("*-*/bench.json")):
        tree, _, n = p.parent.name.rpartition("-")
        runs[(tree, int(n))] = json.loads(p.read_text())
    return runs


def _ratios(d: dict, key: str) -> str:
    rows = [r for r in d.get("lights", []) if r["method"] == "walia-singh"]
    rows.sort(key=lambda r: r["lights"])
    return " / ".join(f"{r[key]:.2f}" for r in rows if r.get(key) is not None)


def main() -> None:
    runs = _load(Path(sys.argv[1]))
    head = "| tree | round | ws ÷ phong (1/2/4/8 lights) | ws ÷ lee-jen | setup M tri/s |"
    print(head + " relight M tri/s |")
    print("| --- | ---: | --- | --- | --- | --- |")
    for (tree, n), d in sorted(runs.items(), key=lambda kv: (kv[0][1], kv[0][0] != "base")):
        setups, relights = [], []
        for r in d.get("setup", []):
            label = f"{r['method']} {r.get('camera') or ''}".strip()
            setups.append(f"{label} {r['setup_tri_per_s'] / 1e6:.2f}")
            if r.get("relight_tri_per_s"):
                relights.append(f"{label} {r['relight_tri_per_s'] / 1e6:.1f}")
        print(
            f"| {tree} | {n} | {_ratios(d, 'ratio_phong')} | {_ratios(d, 'ratio_lee_jen')} "
            f"| {'; '.join(setups)} | {'; '.join(relights)} |"
        )


if __name__ == "__main__":
    main()
