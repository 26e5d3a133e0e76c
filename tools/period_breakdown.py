"""Where the default scenario's control period goes, for the code on the path: one line.

Not run by pytest. Builds the default scenario, shortened to ``DURATION`` seconds (4 by
default), runs its loop twice after the warm-up and prints the faster run's microseconds
per period, in total and by part (the loop's own ``timings``: sensors, controller, record,
plant), and its real-time factor. To compare two commits, alternate them in one locked
job, the other commit checked out in a worktree and put first on the path:

    git worktree add --detach /tmp/base <commit>
    for r in 1 2 3; do
      PYTHONPATH=/tmp/base/src NUMBA_CACHE_DIR=/tmp/nc_base python tools/period_breakdown.py
      python tools/period_breakdown.py
    done

(each under ``flock -x /work/coord/cpu.lock`` on the shared development machine).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import coopadapt
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario


def main(duration: float) -> None:
    """Print the line."""
    scenario = load_scenario(DEFAULT_SCENARIO).with_updates({"simulation.duration": duration})
    periods = round(duration * scenario.simulation.control_rate) + 1
    runs = []
    for _ in range(2):
        built = build(scenario)
        built.warm_up()
        timings: dict[str, float] = {}
        start = time.perf_counter()
        built.run(timings=timings)
        wall = time.perf_counter() - start
        runs.append((wall / periods * 1e6, {k: v / periods * 1e6 for k, v in timings.items()}))
    total, parts = min(runs, key=lambda run: run[0])
    where = Path(coopadapt.__file__).resolve().parent  # the package whose code ran
    print(
        f"{where}: period {total:.1f} us, real-time factor "
        f"{1e6 / scenario.simulation.control_rate / total:.2f}; "
        + ", ".join(f"{k} {v:.1f}" for k, v in parts.items())
    )


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 4.0)
