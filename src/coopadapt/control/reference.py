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

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coopadapt.control.redundancy import Cost
from coopadapt.model.robot import Robot
from coopadapt.model.task import TaskSpace
from coopadapt.spatial import cross, skew
from coopadapt.trajectory import DesiredState

__all__ = [
    "LoadReference",
    "RobotReference",
    "load_reference",
    "robot_references",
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
    """Robots' reference velocities and rates, and the redundancy cost terms (robot first)."""

    velocity: np.ndarray  # v_r, (g, n)
    velocity_rate: np.ndarray  # vdot_r, (g, n)
    cost: np.ndarray  # H(q), (g,)
    projected_gradient: np.ndarray  # P_J grad H, (g, n)
    jacobian: np.ndarray  # J_e, (g, m, n)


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


def robot_references(
    robots: Sequence[Robot],
    datas: Sequence[pin.Data],
    q: np.ndarray,
    qdot: np.ndarray,
    offsets: np.ndarray,
    load_angular_velocity: np.ndarray,
    load_ref: LoadReference,
    costs: Sequence[Cost | None],
    null_space_gains: np.ndarray,
) -> RobotReference:
    """Eq. (33) and its time derivative for g robots of equal size at once (batched).

    ``q``, ``qdot``: (g, n); ``offsets``: the r_i, (g, 3); the result's arrays carry the
    robot index first: ``velocity`` (g, n), ``jacobian`` (g, m, n), ``cost`` (g,). See the
    module docstring for the formulas.
    """
    task = robots[0].task
    g, n = q.shape
    rows = list(task.rows)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    jac = np.empty((g, 6, n))
    jac_dot = np.empty((g, 6, n))
    for i, (robot, data) in enumerate(zip(robots, datas, strict=True)):
        pin.computeJointJacobiansTimeVariation(robot.model, data, q[i], qdot[i])
        pin.updateFramePlacement(robot.model, data, robot.grasp_frame_id)
        jac[i] = pin.getFrameJacobian(robot.model, data, robot.grasp_frame_id, lwa)
        jac_dot[i] = pin.getFrameJacobianTimeVariation(robot.model, data, robot.grasp_frame_id, lwa)
    if not task.is_full:
        jac, jac_dot = jac[:, rows], jac_dot[:, rows]
    v6, vdot6 = load_ref.velocity6, load_ref.velocity_rate6
    # cross products with one common vector a, row by row: a x r_i = r_i @ S(a)^T
    skew_w_o_t = skew(v6[3:]).T
    r_dot = offsets @ skew(load_angular_velocity).T  # w x r_i, (g, 3)
    u6 = np.empty((g, 6))
    u6[:, :3] = v6[:3] + offsets @ skew_w_o_t  # T^T v_o: the grasp twist
    u6[:, 3:] = v6[3:]
    udot6 = np.empty((g, 6))
    udot6[:, :3] = vdot6[:3] + offsets @ skew(vdot6[3:]).T + r_dot @ skew_w_o_t
    udot6[:, 3:] = vdot6[3:]
    u, u_dot = (u6, udot6) if task.is_full else (u6[:, rows], udot6[:, rows])
    jac_t = jac.transpose(0, 2, 1)  # (g, n, m)
    gram_inv = np.linalg.inv(jac @ jac_t)  # (g, m, m)
    pinv = jac_t @ gram_inv  # J^+, (g, n, m)
    proj = np.eye(n) - pinv @ jac  # P_J, (g, n, n)
    grads = np.zeros((g, n))
    hess_v = np.zeros((g, n))
    values = np.zeros(g)
    for i, cost in enumerate(costs):
        if cost is not None:
            values[i] = cost.value(q[i])
            grads[i] = cost.gradient(q[i])
            if null_space_gains[i] != 0.0:
                hess_v[i] = cost.hessian_times(q[i], qdot[i])
    # right-hand sides through (J J^T)^-1: [u, J g, u_dot]
    m = jac.shape[1]
    rhs = np.empty((g, m, 3))  # [u, J g, u_dot] through (J J^T)^-1
    rhs[:, :, 0] = u
    rhs[:, :, 1] = (jac @ grads[:, :, None])[:, :, 0]
    rhs[:, :, 2] = u_dot
    lam = gram_inv @ rhs  # (g, m, 3)
    jt_lam = jac_t @ lam  # [J^+ u = v0, J^+ J g, J^+ u_dot], (g, n, 3)
    x = np.empty((g, n, 3))  # Jdot applied to [v0, J^+ J g, g]
    x[:, :, :2] = jt_lam[:, :, :2]
    x[:, :, 2] = grads
    pinv_jd_x = pinv @ (jac_dot @ x)  # (g, n, 3)
    y = np.empty((g, n, 4))  # P applied to [Jdot^T lam_u, Jdot^T lam_z, g, Hess qdot]
    y[:, :, :2] = jac_dot.transpose(0, 2, 1) @ lam[:, :, :2]
    y[:, :, 2] = grads
    y[:, :, 3] = hess_v
    proj_terms = proj @ y
    v0 = jt_lam[:, :, 0]
    # d(J^+)/dt x = -J^+ Jdot J^+ x + P Jdot^T (J J^T)^-1 x, for x = u and x = J g
    vdot0 = -pinv_jd_x[:, :, 0] + proj_terms[:, :, 0] + jt_lam[:, :, 2]
    pinv_rate_z = -pinv_jd_x[:, :, 1] + proj_terms[:, :, 1]
    grad_p = proj_terms[:, :, 2]  # P g
    # d/dt (P g) = -(d(J^+)/dt (J g) + J^+ Jdot g) + P Hess qdot
    grad_p_rate = -(pinv_rate_z + pinv_jd_x[:, :, 2]) + proj_terms[:, :, 3]
    kh = null_space_gains[:, None]
    return RobotReference(v0 - kh * grad_p, vdot0 - kh * grad_p_rate, values, grad_p, jac)
