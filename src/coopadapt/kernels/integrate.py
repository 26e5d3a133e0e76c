"""The vector arithmetic of the loop's integrators, compiled: RK4's stages, the estimates' step."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["rk4_point", "rk4_combine", "rk4_combine_into", "euler_steps"]


@njit(cache=True)
def rk4_point(q, qdot, kq, kv, c, q_out, qdot_out):
    """Write ``[q + c kq, qdot + c kv]`` into ``(q_out, qdot_out)``: where a stage is evaluated."""
    for i in range(q.size):
        q_out[i] = q[i] + c * kq[i]
        qdot_out[i] = qdot[i] + c * kv[i]


@njit(cache=True)
def rk4_combine(q, qdot, k2q, k3q, k4q, k1v, k2v, k3v, k4v, h):
    """The RK4 update ``x + h/6 (k1 + 2 k2 + 2 k3 + k4)`` of (q, qdot), with k1q = qdot, (2, n)."""
    out = np.empty((2, q.size))
    rk4_combine_into(q, qdot, k2q, k3q, k4q, k1v, k2v, k3v, k4v, h, out)
    return out


@njit(cache=True)
def rk4_combine_into(q, qdot, k2q, k3q, k4q, k1v, k2v, k3v, k4v, h, out):
    """:func:`rk4_combine` into ``out`` (2, n)."""
    h6 = h / 6.0
    for i in range(q.size):
        out[0, i] = q[i] + h6 * (qdot[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i])
        out[1, i] = qdot[i] + h6 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i])


@njit(cache=True)
def euler_steps(robot, robot_rate, load, load_rate, period):
    """``(robot + period robot_rate, load + period load_rate)``: new arrays, one explicit step.

    The estimates' update over one control period (Eqs. (45)-(46) integrated), the same
    arithmetic as NumPy's ``a + period * b`` entry by entry. Each rate must have its
    estimate's size (the caller checks: :func:`coopadapt.sim.advance_estimates`).
    """
    robot_out = np.empty_like(robot)
    for i in range(robot.size):
        robot_out[i] = robot[i] + period * robot_rate[i]
    load_out = np.empty_like(load)
    for i in range(load.size):
        load_out[i] = load[i] + period * load_rate[i]
    return robot_out, load_out
