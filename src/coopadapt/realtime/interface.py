"""The robot interface of the fixed-rate loop: what a driver gives the runner and takes from it.

The runner (:func:`coopadapt.realtime.run_fixed_rate`) talks to a robot only through
:class:`RobotInterface`: the simulated robot (:class:`coopadapt.realtime.SimulatedRobot`, the
exact plant in another process) implements it, and so can a real arm's driver. A sample is the
:class:`coopadapt.plant.Measurement` the offline loop hands the controller (the same fields,
units and frames), with the index of its control period and the monotonic time by which its
torque must be written.

What a driver must guarantee (docs/realtime.md says it at length):

* one sample per period ``info.period_s``, its index counting the periods from 0 (a gap in
  the indices is a sample the driver published and the runner never saw);
* :meth:`RobotInterface.poll` and :meth:`RobotInterface.write` never block (microseconds);
* the torque written for sample ``i`` acts from the deadline of sample ``i`` for one period;
  a torque that is not there at a deadline leaves the last one acting (zero-order hold);
* ``deadline`` is on :func:`time.monotonic`'s clock (Linux's ``CLOCK_MONOTONIC``, shared by
  all processes), ``inf`` when the robot waits for each torque (a lockstep simulation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from coopadapt.errors import CoopAdaptError
from coopadapt.plant.sensors import Measurement

__all__ = ["RobotInfo", "Sample", "RobotInterface", "RobotLinkError"]


class RobotLinkError(CoopAdaptError):
    """The link to the robot broke: its process ended, it went silent, or it reported a fault."""


@dataclass(frozen=True)
class RobotInfo:
    """What the runner needs to know of a robot before the first sample.

    ``n_joints``: the length of q, qdot and tau, every robot's joints stacked in order;
    ``task_dim``: m, the rows of the load twist (and of each wrist wrench); ``n_robots``: k;
    ``lockstep``: True when the robot waits for each torque (then nothing is late).
    """

    period_s: float
    n_joints: int
    n_robots: int
    task_dim: int
    lockstep: bool = False


class Sample(NamedTuple):
    """One control period's measurement, its index and its torque's deadline (monotonic s)."""

    index: int
    measurement: Measurement
    deadline: float


@runtime_checkable
class RobotInterface(Protocol):
    """A robot the fixed-rate runner can drive (the simulated one, or a real arm's driver)."""

    info: RobotInfo

    def open(self) -> None:
        """Connect and get ready; the first sample comes only after :meth:`start`."""
        ...

    def start(self) -> None:
        """Begin the control session: samples start arriving once per period."""
        ...

    def poll(self) -> Sample | None:
        """The newest sample not returned before, or None; never blocks."""
        ...

    def write(self, index: int, tau: np.ndarray) -> None:
        """The joint torques (n_joints,), N m or N, answering sample ``index``; never blocks."""
        ...

    def check(self) -> None:
        """Raise :class:`RobotLinkError` (one line: what ended, how) if the link is down."""
        ...

    def close(self) -> None:
        """End the session and free everything (idempotent; called on every exit path)."""
        ...
