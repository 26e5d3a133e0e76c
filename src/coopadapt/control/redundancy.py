"""Redundancy costs H(q) on each robot's joints, with gradients and Hessian-vector products.

The reference velocity descends H on the self-motion manifold, ``v_r = J^+ v_o - k_H P_J
grad H`` (Eq. 33 with the paper's mu = -k_H < 0, Eq. 106), and its time derivative needs
``d/dt grad H = Hess H qdot``. Costs:

* :class:`QuadraticCost`: Eq. (103), ``H = 1/2 (q - q_c)^T M_h (q - q_c)``;
* :class:`JointLimitCost`: ``H = sum_i range_i^2 / (8 (u_i - q_i)(q_i - l_i))``, which is
  1/2 per joint at mid-range and grows without bound at a limit (unbounded joints: 0);
* :class:`ManipulabilityCost`: ``H = -1/2 log det(J_e J_e^T)``, which grows without bound
  at a singularity; analytic gradient and Hessian-vector product from the derivatives of
  the Jacobian columns (Lie brackets of the joint twists).

Sums of costs are costs (:class:`CostSum`); each term keeps its own weight.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from coopadapt.errors import ParameterError, ShapeError
from coopadapt.kernels.control import quadratic_cost_into
from coopadapt.model.robot import Robot, bounded_joints

__all__ = ["Cost", "QuadraticCost", "JointLimitCost", "ManipulabilityCost", "CostSum"]


class Cost:
    """A redundancy cost on one robot's joints: value, gradient, Hessian times a vector."""

    def value(self, q: np.ndarray) -> float:
        """H(q)."""
        raise NotImplementedError

    def gradient(self, q: np.ndarray) -> np.ndarray:
        """Grad H(q), (n,)."""
        raise NotImplementedError

    def hessian_times(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Hess H(q) v: the rate of the gradient along qdot = v, (n,)."""
        raise NotImplementedError

    def evaluate_into(
        self, q: np.ndarray, v: np.ndarray | None, gradient: np.ndarray, hessian_v: np.ndarray
    ) -> float:
        """H(q), writing grad H(q) into ``gradient`` and Hess H(q) v into ``hessian_v``.

        What the controller needs each sample, in one call; ``hessian_v`` is zeroed when v is
        None. Costs may override it to share work.
        """
        gradient[:] = self.gradient(q)
        hessian_v[:] = 0.0 if v is None else self.hessian_times(q, v)
        return self.value(q)


@dataclass(frozen=True)
class QuadraticCost(Cost):
    """Eq. (103): ``1/2 weight (q - q_c)^T M_h (q - q_c)``, M_h symmetric positive definite."""

    q_c: np.ndarray
    m_h: np.ndarray | None = None
    weight: float = 1.0

    def __post_init__(self):
        q_c = np.asarray(self.q_c, dtype=float)
        m_h = np.eye(q_c.size) if self.m_h is None else np.asarray(self.m_h, dtype=float)
        if m_h.shape != (q_c.size, q_c.size):
            raise ShapeError("quadratic cost M_h", (q_c.size, q_c.size), m_h.shape)
        if not np.allclose(m_h, m_h.T) or np.linalg.eigvalsh(m_h).min() <= 0.0:
            raise ParameterError("quadratic cost M_h", m_h.tolist(), "symmetric positive definite")
        object.__setattr__(self, "q_c", q_c)
        object.__setattr__(self, "m_h", self.weight * m_h)

    def value(self, q):
        """H(q)."""
        d = q - self.q_c
        return 0.5 * float(d @ self.m_h @ d)

    def gradient(self, q):
        """M_h (q - q_c)."""
        return self.m_h @ (q - self.q_c)

    def hessian_times(self, q, v):
        """M_h v."""
        return self.m_h @ v

    def evaluate_into(self, q, v, gradient, hessian_v):
        """H, grad H and Hess H v in one compiled call (see :meth:`Cost.evaluate_into`)."""
        return quadratic_cost_into(self.m_h, self.q_c, q, v, gradient, hessian_v)

    def hessian(self, q):
        """M_h."""
        return self.m_h


@dataclass(frozen=True)
class JointLimitCost(Cost):
    """``weight * sum range^2 / (8 (u - q)(q - l))``: 1/2 per joint at mid-range.

    Joints without position limits (unbounded revolute joints, built from a URDF's
    continuous joints; see :func:`coopadapt.model.robot.bounded_joints`) add nothing.
    """

    lower: np.ndarray
    upper: np.ndarray
    weight: float = 1.0

    def __post_init__(self):
        lo, hi = np.asarray(self.lower, float), np.asarray(self.upper, float)
        if lo.shape != hi.shape:
            raise ShapeError("joint upper limits", lo.shape, hi.shape)
        bounded = bounded_joints(lo, hi)
        if np.any(hi[bounded] <= lo[bounded]):
            raise ParameterError("joint limits", (lo.tolist(), hi.tolist()), "lower < upper")
        span = np.zeros(lo.shape)
        span[bounded] = hi[bounded] - lo[bounded]
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        object.__setattr__(self, "_bounded", bounded)
        object.__setattr__(self, "_scale", self.weight * span**2 / 8.0)  # 0 where unbounded

    def _parts(self, q):
        bounded = self._bounded
        a = np.ones(q.shape)
        b = np.ones(q.shape)
        a[bounded] = self.upper[bounded] - q[bounded]
        b[bounded] = q[bounded] - self.lower[bounded]
        if np.any(a <= 0.0) or np.any(b <= 0.0):
            raise ParameterError(
                "joint positions for the joint-limit cost", q.tolist(), "strictly inside the limits"
            )
        return a, b, self._scale

    def value(self, q):
        """H(q)."""
        a, b, c = self._parts(q)
        return float(np.sum(c / (a * b)))

    def gradient(self, q):
        """dH/dq = c (b - a) / (a b)^2 with a = u - q, b = q - l."""
        a, b, c = self._parts(q)
        return c * (b - a) / (a * b) ** 2

    def hessian_times(self, q, v):
        """Diagonal Hessian times v."""
        a, b, c = self._parts(q)
        p = a * b
        # d/dq [(b - a) / p^2] with p = a b, p' = a - b: 2 (p + (a - b)^2) / p^3
        return c * 2.0 * (p + (a - b) ** 2) / p**3 * v


@dataclass(frozen=True)
class ManipulabilityCost(Cost):
    """``-weight/2 log det(J_e J_e^T)`` for the robot's grasp Jacobian (task rows).

    The gradient uses ``dH/dq_k = -weight tr(J^+ dJ/dq_k)`` with the derivative of each
    world-frame Jacobian column ``xi_j`` by an earlier joint k: ``ad(xi_k) xi_j``; the
    Hessian-vector product differentiates that once more along qdot (both analytic).
    """

    robot: Robot
    weight: float = 1.0
    _data: pin.Data = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "_data", self.robot.create_data())

    def _jacobians(self, q):
        robot, data = self.robot, self._data
        pin.computeJointJacobians(robot.model, data, q)
        pin.updateFramePlacements(robot.model, data)
        spatial = pin.getFrameJacobian(
            robot.model, data, robot.grasp_frame_id, pin.ReferenceFrame.WORLD
        )  # (6, n) twists at the origin
        point = data.oMf[robot.grasp_frame_id].translation
        return spatial, point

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


@dataclass(frozen=True)
class CostSum(Cost):
    """The sum of several costs."""

    terms: tuple[Cost, ...]

    def value(self, q):
        """Sum of the values."""
        return float(sum(c.value(q) for c in self.terms))

    def gradient(self, q):
        """Sum of the gradients."""
        return sum(c.gradient(q) for c in self.terms)

    def hessian_times(self, q, v):
        """Sum of the Hessian-vector products."""
        return sum(c.hessian_times(q, v) for c in self.terms)
