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
from coopadapt.kernels.manipulability import manipulability_into
from coopadapt.kernels.quadratic_cost import quadratic_cost_into
from coopadapt.model.robot import Robot, bounded_joints

__all__ = [
    "Cost",
    "QuadraticCost",
    "JointLimitCost",
    "ManipulabilityCost",
    "CostSum",
    "stacked_quadratic",
]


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
    Hessian-vector product differentiates that once more along qdot (both analytic, one
    compiled call: :func:`coopadapt.kernels.manipulability.manipulability_into`, after
    one Pinocchio pass for the joint twists).
    """

    robot: Robot
    weight: float = 1.0
    _data: pin.Data = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        model = self.robot.model
        joint_of = [j for j in range(1, model.njoints) for _ in range(model.nvs[j])]
        n = len(joint_of)
        ancestor = np.array(
            [
                [
                    joint_of[k] in model.supports[joint_of[j]] and joint_of[k] != joint_of[j]
                    for j in range(n)
                ]
                for k in range(n)
            ],
            dtype=bool,
        )  # [k, j]: q_k moves joint j's axis
        object.__setattr__(self, "_data", self.robot.create_data())
        object.__setattr__(self, "_ancestor", ancestor)
        object.__setattr__(self, "_rows", np.asarray(self.robot.task.rows, dtype=np.int64))
        object.__setattr__(self, "_no_rate", np.zeros(n))

    def _twists(self, q):
        """The joints' world-frame twists at the origin (6, n) and the grasp point (3,)."""
        robot, data = self.robot, self._data
        pin.computeJointJacobians(robot.model, data, q)
        pin.updateFramePlacements(robot.model, data)
        spatial = pin.getFrameJacobian(
            robot.model, data, robot.grasp_frame_id, pin.ReferenceFrame.WORLD
        )  # (6, n) twists at the origin
        return spatial, data.oMf[robot.grasp_frame_id].translation.copy()

    def evaluate_into(self, q, v, gradient, hessian_v):
        """H, grad H and Hess H v in one compiled call (see :meth:`Cost.evaluate_into`)."""
        spatial, point = self._twists(np.asarray(q, dtype=float))
        rate = self._no_rate if v is None else np.asarray(v, dtype=float)
        return manipulability_into(
            spatial,
            point,
            self._ancestor,
            self._rows,
            rate,
            v is not None,
            float(self.weight),
            gradient,
            hessian_v,
        )

    def value(self, q):
        """H(q) (inf where ``J_e J_e^T`` is singular to within round-off)."""
        n = self.robot.nv
        return float(self.evaluate_into(q, None, np.empty(n), np.empty(n)))

    def gradient(self, q):
        """-weight tr(J^+ dJ/dq_k) for each k."""
        out = np.empty(self.robot.nv)
        self.evaluate_into(q, None, out, np.empty(self.robot.nv))
        return out

    def hessian_times(self, q, v):
        """Hess H v = d/dt grad H along qdot = v, analytic.

        ``-weight [tr(d(J^+)/dt dJ/dq_k) + tr(J^+ d/dt dJ/dq_k)]`` with
        ``d(J^+)/dt = -J^+ Jdot J^+ + P_J Jdot^T (J J^T)^-1``, ``Jdot = sum_k dJ/dq_k v_k``.
        """
        out = np.empty(self.robot.nv)
        self.evaluate_into(q, v, np.empty(self.robot.nv), out)
        return out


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


def stacked_quadratic(
    costs: tuple[Cost | None, ...], slices: tuple[slice, ...], nv: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """``(M_h, q_c)`` of all robots stacked, (n, n) block-diagonal and (n,), or None.

    None unless every cost is a :class:`QuadraticCost` or None (no cost: zero blocks), so
    that :func:`~coopadapt.kernels.quadratic_cost.quadratic_costs_into` evaluates them all in one
    compiled call with the numbers of each cost's :meth:`QuadraticCost.evaluate_into`.
    """
    if not all(cost is None or type(cost) is QuadraticCost for cost in costs):
        return None
    m_h, q_c = np.zeros((nv, nv)), np.zeros(nv)
    for cost, sl in zip(costs, slices, strict=True):
        if cost is not None:
            m_h[sl, sl] = cost.m_h
            q_c[sl] = cost.q_c
    return m_h, q_c
