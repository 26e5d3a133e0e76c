"""A whole fixed-rate session against the simulated robot: scenario in, :class:`LoopReport` out."""

from __future__ import annotations

import logging

from coopadapt.realtime.runner import LoopReport, run_fixed_rate
from coopadapt.realtime.scheduling import spare_cpus
from coopadapt.realtime.simulated import SimulatedRobot

__all__ = ["at_rate", "run_simulated"]

_log = logging.getLogger("coopadapt.realtime.session")


def at_rate(scenario, rate_hz: float = 1000.0):
    """``scenario`` controlled at ``rate_hz``, the plant stepping once per period.

    The plant's step is shortened to the period where it was longer.
    """
    period = 1.0 / rate_hz
    updates = {"simulation.control_rate": float(rate_hz)}
    step = scenario.simulation.plant_step
    if step is None or step > period:
        updates["simulation.plant_step"] = period
    return scenario.with_updates(updates)


def run_simulated(
    scenario,
    cycles: int,
    *,
    lockstep: bool = False,
    record: bool = False,
    pin: bool = True,
    spin_s: float = 8e-4,
    robot_spin_s: float | None = None,
    poll_sleep_s: float = 0.0,
    priority: int | None = None,
) -> LoopReport:
    """Run ``cycles`` samples of ``scenario`` against its plant in another process.

    At the scenario's own control rate; with ``pin``, the runner and the robot on two
    different CPUs. ``spin_s``: how long before a deadline the runner stops sleeping (on
    this machine a controller woken from a sleep computes 2-3 times slower than one kept
    busy: docs/realtime.md), ``robot_spin_s`` the same for the robot's ticks (None: the
    whole period, the robot never sleeps; with a ``priority``,
    :data:`coopadapt.realtime.simulated.FIFO_SPIN_SHARE` of it: :class:`SimulatedRobot`);
    the other options are :func:`run_fixed_rate`'s and :class:`SimulatedRobot`'s. The
    report's ``robot`` figures include the spin the robot used (``spin_s``).
    """
    from coopadapt.scenario import build

    built = build(scenario)
    built.warm_up()
    cpus = spare_cpus() if pin else []
    runner_cpu, robot_cpu = (cpus[0], cpus[1]) if len(cpus) >= 2 else (None, None)
    if pin and runner_cpu is None:
        _log.info("fewer than two CPUs available: the runner and the robot are not pinned")
    with SimulatedRobot(
        built, lockstep=lockstep, cpu=robot_cpu, spin_s=robot_spin_s, priority=priority
    ) as robot:
        _log.info(
            "running %d periods of %g ms against the simulated robot (pid %d%s)",
            cycles,
            1e3 * built.control_period,
            robot.pid,
            "" if runner_cpu is None else f"; CPU {runner_cpu} runner, CPU {robot_cpu} robot",
        )
        report = run_fixed_rate(
            robot,
            built.controller,
            built.estimates,
            cycles,
            spin_s=spin_s,
            cpu=runner_cpu,
            record=record,
            poll_sleep_s=poll_sleep_s,
            priority=priority,
        )
    report.robot = {
        "ticks": robot.ticks,
        "held": robot.held,
        "spin_s": robot.spin_s,
        **robot.figures,
    }
    return report
