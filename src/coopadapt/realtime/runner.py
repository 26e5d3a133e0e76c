"""The fixed-rate runner: the controller answering each of the robot's samples before its deadline.

Every period ``T`` the robot publishes sample ``i`` (:class:`coopadapt.realtime.Sample`) and
latches the torque written for it at ``deadline_i`` (the start of the next period). The
runner, for each sample:

1. sleeps until ``spin_s`` before the previous sample's deadline (the earliest the next sample
   can come), then spins on :meth:`RobotInterface.poll` until it arrives (``t_read``);
2. computes the torque (``controller.compute``, the offline loop's call) and writes it
   (``t_write``);
3. updates the controller's estimates and internal state for the next sample (after the
   write, so off the latency path) by the offline loop's explicit step.

Definitions (docs/realtime.md): **latency** = ``t_write - t_read``, the controller's
own share; **response** = ``t_write - (deadline - T)``, the time from the period's start, so
with the robot's publishing and the runner's wake-up; a **missed deadline** = a sample whose
torque was written after its deadline (``t_write > deadline_i``), or never written because
a newer sample had replaced it when the runner came to read (a skipped index).
``missed_fraction`` = missed / (samples from the first to the last handled); ``read_late``
counts the late ones that were already late when read (the robot published late), and
``held_fraction`` is the robot's own count of ticks that found no new torque. Meanwhile the
garbage collector is paused (:class:`coopadapt.realtime.scheduling.CollectorPaused`) and the
runner pinned to its CPU.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from coopadapt.control.state import ControllerState
from coopadapt.errors import DivergenceError
from coopadapt.kernels.linalg import max_abs
from coopadapt.realtime.interface import RobotInterface, RobotLinkError, Sample
from coopadapt.realtime.scheduling import (
    CollectorPaused,
    fine_timer_slack,
    pin_to_cpu,
    raise_priority,
    restore_cpus,
    restore_priority,
)
from coopadapt.sim import DIVERGENCE_ERROR_LIMIT, advance_estimates

__all__ = ["run_fixed_rate", "LoopReport"]

_CHECK_EVERY_S = 0.01  # while waiting for a sample, how often the link is checked
_LOCKSTEP_POLL_S = 2e-5


@dataclass
class LoopReport:
    """What a fixed-rate run measured, per handled sample (arrays of ``cycles``), and why it ended.

    Times in microseconds; ``indices`` are the robot's sample indices; with ``record`` the
    run also keeps the measured q (cycles, n), the torques written (cycles, n) and t.
    """

    period_s: float
    indices: np.ndarray  # (cycles,)
    latency_us: np.ndarray  # (cycles,) t_write - t_read
    response_us: np.ndarray  # (cycles,) t_write - period start
    slack_us: np.ndarray  # (cycles,) deadline - t_write, negative when late
    cycles: int = 0
    failure: str | None = None
    garbage_objects: int = 0  # cycles the paused collector found when the run ended
    q: np.ndarray | None = None
    tau: np.ndarray | None = None
    t: np.ndarray | None = None
    robot: dict = field(default_factory=dict)  # the robot's own figures, if it gives any

    @property
    def periods(self) -> int:
        """Samples from the first handled to the last (handled or skipped)."""
        return 0 if self.cycles == 0 else int(self.indices[self.cycles - 1] - self.indices[0] + 1)

    @property
    def late(self) -> int:
        """Handled samples whose torque was written after their deadline."""
        return int(np.count_nonzero(self.slack_us[: self.cycles] < 0.0))

    @property
    def read_late(self) -> int:
        """Handled samples read after their deadline had passed (late before the controller ran)."""
        n = self.cycles
        read_us = self.response_us[:n] - self.latency_us[:n]  # from the period's start
        return int(np.count_nonzero(read_us > self.period_s * 1e6))

    @property
    def skipped(self) -> int:
        """Samples never handled: a newer one had replaced them."""
        return self.periods - self.cycles

    def figures(self) -> dict:
        """The ``realtime_1khz`` figures: latency percentiles (us), misses, the counts."""
        n = self.cycles
        lat, resp = self.latency_us[:n], self.response_us[:n]
        p = np.percentile(lat, [50, 99, 99.9]) if n else [math.nan] * 3
        r = np.percentile(resp, [50, 99, 99.9]) if n else [math.nan] * 3
        missed = self.late + self.skipped
        ticks, held = self.robot.get("ticks", 0), self.robot.get("held", 0)
        return {
            "p50_us": float(p[0]),
            "p99_us": float(p[1]),
            "p999_us": float(p[2]),
            "max_us": float(lat.max()) if n else math.nan,
            "missed_fraction": missed / self.periods if n else math.nan,
            "missed": missed,
            "late": self.late,
            "read_late": self.read_late,
            "skipped": self.skipped,
            "held_fraction": held / ticks if ticks else math.nan,
            "cycles": n,
            "period_s": self.period_s,
            "response_p50_us": float(r[0]),
            "response_p999_us": float(r[2]),
            "response_max_us": float(resp.max()) if n else math.nan,
            "garbage_objects": self.garbage_objects,
            "failure": self.failure,
            "robot": dict(self.robot),
        }


def run_fixed_rate(
    robot: RobotInterface,
    controller,
    estimates: ControllerState,
    cycles: int,
    *,
    spin_s: float = 8e-4,
    cpu: int | None = None,
    record: bool = False,
    link_timeout_s: float = 1.0,
    poll_sleep_s: float = 0.0,
    priority: int | None = None,
) -> LoopReport:
    """Start ``robot`` (opened) and answer ``cycles`` samples with ``controller``.

    A divergence (non-finite torques, which are never written, or a load error above the
    offline loop's limit) ends the run with ``failure`` set; a robot that fails, ends or is
    silent for ``link_timeout_s`` raises :class:`RobotLinkError`. The caller closes the robot.
    """
    info = robot.info
    period = info.period_s
    n = info.n_joints
    report = LoopReport(
        period_s=period,
        indices=np.zeros(cycles, dtype=np.int64),
        latency_us=np.zeros(cycles),
        response_us=np.zeros(cycles),
        slack_us=np.zeros(cycles),
    )
    if record:
        report.q, report.tau, report.t = (
            np.zeros((cycles, n)),
            np.zeros((cycles, n)),
            np.zeros(cycles),
        )
    previous_cpus = pin_to_cpu(cpu)
    previous_policy = raise_priority(priority)
    fine_timer_slack()
    clock = time.monotonic
    pause = _LOCKSTEP_POLL_S if info.lockstep else poll_sleep_s
    try:
        with CollectorPaused() as collector:
            robot.start()
            wake = clock()
            for i in range(cycles):
                sample = _next_sample(robot, wake, link_timeout_s, pause)
                t_read = clock()
                out = controller.compute(sample.measurement, estimates)
                failure = _diverged(sample, out)
                if failure is not None:
                    report.failure = failure
                    break
                robot.write(sample.index, out.tau)
                t_write = clock()
                report.indices[i] = sample.index
                report.latency_us[i] = (t_write - t_read) * 1e6
                report.response_us[i] = (t_write - (sample.deadline - period)) * 1e6
                report.slack_us[i] = (sample.deadline - t_write) * 1e6
                report.cycles = i + 1
                if record:
                    report.q[i], report.tau[i], report.t[i] = (
                        sample.measurement.q,
                        out.tau,
                        sample.measurement.t,
                    )
                estimates = advance_estimates(controller, estimates, out, period)
                wake = sample.deadline - spin_s
    finally:
        restore_priority(previous_policy)
        restore_cpus(previous_cpus)
    report.garbage_objects = collector.garbage_objects
    return report


def _next_sample(robot: RobotInterface, wake: float, link_timeout_s: float, pause: float) -> Sample:
    """The next sample: sleep until ``wake``, then poll (``pause`` s apart), checking the link."""
    clock = time.monotonic
    if math.isfinite(wake) and wake > clock():  # a lockstep robot's deadline is inf
        time.sleep(max(0.0, wake - clock()))
    start = next_check = clock()
    while True:
        sample = robot.poll()
        if sample is not None:
            return sample
        now = clock()
        if now >= next_check:
            robot.check()
            if now - start > link_timeout_s:
                raise RobotLinkError(
                    f"no sample from the robot for {link_timeout_s:g} s; the robot is alive "
                    "but silent (raise link_timeout_s on a slow machine)"
                )
            next_check = now + _CHECK_EVERY_S
        if pause:
            time.sleep(pause)


def _diverged(sample: Sample, out) -> str | None:
    """Why the run must stop before this torque is written, or None."""
    t = sample.measurement.t
    if not math.isfinite(max_abs(out.tau)):
        return str(DivergenceError(t, "the controller's torques are non-finite (not written)"))
    err = max_abs(out.error)
    if err > DIVERGENCE_ERROR_LIMIT:
        return str(DivergenceError(t, f"the load error reached {err:.3g} m or rad"))
    return None
