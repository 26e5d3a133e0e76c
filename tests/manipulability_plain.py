"""The manipulability cost's plain formula, as it was before its kernel (a test reference).

:class:`PlainManipulability` is the pure-Python implementation that
:func:`coopadapt.kernels.manipulability.manipulability_into` replaced (the issue-17
commit): NumPy loops over the Lie brackets of the joint twists, the gradient through
``np.linalg.pinv`` and the value through ``slogdet`` of Pinocchio's grasp Jacobian, so
the kernel is checked against an implementation that shares none of its arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from coopadapt.model.robot import Robot


@dataclass(frozen=True)
class PlainManipulability:
    """``-weight/2 log det(J_e J_e^T)``: value, gradient and Hessian-vector product."""

    robot: Robot
    weight: float = 1.0
    _data: pin.Data = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "_data", self.robot.create_data())

    def _jacobians(self, q):
        robot = self.robot
        spatial = pin.computeFrameJacobian(
            robot.model, self._data, q, robot.grasp_frame_id, pin.ReferenceFrame.WORLD
        )  # (6, n) twists at the origin
        return spatial, robot.grasp_pose(robot.create_data(), q).translation

    def value(self, q):
        """H(q)."""
        jac = self.robot.grasp_jacobian(self._data, q)
        sign, logdet = np.linalg.slogdet(jac @ jac.T)
        if sign <= 0:
            return np.inf
        return -0.5 * self.weight * logdet

    def _derivatives(self, q, v=None):
        """dJ_e/dq_k for every k (all six rows), (n, 6, n), and their rates along v.

        World-frame (spatial) columns ``xi_j = (v0_j, w_j)``: for k a strict ancestor of
        j, ``d xi_j / dq_k = ad(xi_k) xi_j``, else 0; along qdot = v,
        ``xidot_j = ad(V_j) xi_j`` with V_j the spatial velocity of joint j's parent, and
        ``d/dt ad(xi_k) xi_j = ad(xidot_k) xi_j + ad(xi_k) xidot_j``. The point-velocity
        rows are ``v0_j + w_j x p`` with ``dp/dq_k`` the k-th of them and ``pdot = J v``.
        """
        spatial, p = self._jacobians(q)
        n = spatial.shape[1]
        model = self.robot.model
        joint_of = [j for j in range(1, model.njoints) for _ in range(model.nvs[j])]
        ancestor = np.array(
            [
                [
                    joint_of[k] in model.supports[joint_of[j]] and joint_of[k] != joint_of[j]
                    for j in range(n)
                ]
                for k in range(n)
            ]
        )  # [k, j]: q_k moves joint j's axis

        def ad(a, b):  # the Lie bracket of two spatial twists (v0, w)
            return np.concatenate(
                [np.cross(a[3:], b[:3]) + np.cross(a[:3], b[3:]), np.cross(a[3:], b[3:])]
            )

        xi = spatial.T  # (n, 6)
        lin = spatial[:3] + np.cross(spatial[3:].T, p).T  # (3, n): v0 + w x p
        d_xi = np.zeros((n, n, 6))  # [k, j]
        for k in range(n):
            for j in range(n):
                if ancestor[k, j]:
                    d_xi[k, j] = ad(xi[k], xi[j])
        out = np.zeros((n, 6, n))
        for k in range(n):
            out[k, 3:, :] = d_xi[k, :, 3:].T
            out[k, :3, :] = (
                d_xi[k, :, :3] + np.cross(d_xi[k, :, 3:], p) + np.cross(xi[:, 3:], lin[:, k])
            ).T
        if v is None:
            return out, None
        xi_dot = np.array(
            [
                ad(sum((xi[i] * v[i] for i in range(n) if ancestor[i, j]), np.zeros(6)), xi[j])
                for j in range(n)
            ]
        )  # (n, 6)
        p_dot = lin @ v
        lin_dot = (xi_dot[:, :3] + np.cross(xi_dot[:, 3:], p) + np.cross(xi[:, 3:], p_dot)).T
        rate = np.zeros((n, 6, n))
        for k in range(n):
            for j in range(n):
                if ancestor[k, j]:
                    dd = ad(xi_dot[k], xi[j]) + ad(xi[k], xi_dot[j])
                    rate[k, :3, j] = dd[:3] + np.cross(dd[3:], p) + np.cross(d_xi[k, j, 3:], p_dot)
                    rate[k, 3:, j] = dd[3:]
                rate[k, :3, j] += np.cross(xi_dot[j, 3:], lin[:, k]) + np.cross(
                    xi[j, 3:], lin_dot[:, k]
                )
        return out, rate

    def jacobian_derivatives(self, q) -> np.ndarray:
        """dJ_e/dq_k for every k (task rows), shape (n, m, n): [k] is the derivative by q_k."""
        return self._derivatives(q)[0][:, list(self.robot.task.rows), :]

    def gradient(self, q):
        """-weight tr(J^+ dJ/dq_k) for each k."""
        jac = self.robot.grasp_jacobian(self._data, q)
        pinv = np.linalg.pinv(jac)
        d_jac = self.jacobian_derivatives(q)
        return -self.weight * np.einsum("ij,kji->k", pinv, d_jac)

    def hessian_times(self, q, v):
        """Hess H v = d/dt grad H along qdot = v, analytic.

        ``-weight [tr(d(J^+)/dt dJ/dq_k) + tr(J^+ d/dt dJ/dq_k)]`` with
        ``d(J^+)/dt = -J^+ Jdot J^+ + P_J Jdot^T (J J^T)^-1``, ``Jdot = sum_k dJ/dq_k v_k``.
        """
        rows = list(self.robot.task.rows)
        d_full, rate_full = self._derivatives(q, v)
        d_jac, d_rate = d_full[:, rows, :], rate_full[:, rows, :]
        jac = self.robot.grasp_jacobian(self._data, q)
        gram_inv = np.linalg.inv(jac @ jac.T)
        pinv = jac.T @ gram_inv
        proj = np.eye(jac.shape[1]) - pinv @ jac
        jac_dot = np.einsum("kmj,k->mj", d_jac, v)
        pinv_dot = -pinv @ jac_dot @ pinv + proj @ jac_dot.T @ gram_inv
        return -self.weight * (
            np.einsum("ij,kji->k", pinv_dot, d_jac) + np.einsum("ij,kji->k", pinv, d_rate)
        )
