"""How many arrays the loop's compiled calls allocate: NRT allocations a call.

Not run by pytest. Sets ``NUMBA_NRT_STATS=1`` before Numba is imported (Numba counts its
runtime's allocations only then), runs the default scenario for 0.1 s, then calls each of
the loop's compiled calls 100 times at a state of that run and prints its allocations a
call: one for each array argument (unboxing an array from Python wraps it in a runtime
record, an allocation), and one for every temporary array the kernel makes (``np.empty``
and array expressions alike, freed before it returns or handed back); and the same for the
truncated copies of ``control_step`` that ``tools/kernel_parts.py`` times (the first holds
the arguments'). Beside it, the cost of one: a compiled
loop that allocates a 3-vector, fills and frees it, against the same arithmetic without
the array. Run it alone on the machine:

    .venv/bin/python tools/kernel_allocations.py
"""

from __future__ import annotations

import os

os.environ["NUMBA_NRT_STATS"] = "1"  # before Numba's import: it reads its config once

import time  # noqa: E402

import numpy as np  # noqa: E402
from kernel_parts import (  # noqa: E402  (tools/, beside this file)
    CONTROL_CUTS,
    default_run_and_sample,
    step_arguments,
    truncated_copies,
)
from numba import njit  # noqa: E402
from numba.core.runtime import rtsys  # noqa: E402

import coopadapt.kernels.control_step as control_step_module  # noqa: E402
from coopadapt.kernels.inner_stages import rk4_step_checked  # noqa: E402
from coopadapt.kernels.kkt_factors import chain_resolve  # noqa: E402

CALLS = 100


def allocations(function, args) -> float:
    """NRT allocations a call of ``function(*args)``."""
    function(*args)
    before = rtsys.get_allocation_stats().alloc
    for _ in range(CALLS):
        function(*args)
    return (rtsys.get_allocation_stats().alloc - before) / CALLS


@njit
def _with_array(n, a, b):
    s = 0.0
    for _ in range(n):
        out = np.empty(3)
        out[0] = a[1] * b[2] - a[2] * b[1]
        out[1] = a[2] * b[0] - a[0] * b[2]
        out[2] = a[0] * b[1] - a[1] * b[0]
        s += out[0] + out[1] + out[2]
        a[0] += 1e-9
    return s


@njit
def _without(n, a, b):
    s = 0.0
    for _ in range(n):
        x = a[1] * b[2] - a[2] * b[1]
        y = a[2] * b[0] - a[0] * b[2]
        z = a[0] * b[1] - a[1] * b[0]
        s += x + y + z
        a[0] += 1e-9
    return s


def _ns(loop) -> float:
    a, b = np.array([0.1, 0.2, 0.3]), np.array([0.4, 0.5, 0.6])
    loop(10, a, b)
    best = float("inf")
    for _ in range(7):
        start = time.perf_counter()
        loop(1_000_000, a, b)
        best = min(best, (time.perf_counter() - start) / 1e6 * 1e9)
    return best


def main() -> None:
    """Print the allocations a call and the cost of one."""
    built, sample_args = default_run_and_sample()
    plant, state = built.plant, built.initial_state
    tau = plant.holding_torques(state, np.zeros(plant.system.task.dim * plant.system.n_robots))
    step_args = step_arguments(plant, state, tau)
    chain = plant._chain
    resolve_args = (chain._index, chain._work, tau, np.zeros(6), np.empty(chain.out_size))
    print("NRT allocations a call, at a state of the default run:")
    for label, function, args in (
        ("the controller's sample (control_step)", control_step_module.control_step,
         sample_args),
        ("the plant's RK4 step (rk4_step_checked)", rk4_step_checked, step_args),
        ("the sensors' substitutions (chain_resolve)", chain_resolve, resolve_args),
    ):  # fmt: skip
        arrays = sum(isinstance(a, np.ndarray) for a in args)
        print(f"  {label:55s} {allocations(function, args):6.1f} ({arrays} array arguments)")
    print("the controller's sample's parts (truncated copies of control_step):")
    previous = 0.0
    for label, copy in truncated_copies(
        control_step_module.control_step, control_step_module, CONTROL_CUTS
    ):
        count = allocations(copy, sample_args)
        print(f"  {label:55s} {count:6.1f} (+{count - previous:.1f})")
        previous = count
    with_array, without = _ns(_with_array), _ns(_without)
    print(f"one allocation: a 3-vector made, filled and freed {with_array:.1f} ns an "
          f"iteration, the same arithmetic without it {without:.1f} ns")  # fmt: skip


if __name__ == "__main__":
    main()
