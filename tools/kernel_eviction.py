"""What the loop's two large compiled calls cost one after the other, against each alone.

Not run by pytest. Through Numba's dispatchers, from a Python loop, at a state of the default
run (medians of nine rounds of 2000 calls, microseconds a call): the controller's sample
(``control_step``) alone, the plant's RK4 step (``rk4_step_checked``, its first stage
factoring) alone, and the two in turn; then the controller's sample in turn with a copy of
itself on other arrays (the same code, other data), and in turn with a compiled sweep of
80 KB (the two calls' arrays come to some 77 KB; little code). What the two cost in turn
beyond their sum is what one's code and data evict of the other's (caches, branch
predictors); the two other pairs split it into data and code. Run it alone on the machine:

    .venv/bin/python tools/kernel_eviction.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from kernel_parts import default_run_and_sample, step_arguments  # tools/, beside this file
from numba import njit

from coopadapt.kernels.control_step import control_step
from coopadapt.kernels.inner_stages import rk4_step_checked

CALLS = 2000
SWEEP_BYTES = 80_000


@njit(cache=True)
def _sweep(data):
    for i in range(data.size):
        data[i] += 1.0
    return data[0]


def main() -> None:
    """Print the five figures and the three differences."""
    built, sample_args = default_run_and_sample()
    plant, state = built.plant, built.initial_state
    tau = plant.holding_torques(state, np.zeros(plant.system.task.dim * plant.system.n_robots))
    step_args = step_arguments(plant, state, tau)
    other_args = [a.copy() if isinstance(a, np.ndarray) else a for a in sample_args]
    data = np.zeros(SWEEP_BYTES // 8)
    sample, step = control_step, rk4_step_checked

    def controller():
        for _ in range(CALLS):
            sample(*sample_args)

    def plant_step():
        for _ in range(CALLS):
            step(*step_args)

    def both():
        for _ in range(CALLS):
            sample(*sample_args)
            step(*step_args)

    def other_data():
        for _ in range(CALLS):
            sample(*sample_args)
            sample(*other_args)

    def sweep():
        for _ in range(CALLS):
            _sweep(data)

    def with_sweep():
        for _ in range(CALLS):
            sample(*sample_args)
            _sweep(data)

    cases = {"controller": controller, "plant": plant_step, "both": both,
             "other data": other_data, "sweep": sweep, "with sweep": with_sweep}  # fmt: skip
    for run in cases.values():
        run()
    rounds = {name: [] for name in cases}
    for _ in range(9):
        for name, run in cases.items():
            start = time.perf_counter()
            run()
            rounds[name].append((time.perf_counter() - start) / CALLS * 1e6)
    us = {name: statistics.median(values) for name, values in rounds.items()}
    print(f"the controller's sample alone {us['controller']:.2f} us, the plant's RK4 step "
          f"alone {us['plant']:.2f} us, the two in turn {us['both']:.2f} us a pair")  # fmt: skip
    print(f"  in turn beyond alone: {us['both'] - us['controller'] - us['plant']:+.2f} us")
    print(f"  the sample in turn with itself on other arrays, beyond alone: "
          f"{us['other data'] - 2 * us['controller']:+.2f} us")  # fmt: skip
    print(f"  the sample in turn with a sweep of {SWEEP_BYTES // 1000} KB "
          f"({us['sweep']:.2f} us alone), beyond alone: "
          f"{us['with sweep'] - us['controller'] - us['sweep']:+.2f} us")  # fmt: skip


if __name__ == "__main__":
    main()
