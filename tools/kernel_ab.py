"""The plant's compiled step and factorisation, this working tree against a commit, in one process.

Not run by pytest. As ``tools/ab_in_process.py`` does for the whole loop: the commit's
``src/coopadapt`` is extracted and renamed ``coopadapt_ab``, both build the default scenario,
and each version's ``rk4_step_checked`` (its first stage factoring) and ``chain_factor``
with the A4 test (``kernel_parts.tested_factor``) run in a compiled loop at the initial
state, alternated 15 times. Prints each one's median and the median ratio (this tree over
the commit). Since 2026-12-24 (the fifth round) the step also factors its end state, which
the sensors' solve had done: some 3 us more a step here, less in the loop.

    .venv/bin/python tools/kernel_ab.py <commit>
"""

from __future__ import annotations

import importlib
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from ab_in_process import extract  # tools/, beside this file
from kernel_parts import compiled_loop, step_arguments, tested_factor


def timers(package: str):
    """``(step(N), factor(N))`` of one package at the default run's initial state."""
    scenario = importlib.import_module(f"{package}.scenario")
    stages = importlib.import_module(f"{package}.kernels.inner_stages")
    factors = importlib.import_module(f"{package}.kernels.kkt_factors")
    built = scenario.build(
        scenario.load_scenario(scenario.DEFAULT_SCENARIO).with_updates({"simulation.duration": 0.1})
    )
    plant, state = built.plant, built.initial_state
    chain = plant._chain
    tau = plant.holding_torques(state, np.zeros(plant.system.task.dim * plant.system.n_robots))
    chain._ensure_terms(state.q, state.qdot)
    step_args = step_arguments(plant, state, tau)
    factor_args = (chain._index, chain._constants, state.qdot.copy(),
                   *[a.copy() for a in chain._state_terms])  # fmt: skip
    step = compiled_loop(stages.rk4_step_checked, [f"a{i}" for i in range(len(step_args))])
    factor = compiled_loop(tested_factor(factors), [f"a{i}" for i in range(len(factor_args))])
    step(2, *step_args)
    factor(2, *factor_args)
    return (lambda n: step(n, *step_args)), (lambda n: factor(n, *factor_args))


def _us(timer, calls: int) -> float:
    start = time.perf_counter()
    timer(calls)
    return (time.perf_counter() - start) / calls * 1e6


def main(commit: str) -> None:
    """Print the two medians and their ratio for each kernel."""
    with tempfile.TemporaryDirectory() as folder:
        extract(commit, Path(folder))
        sys.path.insert(0, folder)
        ours, theirs = timers("coopadapt"), timers("coopadapt_ab")
        for which, label, calls in ((0, "rk4_step_checked", 2000), (1, "chain_factor", 20000)):
            a, b, ratios = [], [], []
            for _ in range(15):
                a.append(_us(ours[which], calls))
                b.append(_us(theirs[which], calls))
                ratios.append(a[-1] / b[-1])
            ratio = statistics.median(ratios)
            print(f"{label}: this tree {statistics.median(a):.2f} us, {commit} "
                  f"{statistics.median(b):.2f} us, ratio {ratio:.3f}")  # fmt: skip


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
