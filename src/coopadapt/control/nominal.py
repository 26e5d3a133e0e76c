"""The nominal closed chain that the baselines invert: exact kinematics, nominal inertias.

The object-impedance and task-space QP controllers are inverse-dynamics controllers: they
choose an acceleration of the load and invert a model of the closed chain to get the
torques. The model's kinematics are the robots' own; its inertias are *nominal*: the
controller's state (for a baseline, its initial estimates, which never change), never the
plant's truth. At one sample :meth:`NominalChain.terms` gives, in task rows,

    D^ qdd + n^ + J^T F = tau                         arms (Eq. 1), n rows
    M^ xdd + n^_o = G F                               load (Eq. 7), m rows
    J qdd = G^T xdd + c,  c_i = [w x (w x r_i); 0] - Jdot_i qdot_i    rigid grasps, m k rows

(``n^ = C^ qdot + g^``, ``n^_o = N^ xdot + G^_l``; ``J`` block-diagonal, (m k, n); ``G^T``
moves the load's twist to the grasps, Eq. 8) and the signals both baselines share:

* the task error ``e = [p - p_d; log(R R_d^T)]`` and the twist error
  ``dv = xdot - [v_d; R_e w_d]`` (world axes, ``R_e = R R_d^T``), with the rate ``a_ff`` of
  ``[v_d; R_e w_d]``: a load that accelerates at ``a_ff - u`` has ``d/dt dv = -u``;
* the internal wrenches ``F_I = (I - G^+ G) F_e`` (measured), ``F_Id`` (desired, projected)
  and their command ``F_Id + K_f (F_Id - F_I)``, as in the paper's Eq. (44);
* the self-motion target ``qdd_post = -k_v (qdot + k_H grad H)``: in the null space of each
  ``J_i`` the joints accelerate so that their self-motion velocity settles at the paper's
  ``-k_H P_J grad H`` (Eq. 33) at the rate ``k_v`` (1/s), with the paper's redundancy costs.

Given a load acceleration ``xdd``, :meth:`NominalChain.joint_accelerations`,
:meth:`NominalChain.grasp_wrenches` and :meth:`NominalChain.torques` solve the three rows
above; with exact parameters the plant then moves the load at exactly ``xdd``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coopadapt.control.adaptive import ControllerState, ControlOutput
from coopadapt.control.redundancy import Cost
from coopadapt.errors import NonFiniteError, ParameterError, ShapeError
from coopadapt.kernels.control import load_reference6
from coopadapt.kernels.geometry import frame_jacobian_rates
from coopadapt.kernels.nominal import chain_blocks, grasp_terms, load_terms
from coopadapt.model.placements import FramePlacements
from coopadapt.model.system import (
    SINGULAR_BOUND,
    CooperativeSystem,
    StackedModel,
    singular_jacobian_error,
)
from coopadapt.plant.sensors import Measurement
from coopadapt.trajectory import DesiredState, Trajectory

__all__ = ["NominalChain", "ChainTerms", "row_gains", "attach_chain"]


def row_gains(name: str, value, size: int, *, positive: bool = True) -> np.ndarray:
    """A scalar or ``size`` numbers as a diagonal, finite and positive (or non-negative)."""
    arr = np.asarray(value, dtype=float)
    arr = np.full(size, float(arr)) if arr.ndim == 0 else arr
    if arr.shape != (size,):
        raise ShapeError(name, (size,), arr.shape)
    low_ok = arr > 0.0 if positive else arr >= 0.0
    if not (np.all(np.isfinite(arr)) and np.all(low_ok)):
        raise ParameterError(name, arr.tolist(), "positive" if positive else "non-negative")
    return arr


def attach_chain(controller, self_motion_gain: float) -> NominalChain:
    """A baseline's :class:`NominalChain`, from its fields, set as its ``chain``.

    The baseline (a frozen dataclass with ``system``, ``trajectory``, ``costs``,
    ``internal_force``, ``k_f`` and ``null_space_gain``) also gets its costs and desired
    internal wrenches in the chain's checked form.
    """
    chain = NominalChain(
        controller.system,
        controller.trajectory,
        controller.costs,
        controller.internal_force,
        controller.k_f,
        controller.null_space_gain,
        self_motion_gain,
    )
    object.__setattr__(controller, "chain", chain)
    object.__setattr__(controller, "costs", chain.costs)
    object.__setattr__(controller, "internal_force", chain.internal_force)
    return chain


class ChainTerms(NamedTuple):
    """The nominal closed chain at one sample (task rows; world axes; SI units)."""

    desired: DesiredState
    error: np.ndarray  # e, (m,)
    error_rate: np.ndarray  # edot, (m,): the rate of e (orientation: through log's Jacobian)
    twist_error: np.ndarray  # dv = xdot - [v_d; R_e w_d], (m,)
    feedforward: np.ndarray  # a_ff = d/dt [v_d; R_e w_d], (m,)
    jacobian: np.ndarray  # J, block-diagonal, (m k, n)
    jacobian_pinv: np.ndarray  # J^+, block-diagonal, (n, m k)
    projector: np.ndarray  # P_J = I - J^+ J, block-diagonal, (n, n)
    grasp_drift: np.ndarray  # c = [w x (w x r_i); 0] - Jdot_i qdot_i, (m k,)
    mass: np.ndarray  # D^, (n, n)
    bias: np.ndarray  # n^ = C^ qdot + g^, (n,)
    grasp: np.ndarray  # G, (m, m k)
    grasp_pinv: np.ndarray  # G^+, (m k, m)
    load_mass: np.ndarray  # M^, (m, m)
    load_bias: np.ndarray  # n^_o = N^ xdot + G^_l, (m,)
    internal_force: np.ndarray  # F_I, measured, (m k,)
    internal_force_desired: np.ndarray  # F_Id, projected, (m k,)
    internal_force_command: np.ndarray  # F_Id + K_f (F_Id - F_I), (m k,)
    posture_acceleration: np.ndarray  # qdd_post = -k_v (qdot + k_H grad H), (n,)
    cost: np.ndarray  # H_i, (k,)
    null_gradient: np.ndarray  # ||P_J grad H_i||, (k,)


@dataclass(frozen=True, eq=False)
class NominalChain:
    """The closed chain a baseline inverts, for one system (see the module docstring).

    Parameters
    ----------
    system : CooperativeSystem
    trajectory : Trajectory
    costs : sequence of Cost or None, one per robot
        The paper's redundancy costs H_i (None: the self-motion is only damped).
    internal_force : array (m k,) or None
        Desired internal wrenches per grasp, load-frame axes (N, N m), as for the paper's law.
    k_f : float or array (m k,)
        Internal-force feedback gain K_f (dimensionless; the sampled loop needs K_f < 1).
    null_space_gain : float or sequence (k,)
        k_H (1/s), per robot or one for all.
    self_motion_gain : float
        k_v (1/s): the rate at which the self-motion velocity settles.
    """

    system: CooperativeSystem
    trajectory: Trajectory
    costs: tuple[Cost | None, ...] | None = None
    internal_force: np.ndarray | None = None
    k_f: float | np.ndarray = 0.0
    null_space_gain: float | Sequence[float] = 1.0
    self_motion_gain: float = 10.0

    def __post_init__(self):
        system = self.system
        k, m, n = system.n_robots, system.task.dim, system.nv
        costs = (None,) * k if self.costs is None else tuple(self.costs)
        if len(costs) != k:
            raise ShapeError("redundancy costs", (k,), (len(costs),))
        object.__setattr__(self, "costs", costs)
        f_id = np.zeros(m * k) if self.internal_force is None else self.internal_force
        f_id = np.asarray(f_id, dtype=float)
        if f_id.shape != (m * k,):
            raise ShapeError("desired internal force", (m * k,), f_id.shape)
        object.__setattr__(self, "internal_force", f_id)
        f6 = np.stack([system.task.embed(f_id[i * m : (i + 1) * m]) for i in range(k)])
        object.__setattr__(self, "_internal_force6", f6)  # (k, 6), load axes
        object.__setattr__(self, "_k_f", row_gains("gain k_f", self.k_f, m * k, positive=False))
        object.__setattr__(
            self, "_k_h", row_gains("null_space_gain", self.null_space_gain, k, positive=False)
        )
        row_gains("self_motion_gain", self.self_motion_gain, 1)
        object.__setattr__(self, "_rows", np.array(system.task.rows, dtype=np.int64))
        object.__setattr__(self, "_starts", np.array([0] + [s.stop for s in system.slices]))
        cuts = np.cumsum([0] + [r.n_parameters for r in system.robots])
        object.__setattr__(self, "_parameter_slices", tuple(zip(cuts[:-1], cuts[1:], strict=True)))
        object.__setattr__(self, "_nominal", {})  # the model of the last parameters seen
        object.__setattr__(self, "_jac6", np.empty((6, n)))
        object.__setattr__(self, "_jacdot6", np.empty((6, n)))
        object.__setattr__(self, "_grasps", np.empty((k, 4, 4)))

    def describe(self) -> dict:
        """The run conditions a baseline shares (:func:`coopadapt.analysis.run_conditions`).

        ``baseline`` True (what the verdicts read), no adaptation (zero rates), none of the
        paper's gains (``gamma``, ``k_r``, ``k_o``
        None) and no robust remedy; ``k_f`` and ``k_H`` as diagonals.
        """
        return {
            "baseline": True,
            "gamma": None,
            "k_r": None,
            "k_o": None,
            "k_f": self._k_f.tolist(),
            "adaptation_robot": [0.0] * self._parameter_slices[-1][1],
            "adaptation_load": [0.0] * 10,
            "null_space_gain": self._k_h.tolist(),
            "robust": {"projection": "none", "sigma": 0.0, "dead_zone": 0.0},
            "self_motion_gain": float(self.self_motion_gain),
        }

    # -- the nominal model ---------------------------------------------------------------------
    def _model(self, state: ControllerState) -> dict:
        """The nominal stacked model and load for ``state``'s parameters (built once per set)."""
        cached = self._nominal
        if (
            cached
            and np.array_equal(cached["robot_parameters"], state.robot_parameters)
            and np.array_equal(cached["load_parameters"], state.load_parameters)
        ):
            return cached
        system = self.system
        p_r = np.asarray(state.robot_parameters, dtype=float)
        if p_r.shape != (self._parameter_slices[-1][1],):
            raise ShapeError("robot parameters", (self._parameter_slices[-1][1],), p_r.shape)
        robots = [
            robot.with_parameters(p_r[a:b])
            for robot, (a, b) in zip(system.robots, self._parameter_slices, strict=True)
        ]
        stacked = StackedModel.of(robots)
        data = stacked.model.createData()
        cached.clear()
        cached.update(
            robot_parameters=p_r.copy(),
            load_parameters=np.array(state.load_parameters, dtype=float),
            stacked=stacked,
            data=data,
            placements=FramePlacements(stacked.model, data, stacked.grasp_frame_ids),
        )
        return cached

    # -- one sample ----------------------------------------------------------------------------
    def terms(self, meas: Measurement, state: ControllerState) -> ChainTerms:
        """The nominal closed chain at the measured state (see the module docstring).

        Raises
        ------
        SingularJacobianError
            If a robot's grasp Jacobian has a singular value below
            :data:`~coopadapt.model.system.SINGULAR_THRESHOLD`.
        """
        system, task, rows = self.system, self.system.task, self._rows
        nominal = self._model(state)
        model, data = nominal["stacked"].model, nominal["data"]
        q, qdot = meas.q, meas.qdot
        mass_upper = pin.crba(model, data, q)  # the upper triangle
        mass = np.triu(mass_upper) + np.triu(mass_upper, 1).T
        bias = pin.nonLinearEffects(model, data, q, qdot).copy()
        pin.computeJointJacobiansTimeVariation(model, data, q, qdot)
        grasps = self._grasps
        nominal["placements"].update(grasps)
        jac6, jacdot6 = self._jac6, self._jacdot6
        frame_jacobian_rates(
            data.J, data.dJ, nominal["stacked"].supports, self._starts, grasps, qdot, jac6, jacdot6
        )
        rotation = meas.load_rotation
        twist6 = task.embed(meas.load_twist)
        desired = self.trajectory.sample(meas.t)
        e6, edot6, reference6, reference_rate6 = load_reference6(
            meas.load_position,
            rotation,
            twist6,
            desired.position,
            np.ascontiguousarray(desired.rotation, dtype=float),
            desired.twist,
            desired.acceleration,
            task.has_rotation,
            0.0,  # gamma = 0: the reference is [v_d; R_e w_d] and its rate
        )
        offsets = np.ascontiguousarray((rotation @ system.grasp_points).T)  # r_i, (k, 3)
        jacobian, jacobian_pinv, projector, drift, singular = chain_blocks(
            jac6, jacdot6, qdot, self._starts, rows, offsets, twist6[3:], SINGULAR_BOUND
        )
        if singular >= 0:
            if not (np.isfinite(q).all() and np.isfinite(qdot).all()):
                raise NonFiniteError("the measured q or qdot holds NaN or inf (refused)")
            raise singular_jacobian_error(system, jac6)  # assumption A4
        grasp, grasp_pinv, internal, internal_desired, command, grasp_ok = grasp_terms(
            offsets, rows, system.task_columns, rotation, self._internal_force6,
            meas.wrenches, self._k_f,
        )  # fmt: skip
        if not grasp_ok:  # G G^T is positive definite for any finite grasp offsets
            raise NonFiniteError("the grasp matrix came out singular from the measured pose")
        load_mass, load_bias = load_terms(
            nominal["load_parameters"], rotation, twist6, system.gravity, rows
        )
        k = system.n_robots
        posture = -self.self_motion_gain * qdot
        costs, null_gradient = np.zeros(k), np.zeros(k)
        for i, (sl, cost) in enumerate(zip(system.slices, self.costs, strict=True)):
            if cost is None:
                continue
            gradient = np.empty(sl.stop - sl.start)
            costs[i] = cost.evaluate_into(q[sl], None, gradient, np.empty_like(gradient))
            null_gradient[i] = float(np.linalg.norm(projector[sl, sl] @ gradient))
            posture[sl] -= self.self_motion_gain * self._k_h[i] * gradient
        return ChainTerms(
            desired,
            e6[rows],
            edot6[rows],
            twist6[rows] - reference6[rows],
            reference_rate6[rows],
            jacobian,
            jacobian_pinv,
            projector,
            drift,
            mass,
            bias,
            grasp,
            grasp_pinv,
            load_mass,
            load_bias,
            internal,
            internal_desired,
            command,
            posture,
            costs,
            null_gradient,
        )

    # -- the inverse dynamics ------------------------------------------------------------------
    @staticmethod
    def joint_accelerations(terms: ChainTerms, load_acceleration: np.ndarray) -> np.ndarray:
        """``qdd = J^+ (G^T xdd + c) + P_J qdd_post``: the grasps follow the load, (n,)."""
        grasp_accel = terms.grasp.T @ load_acceleration + terms.grasp_drift
        return terms.jacobian_pinv @ grasp_accel + terms.projector @ terms.posture_acceleration

    @staticmethod
    def grasp_wrenches(terms: ChainTerms, load_acceleration: np.ndarray) -> np.ndarray:
        """``F = G^+ (M^ xdd + n^_o) + F_I,cmd``: the load's wrench and the squeeze, (m k,)."""
        load_wrench = terms.load_mass @ load_acceleration + terms.load_bias
        return terms.grasp_pinv @ load_wrench + terms.internal_force_command

    @staticmethod
    def torques(terms: ChainTerms, joint_acceleration: np.ndarray, wrenches: np.ndarray):
        """``tau = D^ qdd + n^ + J^T F`` (Eq. 1), (n,)."""
        return terms.mass @ joint_acceleration + terms.bias + terms.jacobian.T @ wrenches

    def output(self, terms: ChainTerms, tau: np.ndarray, state: ControllerState) -> ControlOutput:
        """The loop's record of a baseline's sample: no adaptation, no paper references.

        The estimate rates are zero (the nominal parameters never change); the signals of
        the paper's law that a baseline has no notion of (``s_r``, ``s_o``, ``v_r``,
        ``a_r``, ``vdot_r``, ``v_o``, ``vdot_o``) are NaN; ``w = 1``, ``lambda = 0``.
        """
        n, m = self.system.nv, self.system.task.dim
        nan_n, nan_m = np.full(n, np.nan), np.full(m, np.nan)
        return ControlOutput(
            tau,
            np.zeros_like(state.robot_parameters, dtype=float),
            np.zeros_like(state.load_parameters, dtype=float),
            terms.error,
            terms.error_rate,
            nan_n,
            nan_m,
            1.0,
            0.0,
            terms.cost,
            terms.null_gradient,
            terms.internal_force,
            terms.internal_force_desired,
            nan_n,
            nan_n,
            nan_n,
            nan_m,
            nan_m,
            terms.desired,
        )
