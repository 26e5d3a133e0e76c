"""Missed 1 kHz deadlines against the CPU time the host took, run by run (docs/realtime.md).

Reads the figures that ``coopadapt realtime --out FILE.json`` (or a bench JSON's
``realtime_1khz`` section) wrote, one file per run, and prints a row per run: periods, the
host's steal during the run (``host_steal_s``, in ms, and as a share of the two vCPUs'
time), the missed fraction, the latency p99.9, and the robot's tick lateness at p99.9.
Then the least-squares line of the missed fraction on the steal share, through the runs
that have both: how many deadlines a run misses per unit of CPU time its host takes, and
what it would miss with none taken (the intercept), beside the goal
(:data:`coopadapt.bench.realtime.GOAL`).

Run from the repository root, after a few runs such as
``.venv/bin/coopadapt realtime --cycles 30000 --out runs/rt-1.json``:

    .venv/bin/python docs/experiments/steal_and_misses.py docs/benchmarks/2026-12-22-*.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from coopadapt.bench.realtime import GOAL


def figures(path: Path) -> dict | None:
    """A run's 1 kHz figures: the file itself, or a bench JSON's section; None if neither."""
    data = json.loads(path.read_text())
    data = data.get("realtime_1khz", data)
    return data if "missed_fraction" in data else None


def main(paths: list[str]) -> None:
    """Print the table and the fit."""
    shares, missed = [], []
    print(f"{'run':34s} {'periods':>8s} {'steal ms':>9s} {'share %':>8s} {'missed %':>9s} "
          f"{'p99.9 us':>9s} {'robot late p99.9 us':>20s}")  # fmt: skip
    for name in paths:
        f = figures(Path(name))
        if f is None:
            continue
        steal = f.get("host_steal_s")
        duration = f["cycles"] * f["period_s"]
        share = None if steal is None else steal / (2.0 * duration)  # of the two vCPUs' time
        if share is not None:
            shares.append(share)
            missed.append(f["missed_fraction"])
        shown = "n/a" if steal is None else f"{1e3 * steal:.0f}"
        share_shown = "n/a" if share is None else f"{100 * share:.2f}"
        print(f"{Path(name).name:34s} {f['cycles']:8d} {shown:>9s} {share_shown:>8s} "
              f"{100 * f['missed_fraction']:9.3f} {f['p999_us']:9.0f} "
              f"{f['robot']['tick_late_p999_us']:20.0f}")  # fmt: skip
    if len(shares) >= 2:
        slope, intercept = np.polyfit(shares, missed, 1)
        r = np.corrcoef(shares, missed)[0, 1]
        print(f"missed = {slope:.2f} x steal share {intercept * 100:+.3f} % "
              f"(r = {r:.3f}, {len(shares)} runs); the goal: missed <= "
              f"{100 * GOAL['missed_fraction']:.1f} %")  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
