"""Desired load paths: hold, waypoints with minimum-jerk timing, circle and figure-eight.

Each path gives, at time t (s), the load frame's desired pose (position in m, rotation), its
twist ``[v; w]`` (m/s, rad/s, world axes) and the time derivative of that twist. Paths are
smooth (C2), so ``xdd_d`` is bounded (assumption A3).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
import pinocchio as pin

from coopadapt.errors import ParameterError
from coopadapt.kernels.paths import LEG, PACKED, leg_sample, min_jerk

__all__ = [
    "DesiredState",
    "Trajectory",
    "Hold",
    "Waypoints",
    "Circle",
    "FigureEight",
    "min_jerk",
    "pack_desired",
    "unpack_desired",
]


class DesiredState(NamedTuple):
    """The desired load motion at one instant."""

    position: np.ndarray  # (3,), m
    rotation: np.ndarray  # (3, 3)
    twist: np.ndarray  # (6,), [v; w], world
    acceleration: np.ndarray  # (6,), d/dt of twist


class Trajectory(Protocol):
    """Anything that gives a :class:`DesiredState` at a time.

    The paths here also have ``sample_packed(t)``, the same numbers in one new array
    (:func:`pack_desired`), and ``path_input(t)``, what the controller's kernel samples
    itself (:func:`coopadapt.kernels.paths.path_sample_into`): ``[0, packed state (24)]``
    or ``[1, minimum-jerk leg (23)]``, an array the path may keep (the caller must not
    write it).
    """

    def sample(self, t: float) -> DesiredState:
        """The desired state at time ``t`` (s)."""
        ...


def pack_desired(desired: DesiredState) -> np.ndarray:
    """``[position (3), rotation (9, row-major), twist (6), acceleration (6)]``, (24,)."""
    out = np.empty(24)
    out[:3] = desired.position
    out[3:12] = np.reshape(desired.rotation, 9)
    out[12:18] = desired.twist
    out[18:24] = desired.acceleration
    return out


def unpack_desired(packed: np.ndarray) -> DesiredState:
    """The :class:`DesiredState` whose fields are views of ``packed`` (:func:`pack_desired`)."""
    return DesiredState(packed[:3], packed[3:12].reshape(3, 3), packed[12:18], packed[18:24])


class _PackedPath:
    """A path that hands out ``path_input(t)``; :meth:`sample` and :meth:`sample_packed` follow."""

    def path_input(self, t: float) -> np.ndarray:
        """What the controller's kernel samples (see :class:`Trajectory`)."""
        raise NotImplementedError

    def sample(self, t: float) -> DesiredState:
        """The desired state at time ``t`` (s): position, rotation, twist, acceleration."""
        return unpack_desired(self.sample_packed(t))

    def sample_packed(self, t: float) -> np.ndarray:
        """:meth:`sample` packed (:func:`pack_desired`), a new array."""
        path = self.path_input(t)
        return leg_sample(t, path[1:24]) if path[0] == LEG else path[1:].copy()


@dataclass(frozen=True)
class Hold(_PackedPath):
    """Stay at one pose."""

    pose: pin.SE3

    def __post_init__(self):
        path = np.zeros(25)  # at rest: zero twist and acceleration
        path[0] = PACKED
        path[1:4] = self.pose.translation
        path[4:13] = np.reshape(self.pose.rotation, 9)
        object.__setattr__(self, "_path", path)

    def path_input(self, t: float) -> np.ndarray:
        """What the controller's kernel samples (see :class:`Trajectory`): the held state."""
        return self._path


@dataclass(frozen=True)
class Waypoints(_PackedPath):
    """Poses reached at given times, each leg timed by a minimum-jerk profile.

    Position moves along the straight segment and orientation along the geodesic
    ``R_a exp(s log(R_a^T R_b))``; velocity and acceleration are zero at every waypoint.
    Before the first time the path holds the first pose, after the last it holds the last.
    """

    times: tuple[float, ...]
    poses: tuple[pin.SE3, ...]

    def __post_init__(self):
        times = tuple(float(t) for t in self.times)
        if len(times) != len(self.poses) or len(times) < 1:
            raise ParameterError("waypoints", len(self.poses), f"{len(times)} poses, one a time")
        if any(b <= a for a, b in zip(times[:-1], times[1:], strict=True)):
            raise ParameterError("waypoint times", list(times), "strictly increasing")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "poses", tuple(self.poses))
        legs = []  # per leg, as path_input hands it: the kind, then start, duration,
        # start position and rotation, translation, body rotation vector, its world axis
        for (t0, t1), (a, b) in zip(
            zip(times[:-1], times[1:], strict=True),
            zip(self.poses[:-1], self.poses[1:], strict=True),
            strict=True,
        ):
            theta = pin.log3(a.rotation.T @ b.rotation)
            legs.append(
                np.concatenate(
                    [
                        [LEG, t0, t1 - t0],
                        a.translation,
                        np.ascontiguousarray(a.rotation).ravel(),
                        b.translation - a.translation,
                        theta,
                        a.rotation @ theta,
                    ]
                )
            )
        object.__setattr__(self, "_legs", tuple(legs))
        object.__setattr__(self, "_ends", (Hold(self.poses[0]), Hold(self.poses[-1])))

    def path_input(self, t: float) -> np.ndarray:
        """What the controller's kernel samples (see :class:`Trajectory`): the leg at t."""
        times = self.times
        if t <= times[0] or len(times) == 1:
            return self._ends[0].path_input(t)
        if t >= times[-1]:
            return self._ends[1].path_input(t)
        return self._legs[bisect.bisect_right(times, t) - 1]


def _ramped_phase(t: float, omega: float, ramp: float) -> tuple[float, float, float]:
    """Phase, rate and acceleration of a rotation that speeds up smoothly to ``omega``."""
    if ramp <= 0.0:
        return omega * t, omega, 0.0
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t >= ramp:
        return omega * (t - 0.5 * ramp), omega, 0.0
    u = t / ramp
    s, ds, _ = min_jerk(u)
    integral = ramp * (2.5 * u**4 - 3.0 * u**5 + u**6)  # integral of the quintic
    return omega * integral, omega * s, omega * ds / ramp


def _planar_curve(start: pin.SE3, axes, curve, t: float, period: float, ramp: float):
    """A fixed-orientation path ``p0 + B f(phi(t))`` in the plane of two world axes, packed.

    ``curve(phi)`` gives f, df/dphi and d2f/dphi2 (2-vectors); phi(t) is ramped in. Returns
    the desired state as ``path_input`` hands it: ``[0, packed (24)]`` (:func:`pack_desired`).
    """
    phi, dphi, ddphi = _ramped_phase(t, 2.0 * np.pi / period, ramp)
    f, df, ddf = curve(phi)
    basis = np.eye(3)[:, list(axes)]  # (3, 2)
    out = np.zeros(25)  # no angular velocity or acceleration
    out[0] = PACKED
    out[1:4] = start.translation + basis @ f
    out[4:13] = np.reshape(start.rotation, 9)
    out[13:16] = basis @ (df * dphi)
    out[19:22] = basis @ (ddf * dphi**2 + df * ddphi)
    return out


@dataclass(frozen=True)
class Circle(_PackedPath):
    """A circle in the plane of two world axes, orientation fixed, speed ramped in smoothly.

    The load frame starts at ``start`` (on the circle) and goes round a centre ``radius``
    metres away along ``-axis_u``, with period ``period`` (s) once ramped up over ``ramp`` s.
    """

    start: pin.SE3
    radius: float
    period: float
    axes: tuple[int, int] = (0, 1)
    ramp: float = 1.0

    def path_input(self, t: float) -> np.ndarray:
        """What the controller's kernel samples (see :class:`Trajectory`), a new array."""
        r = self.radius

        def curve(phi):
            c, s = np.cos(phi), np.sin(phi)
            return r * np.array([c - 1.0, s]), r * np.array([-s, c]), r * np.array([-c, -s])

        return _planar_curve(self.start, self.axes, curve, t, self.period, self.ramp)


@dataclass(frozen=True)
class FigureEight(_PackedPath):
    """A lemniscate ``(a sin phi, a sin phi cos phi)`` in the plane of two world axes."""

    start: pin.SE3
    size: float
    period: float
    axes: tuple[int, int] = (0, 1)
    ramp: float = 1.0

    def path_input(self, t: float) -> np.ndarray:
        """What the controller's kernel samples (see :class:`Trajectory`), a new array."""
        a = self.size

        def curve(phi):
            s1, s2 = np.sin(phi), np.sin(2.0 * phi)
            return (
                np.array([a * s1, 0.5 * a * s2]),
                np.array([a * np.cos(phi), a * np.cos(2.0 * phi)]),
                np.array([-a * s1, -2.0 * a * s2]),
            )

        return _planar_curve(self.start, self.axes, curve, t, self.period, self.ramp)
