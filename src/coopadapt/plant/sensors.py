"""Sensors: what a controller may see of the plant, with optional seeded noise and bias.

A :class:`Measurement` holds the joint encoders (q, qdot), the load's pose and twist (a motion
capture system, or the forward kinematics of robot 0) and the wrist force/torque sensors
(F_e: the wrench each robot applies on the load at its grasp point, world axes). The wrench
is the one acting under the torque applied just before the sample, as a real sensor read at
the start of a control cycle sees it.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coopadapt.errors import ParameterError
from coopadapt.plant.plant import Plant, PlantState

__all__ = ["Measurement", "NoiseModel", "Sensors"]


class Measurement(NamedTuple):
    """One sample of every sensor, at time ``t`` (s); immutable (a named tuple)."""

    t: float
    q: np.ndarray  # (n,), rad or m
    qdot: np.ndarray  # (n,), rad/s or m/s
    load_position: np.ndarray  # (3,), m, world
    load_rotation: np.ndarray  # (3, 3), load frame to world
    load_twist: np.ndarray  # (m,), [v; w] of the load frame origin, world axes, task rows
    wrenches: np.ndarray  # (m k,), F_e, [f; eta] per grasp, world axes, N and N m


@dataclass(frozen=True)
class NoiseModel:
    """White Gaussian noise (standard deviations) and constant biases, per channel.

    Units: rad (or m) for positions, rad/s (or m/s) for velocities, N and N m for wrenches,
    m and rad for the load pose. All zero by default (exact measurements, as in the paper).
    """

    joint_position_std: float = 0.0
    joint_velocity_std: float = 0.0
    joint_velocity_bias: float = 0.0
    wrench_std: float = 0.0
    wrench_bias: float = 0.0
    load_pose_std: float = 0.0
    load_twist_std: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in (f.name for f in dataclasses.fields(self) if f.name.endswith("_std")):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ParameterError(f"sensor noise {name}", value, "a non-negative number")


class Sensors:
    """Samples a :class:`Plant` through a :class:`NoiseModel` (exact by default).

    ``delay`` (whole samples) hands the controller the measurement taken that many samples
    earlier, stamped with the current time (the controller knows the clock, not the state).
    """

    def __init__(self, plant: Plant, noise: NoiseModel | None = None, delay: int = 0):
        if delay < 0 or int(delay) != delay:
            raise ParameterError("measurement delay", delay, "a whole number of periods >= 0")
        self.plant = plant
        self.noise = NoiseModel() if noise is None else noise
        self.delay = int(delay)
        self._rng = np.random.default_rng(self.noise.seed)
        self._queue: deque[Measurement] = deque()
        self._exact = self.noise == NoiseModel(seed=self.noise.seed)  # no noise, no bias

    def _noisy(self, value: np.ndarray, std: float, bias: float = 0.0) -> np.ndarray:
        if std == 0.0 and bias == 0.0:
            return value
        return value + bias + std * self._rng.standard_normal(value.shape)

    def measure(self, state: PlantState, tau: np.ndarray) -> Measurement:
        """Sample every sensor at ``state`` (``tau``: the torque acting), after the delay."""
        fresh = self._sample(state, tau)
        if self.delay == 0:
            return fresh
        self._queue.append(fresh)
        while len(self._queue) > self.delay + 1:
            self._queue.popleft()
        return self._queue[0]._replace(t=state.t)

    def _sample(self, state: PlantState, tau: np.ndarray) -> Measurement:
        position, rotation, twist, wrenches = self.plant.observe_arrays(state, tau)
        if self._exact:  # what the noisy path gives with every deviation zero
            return Measurement(state.t, state.q, state.qdot, position, rotation, twist, wrenches)
        n = self.noise
        if n.load_pose_std > 0.0:
            rotation = rotation @ pin.exp3(n.load_pose_std * self._rng.standard_normal(3))
        return Measurement(
            t=state.t,
            q=self._noisy(state.q, n.joint_position_std),
            qdot=self._noisy(state.qdot, n.joint_velocity_std, n.joint_velocity_bias),
            load_position=self._noisy(position, n.load_pose_std),
            load_rotation=rotation,
            load_twist=self._noisy(twist, n.load_twist_std),
            wrenches=self._noisy(wrenches, n.wrench_std, n.wrench_bias),
        )
