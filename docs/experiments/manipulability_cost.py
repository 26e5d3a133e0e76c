"""The three-arm run's wall time with the manipulability cost against the quadratic one.

Runs ``scenarios/three_arms_plate.toml`` for 0.5 s simulated with ``controller.costs`` set
to one quadratic term (the default) and to one manipulability term, alternately, ``--repeats``
times each (report off), and prints each run's wall time (``summary.json``'s
``wall_time_s``: the closed loop alone, the kernels already loaded) and the ratio of the
medians. Timings, so a figure of the machine it runs on at that moment.

Run from the repository root:  .venv/bin/python docs/experiments/manipulability_cost.py
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import coopadapt as ca

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    """Time both costs and print the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=0.5, help="simulated seconds")
    args = parser.parse_args()
    base = ca.load_scenario(ROOT / "scenarios" / "three_arms_plate.toml")
    walls: dict[str, list[float]] = {"quadratic": [], "manipulability": []}
    for _ in range(args.repeats):
        for kind, times in walls.items():
            scenario = base.with_updates(
                {
                    "simulation.duration": args.duration,
                    "controller.costs": [{"kind": kind}],
                    "outputs.report": False,
                }
            )
            result = ca.simulate(scenario)
            if result.failure:
                raise SystemExit(f"{kind}: {result.failure}")
            times.append(result.summary["wall_time_s"])
    for kind, times in walls.items():
        shown = ", ".join(f"{t:.3f}" for t in times)
        print(f"{kind:15s} wall time (s): median {statistics.median(times):.3f} ({shown})")
    ratio = statistics.median(walls["manipulability"]) / statistics.median(walls["quadratic"])
    print(f"manipulability / quadratic: {ratio:.2f}")


if __name__ == "__main__":
    main()
