"""Self-motion tools (section 6): the self-motion manifold and the zero dynamics on it.

For a fixed grasp pose ``x_d`` the self-motion manifold is ``{q : K(q) = x_d}`` (Eq. 101), a
manifold of dimension r = n - m whose tangent space is spanned by the null-space basis
``N_J`` (Lemma 4). Its points are reached by integrating the fields ``N_J``; the equivalent
zero dynamics (Eqs. 102, 104) ``qdot = -k_H P_J grad H`` descends H on it to the
constrained minimiser q* of Eq. (27). Both integrators project back onto the manifold after
each step (Gauss-Newton on the grasp pose), so they stay on it to round-off.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coopadapt.control.redundancy import Cost
from coopadapt.model.robot import Robot
from coopadapt.model.system import pose_error_world

__all__ = ["null_space_basis", "trace_self_motion", "zero_dynamics"]


def null_space_basis(jacobian: np.ndarray) -> np.ndarray:
    """Orthonormal basis N_J of ker(J), (n, n - m), from the SVD (Eqs. 22-24)."""
    m = jacobian.shape[0]
    _, _, vt = np.linalg.svd(jacobian)
    return vt[m:].T


def _project(robot: Robot, data, target: pin.SE3, q: np.ndarray, iterations: int = 6):
    for _ in range(iterations):
        err = robot.task.select(pose_error_world(target, robot.grasp_pose(data, q)))
        if np.abs(err).max() < 1e-14:
            break
        q = q + np.linalg.lstsq(robot.grasp_jacobian(data, q), err, rcond=None)[0]
    return q


def trace_self_motion(
    robot: Robot, q0: np.ndarray, *, direction: int = 0, step: float = 0.01, n_steps: int = 100
) -> np.ndarray:
    """Points of the self-motion manifold through q0 along one null-space field, (n_steps+1, n).

    Follows ``qdot = N_J[:, direction]`` with the sign kept continuous (RK2 and projection);
    ``step`` is the arc length per point (rad or m).
    """
    data = robot.create_data()
    target = robot.grasp_pose(data, q0)
    q = np.asarray(q0, dtype=float).copy()
    previous = null_space_basis(robot.grasp_jacobian(data, q))[:, direction]
    points = [q.copy()]

    def field(qq, ref):
        vec = null_space_basis(robot.grasp_jacobian(data, qq))[:, direction]
        return vec if vec @ ref >= 0.0 else -vec

    for _ in range(n_steps):
        k1 = field(q, previous)
        k2 = field(q + 0.5 * step * k1, k1)
        q = _project(robot, data, target, q + step * k2)
        previous = k2
        points.append(q.copy())
    return np.array(points)


def zero_dynamics(
    robot: Robot,
    q0: np.ndarray,
    cost: Cost,
    null_space_gain: float,
    duration: float,
    dt: float = 1e-2,
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate Eq. (104), ``qdot = -k_H P_J grad H``, on the manifold through q0.

    Returns the times (s) and the joint positions, (N,) and (N, n). Its end point is where
    the controlled robot's posture settles for a fixed load pose (Prop. 5).
    """
    data = robot.create_data()
    target = robot.grasp_pose(data, q0)

    def rate(q):
        jac = robot.grasp_jacobian(data, q)
        proj = np.eye(robot.nv) - np.linalg.pinv(jac) @ jac
        return -null_space_gain * proj @ cost.gradient(q)

    n = int(round(duration / dt))
    q = np.asarray(q0, dtype=float).copy()
    out = [q.copy()]
    for _ in range(n):
        k1 = rate(q)
        k2 = rate(q + 0.5 * dt * k1)
        k3 = rate(q + 0.5 * dt * k2)
        k4 = rate(q + dt * k3)
        q = _project(robot, data, target, q + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))
        out.append(q.copy())
    return np.arange(n + 1) * dt, np.array(out)
