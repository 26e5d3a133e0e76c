"""The simulated robot's own process: the exact plant stepped once per period behind the link.

:func:`robot_process` is what :class:`coopadapt.realtime.SimulatedRobot` starts, as
``python -m coopadapt.realtime.plant_process`` (a fresh interpreter in a session of its own:
no state inherited, the caller's main module not re-imported, a terminal's Ctrl-C not
delivered to it), the scenario pickled on its standard input. It builds the scenario's
plant and sensors (:func:`coopadapt.scenario.build`, the same objects the offline loop uses),
waits for the runner's ``go``, then at each tick ``k`` (``epoch + k T`` on the monotonic
clock):

1. latches the torque: the one written for sample ``k - 1`` if it is there, else the last one
   latched stays (zero-order hold; the tick counts as *held*);
2. advances the plant one period with it (:meth:`coopadapt.plant.Plant.advance`);
3. publishes sample ``k``: the sensors at the new state under that torque, with the deadline
   ``epoch + (k + 1) T``.

This is the offline loop's order (:func:`coopadapt.sim.run_closed_loop`: measure under the
torque held until then, compute, hold the new torque for a period), so in lockstep mode,
where step 1 waits for the torque of sample ``k - 1`` instead of the clock, the two loops
compute the same numbers. The process ignores SIGINT (the runner stops it) and stops by
itself if its parent disappears.
"""

from __future__ import annotations

import math
import os
import pickle
import signal
import sys
import time
from multiprocessing import resource_tracker

import numpy as np

from coopadapt.realtime.scheduling import (
    CollectorPaused,
    fine_timer_slack,
    pin_to_cpu,
    raise_priority,
    sleep_until,
)
from coopadapt.realtime.shm import COMMAND, FIGURE_NAMES, STATUS, SharedBlock

__all__ = ["robot_process", "main"]

START_MARGIN_S = 0.005  # between the runner's go and tick 0
_LOCKSTEP_POLL_S = 2e-5  # the lockstep wait's sleep between two looks at the torque
_PARENT_CHECK_TICKS = 256  # ticks between two checks that the parent is alive
_STATS_CAPACITY = 1 << 20  # ticks kept for the robot's own timing figures (a ring)


def robot_process(
    name: str, scenario, cpu: int | None, parent_pid: int, spin_s: float, priority: int | None
) -> None:
    """Serve the plant of ``scenario`` through the shared-memory block ``name`` until stopped.

    A failure is stored in the block as a one-line message (status ``failed``) and ends the
    process with exit code 1.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    block = SharedBlock.attach(name)
    # attaching registered the segment with this process's own resource tracker, which
    # would unlink it when this process ends: the runner owns it
    resource_tracker.unregister(block.segment._name, "shared_memory")
    try:
        _serve(block, scenario, cpu, parent_pid, spin_s, priority)
    except Exception as err:  # the runner reads it: one line, what failed
        block.set_error(f"{type(err).__name__}: {err}")
        block.v["status"][0] = STATUS["failed"]
        block.close()
        raise SystemExit(1) from None
    block.close()


def _parent_gone(parent_pid: int) -> bool:
    return os.getppid() != parent_pid


def _serve(block: SharedBlock, scenario, cpu, parent_pid: int, spin_s: float, priority) -> None:
    from coopadapt.scenario import build

    built = build(scenario)
    built.warm_up()  # the compiled kernels loaded before the first tick
    plant = built.plant
    state = built.initial_state
    tau = plant.holding_torques(state, np.zeros(plant.system.task.dim * plant.system.n_robots))
    v = block.v
    pin_to_cpu(cpu)
    raise_priority(priority)
    fine_timer_slack()
    v["pid"][0] = os.getpid()
    v["status"][0] = STATUS["ready"]
    command = v["command"]
    while command[0] == COMMAND["wait"]:
        if _parent_gone(parent_pid):
            return
        time.sleep(1e-3)
    if command[0] == COMMAND["stop"]:
        return
    with CollectorPaused():  # no collection inside a tick, as in the runner
        _tick(block, built, state, tau, parent_pid, spin_s)


def _tick(block: SharedBlock, built, state, tau, parent_pid: int, spin_s: float) -> None:
    """Latch, step, publish at every tick until the runner says stop (or disappears)."""
    plant, sensors, period = built.plant, built.sensors, built.control_period
    load_change = built.load_change
    v = block.v
    command = v["command"]
    lockstep = bool(v["lockstep"][0])
    epoch = time.monotonic() + START_MARGIN_S
    v["epoch"][0] = epoch
    v["status"][0] = STATUS["running"]
    plant_s = np.zeros(_STATS_CAPACITY)
    late_s = np.zeros(_STATS_CAPACITY)
    held = 0
    if load_change is not None and state.t >= load_change[0] - 1e-12:
        plant.set_load(load_change[1])
        load_change = None
    if not lockstep:
        sleep_until(epoch, spin_s)
    block.publish(0, sensors.measure(state, tau), math.inf if lockstep else epoch + period)
    k = 0
    clock = time.monotonic
    while True:
        k += 1
        tick = epoch + k * period
        if lockstep:
            polls = 0
            while v["tau_index"][0] < k - 1 and command[0] != COMMAND["stop"]:
                polls += 1
                if polls % _PARENT_CHECK_TICKS == 0 and _parent_gone(parent_pid):
                    return  # nobody is left to read the figures
                time.sleep(_LOCKSTEP_POLL_S)
        else:
            sleep_until(tick, spin_s)
        start = clock()
        if command[0] == COMMAND["stop"]:
            break
        index, latest = block.read_torque()
        if index == k - 1:
            tau = latest
        else:
            held += 1
        state = plant.advance(state, tau, period)
        if load_change is not None and state.t >= load_change[0] - 1e-12:
            plant.set_load(load_change[1])
            load_change = None
        block.publish(k, sensors.measure(state, tau), math.inf if lockstep else tick + period)
        slot = k % _STATS_CAPACITY
        plant_s[slot] = clock() - start
        late_s[slot] = start - tick
        v["ticks"][0] = k
        v["held"][0] = held
        if k % _PARENT_CHECK_TICKS == 0 and _parent_gone(parent_pid):
            break
    kept = slice(1, min(k, _STATS_CAPACITY))  # the ticks that stepped the plant
    _write_figures(block, plant_s[kept], late_s[kept], lockstep)
    v["status"][0] = STATUS["stopped"]


def _write_figures(block: SharedBlock, plant_s: np.ndarray, late_s: np.ndarray, lockstep) -> None:
    if plant_s.size == 0:
        return
    us = 1e6
    values = [*np.percentile(plant_s * us, [50, 99, 99.9]), plant_s.max() * us]
    if lockstep:  # no clock: no lateness
        values += [math.nan] * 4
    else:
        values += [*np.percentile(late_s * us, [50, 99, 99.9]), late_s.max() * us]
    block.v["figures"][: len(FIGURE_NAMES)] = values


def main(argv: list[str] | None = None) -> None:
    """``python -m coopadapt.realtime.plant_process NAME CPU PARENT_PID SPIN_S PRIORITY``.

    The scenario comes pickled on stdin; ``CPU`` and ``PRIORITY`` are ``-`` for none.
    """
    name, cpu, parent_pid, spin_s, priority = sys.argv[1:] if argv is None else argv
    scenario = pickle.loads(sys.stdin.buffer.read())
    robot_process(
        name,
        scenario,
        None if cpu == "-" else int(cpu),
        int(parent_pid),
        float(spin_s),
        None if priority == "-" else int(priority),
    )


if __name__ == "__main__":
    main()
