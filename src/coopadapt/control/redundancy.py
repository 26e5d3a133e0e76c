"""Redundancy costs H(q) on each robot's joints, with gradients and Hessian-vector products.

The reference velocity descends H on the self-motion manifold, ``v_r = J^+ v_o - k_H P_J
grad H`` (Eq. 33 with the paper's mu = -k_H < 0, Eq. 106), and its time derivative needs
``d/dt grad H = Hess H qdot``. Costs:

* :class:`QuadraticCost`: Eq. (103), ``H = 1/2 (q - q_c)^T M_h (q - q_c)``;
* :class:`JointLimitCost`: ``H = sum_i range_i^2 / (8 (u_i - q_i)(q_i - l_i))``, which is
  1/2 per joint at mid-range and grows without bound at a limit;
* :class:`ManipulabilityCost`: ``H = -1/2 log det(J_e J_e^T)``, which grows without bound
  at a singularity; analytic gradient from the derivatives of the Jacobian columns.

Sums of costs are costs (:class:`CostSum`); each term keeps its own weight.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from coopadapt.errors import ParameterError, ShapeError
from coopadapt.model.robot import Robot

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

    def hessian(self, q):
        """M_h."""
        return self.m_h


@dataclass(frozen=True)
class JointLimitCost(Cost):
    """``weight * sum range^2 / (8 (u - q)(q - l))``: 1/2 per joint at mid-range."""

    lower: np.ndarray
    upper: np.ndarray
    weight: float = 1.0

    def __post_init__(self):
        lo, hi = np.asarray(self.lower, float), np.asarray(self.upper, float)
        if lo.shape != hi.shape or np.any(hi <= lo):
            raise ParameterError("joint limits", (lo.tolist(), hi.tolist()), "lower < upper")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    def _parts(self, q):
        a = self.upper - q
        b = q - self.lower
        if np.any(a <= 0.0) or np.any(b <= 0.0):
            raise ParameterError(
                "joint positions for the joint-limit cost", q.tolist(), "strictly inside the limits"
            )
        return a, b, self.weight * (self.upper - self.lower) ** 2 / 8.0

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
    world-frame Jacobian column ``xi_j`` by an earlier joint k: ``ad(xi_k) xi_j``. The
    Hessian-vector product is a central difference of that analytic gradient along v.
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

    def jacobian_derivatives(self, q) -> np.ndarray:
        """dJ_e/dq_k for every k (task rows), shape (n, m, n): [k] is the derivative by q_k."""
        spatial, p = self._jacobians(q)
        n = spatial.shape[1]
        v0, om = spatial[:3], spatial[3:]
        lin = v0 + np.cross(om.T, p).T  # J_e linear rows: v0 + w x p
        model = self.robot.model
        joint_of = []
        for j in range(1, model.njoints):
            joint_of += [j] * model.nvs[j]
        out = np.zeros((n, 6, n))
        for k in range(n):
            for j in range(n):
                jk, jj = joint_of[k], joint_of[j]
                ancestor = jk in model.supports[jj] and jk != jj
                if ancestor:  # d xi_j / dq_k = ad(xi_k) xi_j
                    d_om = np.cross(om[:, k], om[:, j])
                    d_v0 = np.cross(om[:, k], v0[:, j]) + np.cross(v0[:, k], om[:, j])
                else:
                    d_om = np.zeros(3)
                    d_v0 = np.zeros(3)
                # J_e linear column j = v0_j + w_j x p, and dp/dq_k = J_e linear column k
                out[k, :3, j] = d_v0 + np.cross(d_om, p) + np.cross(om[:, j], lin[:, k])
                out[k, 3:, j] = d_om
        rows = list(self.robot.task.rows)
        return out[:, rows, :]

    def gradient(self, q):
        """-weight tr(J^+ dJ/dq_k) for each k."""
        jac = self.robot.grasp_jacobian(self._data, q)
        pinv = np.linalg.pinv(jac)
        d_jac = self.jacobian_derivatives(q)
        return -self.weight * np.einsum("ij,kji->k", pinv, d_jac)

    def hessian_times(self, q, v, step: float = 1e-6):
        """Central difference of the analytic gradient along v."""
        norm = np.linalg.norm(v)
        if norm == 0.0:
            return np.zeros_like(q)
        h = step / norm
        return (self.gradient(q + h * v) - self.gradient(q - h * v)) / (2.0 * h)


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
