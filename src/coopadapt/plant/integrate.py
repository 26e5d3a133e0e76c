"""Fixed-step time integration of the closed chain, and projection back onto the grasps.

The state is (q, qdot) of all robots; the load pose and twist follow from robot 0 (see
:class:`coopadapt.model.system.CooperativeSystem`). Classical Runge-Kutta of order 4 integrates
it with the torque held; after each step the other robots are projected back onto their
grasps (a few Gauss-Newton steps on position, then a minimum-norm velocity correction), so the
grasp residual stays at round-off instead of drifting.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from coopadapt.model.grasp import grasp_transform
from coopadapt.model.system import CooperativeSystem, pose_error_world

__all__ = ["rk4_step", "project_onto_grasps"]

Acceleration = Callable[[np.ndarray, np.ndarray], np.ndarray]


def rk4_step(accel: Acceleration, q: np.ndarray, qdot: np.ndarray, h: float):
    """One classical RK4 step of ``qdd = accel(q, qdot)`` over ``h`` seconds."""
    k1v = accel(q, qdot)
    k1q = qdot
    k2q = qdot + 0.5 * h * k1v
    k2v = accel(q + 0.5 * h * k1q, k2q)
    k3q = qdot + 0.5 * h * k2v
    k3v = accel(q + 0.5 * h * k2q, k3q)
    k4q = qdot + h * k3v
    k4v = accel(q + h * k3q, k4q)
    q_next = q + (h / 6.0) * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
    qdot_next = qdot + (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return q_next, qdot_next


def project_onto_grasps(
    system: CooperativeSystem,
    datas,
    q: np.ndarray,
    qdot: np.ndarray,
    *,
    tolerance: float = 1e-13,
    max_iterations: int = 5,
):
    """Move robots 1..k-1 onto the grasps of the load pose that robot 0 defines.

    Position: Gauss-Newton steps ``dq = J^+ e`` until the task-row pose error is below
    ``tolerance``. Velocity: ``qdot_i += J_i^+ (T_i^T xdot - J_ei qdot_i)`` with xdot from
    robot 0. Both are minimum-norm corrections. Returns new arrays.
    """
    q = q.copy()
    qdot = qdot.copy()
    task = system.task
    load_pose = system.load_pose(datas, q)
    targets = system.grasp_targets(load_pose)
    for robot, data, s, target in zip(
        system.robots[1:], datas[1:], system.slices[1:], targets[1:], strict=True
    ):
        for _ in range(max_iterations):
            err = task.select(pose_error_world(target, robot.grasp_pose(data, q[s])))
            if np.abs(err).max() <= tolerance:
                break
            q[s] += _min_norm_step(robot.grasp_jacobian(data, q[s]), err)
    rotation = load_pose.rotation
    twist = system.load_twist(datas, q, qdot, rotation)
    offsets = system.grasp_offsets(rotation)
    for robot, data, s, r in zip(
        system.robots[1:], datas[1:], system.slices[1:], offsets[1:], strict=True
    ):
        jac = robot.grasp_jacobian(data, q[s])
        mismatch = grasp_transform(r, task).T @ twist - jac @ qdot[s]
        if np.abs(mismatch).max() > tolerance:
            qdot[s] += _min_norm_step(jac, mismatch)
    return q, qdot


def _min_norm_step(jac: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """``J^T (J J^T)^-1 r``: the smallest joint change that removes the residual."""
    return jac.T @ np.linalg.solve(jac @ jac.T, residual)
