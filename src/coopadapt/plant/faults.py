"""Faults of the true system that the paper's proofs leave out (all off by default).

* actuator torque limits: the commanded torque is clipped per joint (N m, N);
* unmodelled joint friction: viscous ``b qdot`` and Coulomb ``c tanh(qdot / eps)``, acting
  against the motion;
* a bounded external wrench on the load (world axes, about the load frame origin), constant
  or ``amplitude sin(2 pi f t)``.

Sensor noise, bias and delay are in :mod:`coopadapt.plant.sensors`; a payload change is
``Plant.set_load``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from coopadapt.errors import ParameterError

__all__ = ["PlantFaults"]


@dataclass(frozen=True)
class PlantFaults:
    """Torque limits, friction and an external load wrench; ``PlantFaults()`` is none."""

    torque_limits: np.ndarray | None = None  # (n,), N m or N, positive
    viscous_friction: float = 0.0  # N m s/rad
    coulomb_friction: float = 0.0  # N m
    friction_smoothing: float = 0.01  # rad/s, the width of the tanh
    external_wrench: np.ndarray = field(default_factory=lambda: np.zeros(6))  # N, N m
    external_frequency: float = 0.0  # Hz; 0 for a constant wrench

    def __post_init__(self):
        if self.torque_limits is not None:
            limits = np.asarray(self.torque_limits, dtype=float)
            if np.any(limits <= 0.0) or not np.all(np.isfinite(limits)):
                raise ParameterError("torque limits", limits.tolist(), "positive and finite")
            object.__setattr__(self, "torque_limits", limits)
        for name in ("viscous_friction", "coulomb_friction", "external_frequency"):
            if getattr(self, name) < 0.0:
                raise ParameterError(name, getattr(self, name), "non-negative")
        wrench = np.asarray(self.external_wrench, dtype=float)
        if wrench.shape != (6,):
            raise ParameterError("external wrench", wrench.tolist(), "six numbers [f; eta]")
        object.__setattr__(self, "external_wrench", wrench)
        #: whether any friction acts
        object.__setattr__(
            self, "has_friction", self.viscous_friction > 0.0 or self.coulomb_friction > 0.0
        )
        #: whether an external wrench acts on the load
        object.__setattr__(self, "has_wrench", bool(np.any(wrench != 0.0)))

    def applied_torque(self, tau: np.ndarray) -> np.ndarray:
        """The torque the actuators deliver: the command clipped to the limits."""
        if self.torque_limits is None:
            return tau
        return np.clip(tau, -self.torque_limits, self.torque_limits)

    def friction_torque(self, qdot: np.ndarray) -> np.ndarray:
        """The friction torque acting on the joints (opposing the motion)."""
        return -(
            self.viscous_friction * qdot
            + self.coulomb_friction * np.tanh(qdot / self.friction_smoothing)
        )

    def wrench(self, t: float) -> np.ndarray | None:
        """The external wrench on the load at time t (s), or None when there is none."""
        if not self.has_wrench:
            return None
        if self.external_frequency == 0.0:
            return self.external_wrench
        return self.external_wrench * np.sin(2.0 * np.pi * self.external_frequency * t)
