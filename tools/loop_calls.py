"""What the default loop's compiled calls cost inside the loop, each timed where it is called.

Not run by pytest. Wraps each named call with a timer in the module that calls it, runs the
default scenario (shortened to ``DURATION`` seconds, 4 by default) three times after the
warm-up, and prints, for the fastest run, each call's microseconds per control period and
its calls per period. The timers add some 0.2 us a call, counted in the period printed,
not in the calls. A call costs more here than repeated alone (``tools/hot_path_probe.py``):
between two of its calls the loop runs everything else. Run it alone on the machine:

    .venv/bin/python tools/loop_calls.py
"""

from __future__ import annotations

import sys
import time
from collections import Counter, defaultdict

import coopadapt.control.adaptive as adaptive
import coopadapt.plant.kkt as kkt
import coopadapt.plant.plant as plant
import coopadapt.sim as sim
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario

#: (module, name, label) of each call timed
CALLS = (
    (kkt, "rk4_step_checked", "the plant's RK4 step (kernels/inner_stages.py)"),
    (adaptive, "control_step", "the controller's sample (kernels/control_step.py)"),
    (kkt, "chain_solve", "the sensors' factors and solve (chain_solve)"),
    (kkt, "chain_resolve", "a solve with shared factors (chain_resolve)"),
    (sim, "euler_steps", "the estimates' step (euler_steps)"),
    (sim, "lyapunov_value", "V (lyapunov_value)"),
    (sim, "poses_xyzquat", "the record's poses (poses_xyzquat)"),
    (sim, "max_abs", "the loop's checks (max_abs)"),
    (plant, "max_abs", "the plant's checks (max_abs)"),
    (sim, "_sample_row", "the record's row (_sample_row, Python, with the poses)"),
)


def main(duration: float) -> None:
    """Print the table."""
    spent: defaultdict[str, float] = defaultdict(float)
    calls: Counter[str] = Counter()
    clock = time.perf_counter
    for module, name, label in CALLS:
        original = getattr(module, name)

        def timed(*args, _original=original, _label=label):
            start = clock()
            out = _original(*args)
            spent[_label] += clock() - start
            calls[_label] += 1
            return out

        setattr(module, name, timed)
    scenario = load_scenario(DEFAULT_SCENARIO).with_updates({"simulation.duration": duration})
    periods = round(duration * scenario.simulation.control_rate) + 1
    best = None
    for _ in range(3):
        built = build(scenario)
        built.warm_up()
        spent.clear()
        calls.clear()
        start = clock()
        built.run()
        wall = clock() - start
        if best is None or wall < best[0]:
            best = (wall, dict(spent), dict(calls))
    wall, spent_best, calls_best = best
    print(f"a period {wall / periods * 1e6:.1f} us (timers included); per period:")
    for label in sorted(spent_best, key=lambda k: -spent_best[k]):
        print(f"  {spent_best[label] / periods * 1e6:6.1f} us  {calls_best[label] / periods:4.2f} "
              f"calls  {label}")  # fmt: skip


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 4.0)
