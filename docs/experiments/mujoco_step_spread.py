"""The MuJoCo peer's step, timed in several fresh processes: how much it moves between them.

Not run by pytest. Each of ``PROCESSES`` (6 by default) fresh interpreters builds the
bench's MuJoCo chain (two Pandas welded to the box, Euler, 2 ms,
:func:`coopadapt.bench.mujoco_peer.mujoco_step_us`'s settings) and prints the median of
3000 steps in each of three rounds, the state reset before each round. Every round repeats
the same 3000 steps from the same state (no contacts, 12 constraint rows throughout), so a
change between rounds or between processes is the machine's, not the model's
(docs/performance.md, "2026-12-23")::

    .venv/bin/python docs/experiments/mujoco_step_spread.py [PROCESSES]
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

from coopadapt.bench.mujoco_peer import (
    bench_load,
    pandas_around_load,
    set_chain_state,
    welded_chain,
)


def one_process() -> None:
    """Print this process's three round medians of the MuJoCo step (us)."""
    import mujoco

    system, q, pose = pandas_around_load(2)
    chain = welded_chain(system, bench_load(), timestep=2e-3, weld_timeconst=4e-3,
                         integrator="Euler", solimp=(0.9, 0.95, 0.001, 0.5, 2.0))  # fmt: skip
    medians = []
    for _ in range(3):
        set_chain_state(chain, q, np.zeros(system.nv), pose, np.zeros(6))
        samples = []
        for _ in range(3000):
            start = time.perf_counter()
            mujoco.mj_step(chain.model, chain.data)
            samples.append(time.perf_counter() - start)
        medians.append(1e6 * float(np.median(samples)))
    print(" ".join(f"{m:.1f}" for m in medians))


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
