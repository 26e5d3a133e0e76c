"""Missed 1 kHz deadlines against the CPU time others took, run by run (docs/realtime.md).

Reads the figures that ``coopadapt realtime --out FILE.json`` (or a bench JSON's
``realtime_1khz`` section) wrote, one file per run, and prints a row per run: periods, the
host's steal during the run (``host_steal_s``, in ms, and as a share of the two vCPUs'
time), the CPU time of the machine's other tasks (``other_tasks_s``, in ms, where the run
recorded it, and its largest task), the missed fraction, the runner's share of it (the
torques late although their sample was read in time, and the samples skipped: an upper
bound on what the controller's side caused, since a robot that publishes two samples back
to back after a stall also makes the runner skip one), the latency p99.9, and the robot's
tick lateness at p99.9. Then two least-squares lines of the missed fraction: on the steal
share, through the runs that have it, and on the share of the steal and the other tasks
together, through the runs that have both. Each gives how many deadlines a run misses per
unit of CPU time taken from it, and what it would miss with none taken (the intercept),
beside the goal (:data:`coopadapt.bench.realtime.GOAL`). Last, the runs grouped by their
settings, where a file's name gives them after its number (``07-fifo.json``: ``fifo``), with
the median and range of the missed fraction, of the runner's share and of the p99.9.

Run from the repository root, after a few runs such as
``.venv/bin/coopadapt realtime --cycles 30000 --out runs/rt-1.json``:

    .venv/bin/python docs/experiments/steal_and_misses.py docs/benchmarks/2026-12-22-*.json
    .venv/bin/python docs/experiments/steal_and_misses.py docs/benchmarks/2026-12-23-realtime/*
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


def fit(shares: list[float], missed: list[float], what: str) -> None:
    """Print the least-squares line of ``missed`` on ``shares`` (two runs or more)."""
    if len(shares) < 2:
        return
    slope, intercept = np.polyfit(shares, missed, 1)
    r = np.corrcoef(shares, missed)[0, 1]
    print(f"missed = {slope:.2f} x {what} {intercept * 100:+.3f} % "
          f"(r = {r:.3f}, {len(shares)} runs); the goal: missed <= "
          f"{100 * GOAL['missed_fraction']:.1f} %")  # fmt: skip


def setting(path: Path) -> str:
    """The settings a run's file name gives after its number: ``07-fifo.json`` is ``fifo``."""
    number, _, rest = path.stem.partition("-")
    return rest if number.isdigit() and rest else path.stem


def by_setting(rows: list[tuple[str, float, float, float]]) -> None:
    """Print the median and range of each figure per setting.

    ``rows``: one (setting, missed fraction, runner's share, p99.9 in us) per run.
    """
    settings = sorted({row[0] for row in rows})
    if len(settings) == len(rows):
        return
    print(f"{'setting':42s} {'runs':>5s} {'missed %: median (range)':>26s} "
          f"{'runner %: median (range)':>26s} {'p99.9 us: range':>16s}")  # fmt: skip
    for name in settings:
        group = np.array([row[1:] for row in rows if row[0] == name])
        missed, runner, p999 = 100 * group[:, 0], 100 * group[:, 1], group[:, 2]
        print(f"{name:42s} {len(group):5d} "
              f"{np.median(missed):9.3f} ({missed.min():.3f}-{missed.max():.3f}) "
              f"{np.median(runner):9.3f} ({runner.min():.3f}-{runner.max():.3f}) "
              f"{p999.min():7.0f}-{p999.max():.0f}")  # fmt: skip


def main(paths: list[str]) -> None:
    """Print the table, the fits and the settings' medians."""
    rows: list[tuple[str, float, float, float]] = []
    steal_fit: tuple[list, list] = ([], [])
    both_fit: tuple[list, list] = ([], [])
    print(f"{'run':42s} {'periods':>8s} {'steal ms':>9s} {'share %':>8s} {'others ms':>10s} "
          f"{'largest other':>22s} {'missed %':>9s} {'runner %':>9s} {'p99.9 us':>9s} "
          f"{'robot late p99.9 us':>20s}")  # fmt: skip
    for name in paths:
        f = figures(Path(name))
        if f is None:
            continue
        steal, others = f.get("host_steal_s"), f.get("other_tasks_s")
        vcpu_s = 2.0 * f["cycles"] * f["period_s"]  # the two vCPUs' time
        if steal is not None:
            steal_fit[0].append(steal / vcpu_s)
            steal_fit[1].append(f["missed_fraction"])
            if others is not None:
                both_fit[0].append((steal + others) / vcpu_s)
                both_fit[1].append(f["missed_fraction"])
        runner = (f["late"] - f["read_late"] + f["skipped"]) / (f["cycles"] + f["skipped"])
        rows.append((setting(Path(name)), f["missed_fraction"], runner, f["p999_us"]))
        top = f.get("other_tasks_top") or []
        largest = f"{top[0][0]} {1e3 * top[0][1]:.0f}" if top else "n/a"
        print(f"{Path(name).name:42s} {f['cycles']:8d} "
              f"{'n/a' if steal is None else f'{1e3 * steal:.0f}':>9s} "
              f"{'n/a' if steal is None else f'{100 * steal / vcpu_s:.2f}':>8s} "
              f"{'n/a' if others is None else f'{1e3 * others:.0f}':>10s} {largest:>22s} "
              f"{100 * f['missed_fraction']:9.3f} {100 * runner:9.3f} {f['p999_us']:9.0f} "
              f"{f['robot']['tick_late_p999_us']:20.0f}")  # fmt: skip
    fit(*steal_fit, "steal share")
    fit(*both_fit, "(steal + other tasks) share")
    by_setting(rows)


if __name__ == "__main__":
    main(sys.argv[1:])
