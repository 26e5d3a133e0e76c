"""What a 1 kHz period costs on this machine, and what a sleep before it adds (docs/realtime.md).

Two measurements of the default scenario at 1 kHz, in this one process (pin it with
``taskset -c 1`` to compare with the simulated robot's CPU):

1. the offline closed loop (:meth:`coopadapt.scenario.Built.run`, 3 s simulated) with its
   ``timings``: the controller's and the plant's mean cost per period;
2. the simulated robot's tick alone (latch a torque from the shared-memory block, advance
   the plant one period, measure, publish), 3000 ticks back to back ("busy") and 3000 ticks
   each after sleeping until 200 us before a 1 ms tick ("sleeping"): the p50, p99 and
   p99.9 of one tick.

Run from the repository root, under the exclusive lock of a shared machine:
flock -x /work/coord/cpu.lock taskset -c 1 .venv/bin/python docs/experiments/realtime_costs.py
"""

from __future__ import annotations

import time

import numpy as np

from coopadapt.realtime import Layout, SharedBlock, at_rate
from coopadapt.realtime.scheduling import fine_timer_slack, sleep_until
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario

TICKS = 3000


def offline(scenario) -> None:
    """The offline loop's cost per period, by part."""
    built = build(scenario.with_updates({"simulation.duration": 3.0}))
    built.warm_up()
    timings: dict[str, float] = {}
    built.run(timings=timings, record_lyapunov=False)
    periods = 3001
    print(
        "offline loop, us per period: "
        + ", ".join(f"{part} {seconds / periods * 1e6:.0f}" for part, seconds in timings.items())
    )


def ticks(scenario) -> None:
    """One simulated-robot tick, busy and after a sleep."""
    built = build(scenario)
    built.warm_up()
    plant, sensors, state = built.plant, built.sensors, built.initial_state
    system = plant.system
    tau = plant.holding_torques(state, np.zeros(system.task.dim * system.n_robots))
    tau = built.controller.compute(sensors.measure(state, tau), built.estimates).tau
    block = SharedBlock.create(Layout(system.nv, system.task.dim, system.n_robots), 1e-3, False)
    fine_timer_slack()
    try:
        for mode in ("busy", "sleeping", "busy"):
            spent = np.empty(TICKS)
            epoch = time.monotonic()
            for k in range(TICKS):
                if mode == "sleeping":
                    sleep_until(epoch + k * 1e-3, 2e-4)
                start = time.monotonic()
                block.read_torque()
                after = plant.advance(state, tau, 1e-3)
                block.publish(k, sensors.measure(after, tau), 0.0)
                spent[k] = time.monotonic() - start
            p50, p99, p999 = np.percentile(spent * 1e6, [50, 99, 99.9])
            print(f"robot tick, {mode:8s} us: p50 {p50:.0f}, p99 {p99:.0f}, p99.9 {p999:.0f}")
    finally:
        block.close()


def main() -> None:
    """Both measurements, printed."""
    scenario = at_rate(load_scenario(DEFAULT_SCENARIO), 1000.0)
    offline(scenario)
    ticks(scenario)


if __name__ == "__main__":
    main()
