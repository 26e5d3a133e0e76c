"""The desired path's compiled parts: the minimum-jerk profile and one waypoint leg.

:mod:`coopadapt.trajectory` samples its waypoint legs with :func:`leg_sample`, and the
controller's kernel (:func:`~coopadapt.kernels.control.control_signals`) with
:func:`path_sample_into` inside its own call, from the array a path hands it
(``Trajectory.path_input``): one Numba dispatch less a control period.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.so3 import exp3

__all__ = ["min_jerk", "leg_sample", "leg_sample_into", "path_sample_into"]

PACKED = 0.0  # path_input kinds: the desired state packed, or
LEG = 1.0  # a minimum-jerk leg, sampled at t


@njit(cache=True)
def min_jerk(tau: float) -> tuple[float, float, float]:
    """The quintic 10 s^3 - 15 s^4 + 6 s^5 and its first two derivatives, clamped to [0, 1]."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    ds = 30.0 * tau**2 * (1.0 - tau) ** 2
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
    return s, ds, dds


@njit(cache=True)
def leg_sample_into(t, leg, out):
    """One minimum-jerk leg at t into ``out`` (24,): ``[p, R (row-major), twist, acceleration]``.

    ``leg`` is ``[t0, duration, p0 (3), R0 (9, row-major), dp (3), theta (3), axis_world
    (3)]`` (one array: each argument costs Numba's dispatch); position along the segment,
    rotation ``R0 exp(s theta)`` (theta: the leg's body rotation vector).
    """
    t0, duration = leg[0], leg[1]
    s, ds, dds = min_jerk((t - t0) / duration)
    ds, dds = ds / duration, dds / duration**2
    turn = out[12:15]  # s theta, until the twist is written
    for i in range(3):
        turn[i] = s * leg[17 + i]
    step = exp3(turn)  # exp(s theta), (3, 3)
    for i in range(3):  # R0 exp(s theta), row-major, each entry matmul's sum in order
        for j in range(3):
            entry = 0.0
            for c in range(3):
                entry += leg[5 + 3 * i + c] * step[c, j]
            out[3 + 3 * i + j] = entry
    for i in range(3):
        dp, axis_world = leg[14 + i], leg[20 + i]
        out[i] = leg[2 + i] + s * dp
        out[12 + i] = ds * dp
        out[15 + i] = ds * axis_world
        out[18 + i] = dds * dp
        out[21 + i] = dds * axis_world


@njit(cache=True)
def leg_sample(t, leg):
    """:func:`leg_sample_into` into a new array (24,)."""
    out = np.empty(24)
    leg_sample_into(t, leg, out)
    return out


@njit(cache=True)
def path_sample_into(t, path, out):
    """The desired state at t packed into ``out`` (24,), from a path's ``path_input``.

    ``path[0]`` is the kind: ``PACKED`` (0), the state itself in ``path[1:25]``, or ``LEG``
    (1), a leg of :func:`leg_sample_into` in ``path[1:24]``.
    """
    if path[0] == LEG:
        leg_sample_into(t, path[1:24], out)
    else:
        out[:] = path[1:25]
