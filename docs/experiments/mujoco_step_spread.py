"""The MuJoCo peer's step, timed in several fresh processes: how much it moves between them.

Not run by pytest. Each of ``PROCESSES`` (6 by default) fresh interpreters runs the bench's
own measurement, :func:`coopadapt.bench.mujoco_peer.mujoco_step_us` (two Pandas welded to
the box, Euler, 2 ms; the median of 3000 steps in each of three rounds, the state reset
before each round), and prints the three round medians. Every round repeats the same 3000
steps from the same state (no contacts, 12 constraint rows throughout), so a change between
rounds or between processes is the machine's, not the model's (docs/performance.md,
"2026-12-23")::

    .venv/bin/python docs/experiments/mujoco_step_spread.py [PROCESSES]
"""

from __future__ import annotations

import subprocess
import sys

from coopadapt.bench.mujoco_peer import mujoco_step_us


def one_process() -> None:
    """Print this process's three round medians of the MuJoCo step (us)."""
    print(" ".join(f"{m:.1f}" for m in mujoco_step_us(3000)["runs"]))


def main(processes: int) -> None:
    """Print each fresh process's three round medians (us), then the range over all."""
    every = []
    for k in range(processes):
        line = subprocess.run(
            [sys.executable, __file__, "--one"], capture_output=True, text=True, check=True
        ).stdout.strip()
        every += [float(x) for x in line.split()]
        print(f"process {k + 1}: {line} us")
    print(f"all rounds: {min(every):.1f} to {max(every):.1f} us")


if __name__ == "__main__":
    if sys.argv[1:] == ["--one"]:
        one_process()
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 6)
