"""Reference signals, Eqs. (33)-(42), computed from measured positions and velocities only.

Load (6-D, then restricted to the task rows). With ``R_e = R R_d^T`` and the errors

    e = [p - p_d; log(R_e)]                                  Eq. (29), SO(3) orientation error
    v_o = [v_d; R_e w_d] - gamma e                           Eq. (34)

the closed loop ``xdot = v_o`` gives ``edot = -gamma e`` exactly (the log's left-Jacobian
inverse maps ``-gamma e`` to itself), so position and orientation errors decay as
``exp(-gamma t)``; for ``R_e = I`` this is the paper's ``v_o = xdot_d - gamma e``.
Its rate, with ``w_e = w - R_e w_d`` and ``edot_o = J_l^-1(e_o) w_e``:

    vdot_o = [a_d - gamma (v - v_d); w_e x (R_e w_d) + R_e wdot_d - gamma edot_o].

Robot i (Eq. 33, with the paper's mu_i = -k_H): with ``u_i = T_i^T v_o`` (the grasp twist that
moves with the load),

    v_r = J_e^+ u - k_H P_J grad H,      J_e^+ = J_e^T (J_e J_e^T)^-1,  P_J = I - J_e^+ J_e,

which equals ``J_i^+ v_o - k_H P_Ji grad H`` since ``J_i^+ = J_e^+ T_i^T``; its rate uses
``d(J^+)/dt = -J^+ Jdot J^+ + P_J Jdot^T (J J^T)^-1``, ``Pdot = -(d(J^+)/dt J + J^+ Jdot)``,
``rdot_i = w x r_i`` and ``d/dt grad H = Hess H qdot``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coopadapt.control.redundancy import Cost
from coopadapt.model.robot import Robot
from coopadapt.model.task import TaskSpace
from coopadapt.spatial import cross
from coopadapt.trajectory import DesiredState

__all__ = [
    "LoadReference",
    "RobotReference",
    "load_reference",
    "robot_reference",
    "rotate_wrenches",
]


class LoadReference(NamedTuple):
    """The load's error and reference velocity, 6-D (world axes) and on the task rows."""

    error: np.ndarray  # e, (m,)
    error_rate: np.ndarray  # edot, (m,)
    velocity: np.ndarray  # v_o, (m,)
    velocity_rate: np.ndarray  # vdot_o, (m,)
    velocity6: np.ndarray  # v_o, (6,)
    velocity_rate6: np.ndarray  # vdot_o, (6,)


class RobotReference(NamedTuple):
    """One robot's reference velocity and its rate, and the redundancy cost terms."""

    velocity: np.ndarray  # v_r, (n,)
    velocity_rate: np.ndarray  # vdot_r, (n,)
    cost: float  # H(q)
    projected_gradient: np.ndarray  # P_J grad H, (n,)
    jacobian: np.ndarray  # J_e, (m, n)


def load_reference(
    task: TaskSpace,
    position: np.ndarray,
    rotation: np.ndarray,
    twist: np.ndarray,
    desired: DesiredState,
    gamma: float,
) -> LoadReference:
    """Eqs. (29), (34) and the rate of v_o, from the measured pose and twist (task rows)."""
    twist6 = task.embed(twist)
    v, w = twist6[:3], twist6[3:]
    v_d, w_d = desired.twist[:3], desired.twist[3:]
    a_d, wdot_d = desired.acceleration[:3], desired.acceleration[3:]
    r_e = rotation @ desired.rotation.T
    e_p = position - desired.position
    e_o = pin.log3(r_e)
    w_d_moved = r_e @ w_d
    w_err = w - w_d_moved
    jl_inv = pin.Jlog3(r_e).T  # left-Jacobian inverse of SO(3) at e_o
    edot_o = jl_inv @ w_err
    if not task.has_rotation:  # no orientation task: only positions are controlled
        e_o = np.zeros(3)
        edot_o = np.zeros(3)
        w_d_moved = w_d
        w_err = np.zeros(3)
    e6 = np.concatenate([e_p, e_o])
    edot6 = np.concatenate([v - v_d, edot_o])
    v_o6 = np.concatenate([v_d, w_d_moved]) - gamma * e6
    vdot_o6 = np.concatenate(
        [a_d - gamma * (v - v_d), cross(w_err, w_d_moved) + r_e @ wdot_d - gamma * edot_o]
    )
    return LoadReference(
        task.select(e6),
        task.select(edot6),
        task.select(v_o6),
        task.select(vdot_o6),
        v_o6,
        vdot_o6,
    )


def robot_reference(
    robot: Robot,
    data: pin.Data,
    q: np.ndarray,
    qdot: np.ndarray,
    offset: np.ndarray,
    load_angular_velocity: np.ndarray,
    load_ref: LoadReference,
    cost: Cost | None,
    null_space_gain: float,
) -> RobotReference:
    """Eq. (33) and its time derivative for one robot (see the module docstring)."""
    task = robot.task
    v6, vdot6 = load_ref.velocity6, load_ref.velocity_rate6
    w_o = v6[3:]
    r_dot = cross(load_angular_velocity, offset)
    u = task.select(np.concatenate([v6[:3] + cross(w_o, offset), w_o]))  # T^T v_o
    u_dot = task.select(
        np.concatenate([vdot6[:3] + cross(vdot6[3:], offset) + cross(w_o, r_dot), vdot6[3:]])
    )
    jac = robot.grasp_jacobian(data, q)  # (m, n)
    jac_dot = robot.grasp_jacobian_dot(data, q, qdot)  # (m, n)
    gram_inv = np.linalg.inv(jac @ jac.T)  # (m, m)
    pinv = jac.T @ gram_inv  # (n, m)
    proj = np.eye(robot.nv) - pinv @ jac  # (n, n)

    def pinv_rate_times(x):
        """d(J^+)/dt x."""
        lam = gram_inv @ x
        return -pinv @ (jac_dot @ (jac.T @ lam)) + proj @ (jac_dot.T @ lam)

    v_r = pinv @ u
    vdot_r = pinv_rate_times(u) + pinv @ u_dot
    if cost is None or null_space_gain == 0.0:
        value = 0.0 if cost is None else cost.value(q)
        grad_p = np.zeros(robot.nv) if cost is None else proj @ cost.gradient(q)
        return RobotReference(v_r, vdot_r, value, grad_p, jac)
    grad = cost.gradient(q)
    grad_p = proj @ grad
    # d/dt (P g) = Pdot g + P Hess qdot, with Pdot g = -(d(J^+)/dt (J g) + J^+ Jdot g)
    proj_rate_g = -(pinv_rate_times(jac @ grad) + pinv @ (jac_dot @ grad))
    grad_p_rate = proj_rate_g + proj @ cost.hessian_times(q, qdot)
    v_r = v_r - null_space_gain * grad_p
    vdot_r = vdot_r - null_space_gain * grad_p_rate
    return RobotReference(v_r, vdot_r, cost.value(q), grad_p, jac)


def rotate_wrenches(task: TaskSpace, rotation: np.ndarray, wrenches: np.ndarray) -> np.ndarray:
    """Rotate stacked task-row wrenches (m k,) by R: each [f; eta] -> [R f; R eta]."""
    m = task.dim
    out = np.empty_like(wrenches)
    for i in range(wrenches.size // m):
        six = task.embed(wrenches[i * m : (i + 1) * m])
        out[i * m : (i + 1) * m] = task.select(
            np.concatenate([rotation @ six[:3], rotation @ six[3:]])
        )
    return out
