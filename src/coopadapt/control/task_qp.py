"""A baseline: task-space inverse dynamics as a quadratic program, with torque limits.

The controller of the whole-body and multi-arm literature (TSID and its kin): each
sample it chooses the joint accelerations ``qdd`` (n), the load's acceleration ``xdd`` (m)
and the grasp wrenches ``F`` (m k) that best realise its tasks while obeying the nominal
closed chain (:mod:`coopadapt.control.nominal`) and the actuators' limits:

    minimise   1/2 w_t |xdd - xdd*|^2 + 1/2 w_f |Pi (F - F_I,cmd)|^2
               + 1/2 w_p |P_J (qdd - qdd_post)|^2
    such that  M^ xdd - G F = -n^_o                          (the load, Eq. 7)
               J qdd - G^T xdd = c                           (rigid grasps)
               -tau_max <= D^ qdd + n^ + J^T F <= tau_max    (the torques, Eq. 1)

with the task acceleration ``xdd* = a_ff - K_d dv - K_p e`` (task-space PD about the
desired motion), the internal-force command ``F_I,cmd = F_Id + K_f (F_Id - F_I)`` and
``Pi = I - G^+ G`` (the squeeze directions), the self-motion target ``qdd_post`` in each
arm's null space ``P_J`` (the paper's redundancy costs, descended at ``k_H``, settled at
``k_v``). The torque is the solution's ``D^ qdd + n^ + J^T F``, clipped to the limits by at
most the solver's tolerance.

Why these choices. The grasps and the load are physics, so they are equalities; the
internal force and the posture are costs, so that active torque limits lower the squeeze or
bend the posture before they make the problem infeasible. The posture cost acts only in
the null spaces, so it never trades against the task: when no limit is active the three
costs are independent and the optimum is exactly ``xdd = xdd*``, the squeeze ``F_I,cmd`` and
the posture target; the torques are then those of :class:`ObjectImpedanceController` with
``M_d^-1 K_d = K_p``, ``M_d^-1 D_d = K_d`` (a test checks it). When the limits cannot hold
the load at any acceleration the QP is infeasible and the run stops, saying so.

The solver is ProxQP (proxsuite, from the Pinocchio team, on PyPI as ``proxsuite``): a dense
proximal augmented-Lagrangian solver made for small robotics QPs, which accepts the
positive semi-definite Hessian above (the costs are zero on the directions the equalities
fix) without a regularisation that would bias the solution. Each sample is solved from
ProxQP's equality-constrained initial guess (no warm start), so a sample's torque depends
only on that sample.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import proxsuite

from coopadapt.control.adaptive import ControllerState, ControlOutput
from coopadapt.control.nominal import ChainTerms, attach_chain, row_gains
from coopadapt.control.redundancy import Cost
from coopadapt.control.weighting import Weighting
from coopadapt.errors import ParameterError, QPError, ShapeError
from coopadapt.model.system import CooperativeSystem
from coopadapt.plant.sensors import Measurement
from coopadapt.trajectory import Trajectory

__all__ = ["QPSettings", "QPSolution", "TaskSpaceQPController"]

_SOLVED = proxsuite.proxqp.PROXQP_SOLVED
_BIG = 1e20  # a bound this large is no bound (ProxQP's convention for a free row)


@dataclass(frozen=True)
class QPSettings:
    """Gains, cost weights and the solver's tolerance; scalars apply to every row.

    Attributes
    ----------
    kp : float or array (m,)
        K_p (1/s^2): task stiffness per unit of load inertia.
    kd : float or array (m,)
        K_d (1/s): task damping per unit of load inertia.
    task_weight : float
        w_t ((s^2/m)^2; per rad on rotation rows).
    internal_force_weight : float
        w_f (1/N^2).
    posture_weight : float
        w_p ((s^2/rad)^2).
    self_motion_gain : float
        k_v (1/s): the rate at which each arm's self-motion settles at ``-k_H P_J grad H``.
    tolerance : float
        ProxQP's absolute tolerance on the residuals (its ``eps_abs``; m/s^2, N, N m).
    max_iterations : int
        ProxQP's iteration limit per sample.
    """

    kp: float | np.ndarray = 400.0
    kd: float | np.ndarray = 40.0
    task_weight: float = 1.0
    internal_force_weight: float = 1e-2
    posture_weight: float = 1e-2
    self_motion_gain: float = 10.0
    tolerance: float = 1e-9
    max_iterations: int = 1000


class QPSolution(NamedTuple):
    """One sample's QP: the solution, the torque it implies, and how the solver ended."""

    joint_acceleration: np.ndarray  # qdd, (n,)
    load_acceleration: np.ndarray  # xdd, (m,)
    wrenches: np.ndarray  # F, (m k,), world axes
    tau: np.ndarray  # D^ qdd + n^ + J^T F, before the clip, (n,)
    task_acceleration: np.ndarray  # xdd*, (m,)
    iterations: int
    terms: ChainTerms


@dataclass(frozen=True, eq=False)
class TaskSpaceQPController:
    """Task-space inverse-dynamics QP control (see the module docstring).

    Parameters
    ----------
    system : CooperativeSystem
    trajectory : Trajectory
    settings : QPSettings
    torque_limits : array (n,) or None
        tau_max per joint (N m, N); infinite or None for no limit.
    costs, internal_force, k_f, null_space_gain
        As for :class:`~coopadapt.control.impedance.ObjectImpedanceController`.
    """

    system: CooperativeSystem
    trajectory: Trajectory
    settings: QPSettings = field(default_factory=QPSettings)
    torque_limits: np.ndarray | None = None
    costs: tuple[Cost | None, ...] | None = None
    internal_force: np.ndarray | None = None
    k_f: float | np.ndarray = 0.0
    null_space_gain: float | Sequence[float] = 1.0
    weighting: Weighting = field(default_factory=lambda: Weighting("constant"))
    variant: str = "task_space_qp"
    has_lyapunov: bool = False

    VARIANTS = ("task_space_qp",)

    def __post_init__(self):
        system, s = self.system, self.settings
        n, m, k = system.nv, system.task.dim, system.n_robots
        attach_chain(self, s.self_motion_gain)
        object.__setattr__(self, "_kp", row_gains("qp kp", s.kp, m))
        object.__setattr__(self, "_kd", row_gains("qp kd", s.kd, m))
        for name in ("task_weight", "internal_force_weight", "posture_weight", "tolerance"):
            row_gains(f"qp {name}", getattr(s, name), 1)
        if int(s.max_iterations) < 1:
            raise ParameterError("qp max_iterations", s.max_iterations, "a positive integer")
        limits = np.full(n, np.inf) if self.torque_limits is None else self.torque_limits
        limits = np.asarray(limits, dtype=float)
        if limits.shape != (n,):
            raise ShapeError("torque limits", (n,), limits.shape)
        if np.any(np.isnan(limits)) or np.any(limits <= 0.0):
            raise ParameterError("torque limits", limits.tolist(), "positive (inf: no limit)")
        object.__setattr__(self, "torque_limits", limits)
        object.__setattr__(self, "_bound", np.minimum(limits, _BIG))
        object.__setattr__(self, "_sizes", (n, m, m * k))

    def describe(self) -> dict:
        """The run conditions: the shared baseline part and ``qp`` (gains, weights, limits)."""
        s = self.settings
        return {
            **self.chain.describe(),
            "qp": {
                "kp": self._kp.tolist(),
                "kd": self._kd.tolist(),
                "task_weight": float(s.task_weight),
                "internal_force_weight": float(s.internal_force_weight),
                "posture_weight": float(s.posture_weight),
                "tolerance": float(s.tolerance),
                "max_iterations": int(s.max_iterations),
                "torque_limits": [None if np.isinf(v) else float(v) for v in self.torque_limits],
            },
        }

    def task_acceleration(self, terms: ChainTerms) -> np.ndarray:
        """``xdd* = a_ff - K_d dv - K_p e``, the task's desired load acceleration (m,)."""
        return terms.feedforward - self._kd * terms.twist_error - self._kp * terms.error

    def problem(self, terms: ChainTerms) -> dict[str, np.ndarray]:
        """The QP of one sample as ProxQP's arrays ``H, g, A, b, C, l, u``.

        Variables ``[qdd (n), xdd (m), F (m k)]``; see the module docstring.
        """
        n, m, mk = self._sizes
        s = self.settings
        size = n + m + mk
        at_q, at_x, at_f = slice(0, n), slice(n, n + m), slice(n + m, size)
        squeeze = np.eye(mk) - terms.grasp_pinv @ terms.grasp  # Pi, symmetric, idempotent
        hessian = np.zeros((size, size))
        hessian[at_q, at_q] = s.posture_weight * terms.projector
        hessian[at_x, at_x] = s.task_weight * np.eye(m)
        hessian[at_f, at_f] = s.internal_force_weight * squeeze
        gradient = np.concatenate(
            [
                -s.posture_weight * (terms.projector @ terms.posture_acceleration),
                -s.task_weight * self.task_acceleration(terms),
                -s.internal_force_weight * terms.internal_force_command,  # in Pi's image
            ]
        )
        equality = np.zeros((m + mk, size))
        equality[:m, at_x] = terms.load_mass
        equality[:m, at_f] = -terms.grasp
        equality[m:, at_q] = terms.jacobian
        equality[m:, at_x] = -terms.grasp.T
        target = np.concatenate([-terms.load_bias, terms.grasp_drift])
        torque_rows = np.zeros((n, size))
        torque_rows[:, at_q] = terms.mass
        torque_rows[:, at_f] = terms.jacobian.T
        return {
            "H": hessian,
            "g": gradient,
            "A": equality,
            "b": target,
            "C": torque_rows,
            "l": -self._bound - terms.bias,
            "u": self._bound - terms.bias,
        }

    def solve(self, meas: Measurement, state: ControllerState) -> QPSolution:
        """The QP of one sample, solved (the torque before the clip).

        Raises
        ------
        QPError
            If ProxQP finds the problem infeasible or stops before its tolerance.
        SingularJacobianError
            If a robot's grasp Jacobian is singular (assumption A4).
        """
        terms = self.chain.terms(meas, state)
        arrays = self.problem(terms)
        n, m, mk = self._sizes
        qp = proxsuite.proxqp.dense.QP(n + m + mk, m + mk, n)
        qp.settings.eps_abs = self.settings.tolerance
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = int(self.settings.max_iterations)
        qp.settings.verbose = False
        qp.init(**arrays, compute_preconditioner=False)
        qp.solve()
        info = qp.results.info
        if info.status != _SOLVED:
            raise QPError(meas.t, str(info.status).rsplit(".", 1)[-1], int(info.iter))
        x = qp.results.x
        qdd, xdd, wrenches = x[:n].copy(), x[n : n + m].copy(), x[n + m :].copy()
        tau = self.chain.torques(terms, qdd, wrenches)
        return QPSolution(qdd, xdd, wrenches, tau, self.task_acceleration(terms), info.iter, terms)

    def compute(self, meas: Measurement, state: ControllerState) -> ControlOutput:
        """The torque of one sample: the QP's, within the limits."""
        solution = self.solve(meas, state)
        tau = np.clip(solution.tau, -self.torque_limits, self.torque_limits)
        return self.chain.output(solution.terms, tau, state)

    def project(self, state: ControllerState) -> ControllerState:
        """The identity: the nominal parameters never change."""
        return state
