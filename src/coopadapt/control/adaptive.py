"""The adaptive controller of Eqs. (43)-(46), with redundancy resolution (Eq. 33).

    tau = Y_r Phat_r - K_r (qdot - v_r) + J_e^T G^+ [Y_o Phat_o - K_o (xdot - v_o)] + J_e^T tau_f
    tau_f = F_Id + K_f (F_Id - F_I),   F_I = (I - G^+ G) F_e,   G F_Id = 0          Eq. (44)
    d/dt Phat_r = -Gamma_r^-1 Y_r^T s_r w^2,   d/dt Phat_o = -Gamma_o^-1 Y_o^T s_o w^2

with ``Y_r = Y_r(q, qdot, v_r, a_r)``, ``Y_o = Y_o(x, xdot, v_o, a_o)``, ``s_r = qdot - v_r``,
``s_o = xdot - v_o`` and w the weighting (``rho = w s``, Eqs. 36-37, 45-46). The sign of (44)
follows from the proof of Theorem 2 (the OCR text is garbled there).

The controller sees only a :class:`~coopadapt.plant.sensors.Measurement`, the robots'
kinematics (their regressors need no inertia) and its own estimates: never the plant's true
parameters. It is a pure function of (measurement, estimates); the loop integrates the
estimates with the rates it returns.

Beyond the paper, ``Gains.k_i`` adds integral action on the internal-force error
(:mod:`coopadapt.control.internal_force`), and the ``composite`` variant
(:mod:`coopadapt.control.composite`) a prediction-error term; their internal states
(integrator, filters) travel in ``ControllerState.internal`` and come back, one period on,
in ``ControlOutput.next_internal``. With both off, the law is the paper's, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from functools import partial
from operator import itemgetter
from typing import ClassVar

import numpy as np
import pinocchio as pin

from coopadapt.control.internal_force import check_integral_gain, integral_step
from coopadapt.control.redundancy import Cost, stacked_quadratic
from coopadapt.control.robust import Robust, box_bounds, project_physical
from coopadapt.control.state import ControllerState, ControlOutput, InternalState
from coopadapt.control.weighting import Weighting
from coopadapt.errors import NonFiniteError, ParameterError, ShapeError
from coopadapt.kernels.control import control_signals, torques_and_rates
from coopadapt.kernels.control_layout import control_constants, control_layout, torque_constants
from coopadapt.kernels.control_step import control_step
from coopadapt.kernels.geometry import frame_jacobians
from coopadapt.kernels.newton_euler import recursion_index, recursion_work
from coopadapt.kernels.paths import PACKED
from coopadapt.kernels.regressor_products import recursive_torques_and_rates
from coopadapt.kernels.rigid_body import terms_layout, terms_work
from coopadapt.model.placements import FramePlacements, JointKinematics
from coopadapt.model.robot import polarised_regressor_terms
from coopadapt.model.system import SINGULAR_BOUND, CooperativeSystem, singular_jacobian_error
from coopadapt.plant.sensors import Measurement
from coopadapt.trajectory import DesiredState, Trajectory, pack_desired

__all__ = [
    "Gains",
    "ControllerState",
    "InternalState",
    "ControlOutput",
    "AdaptiveController",
    "VARIANTS",
]

VARIANTS = ("adaptive", "no_adaptation", "no_null_space", "computed_torque")

# the fields of the kernels' flat array that the controller reads, in compute's order
_OUTPUT_FIELDS = (
    "e", "e_rate", "v_o", "vdot_o", "s_r", "s_o", "a_r", "v_r", "vdot_r", "null_gradient",
    "rate_o", "f_i", "f_id", "cost", "tau", "rate_r",
)  # fmt: skip
#: the desired state's fields within the signals' ``desired`` (:func:`pack_desired`'s order)
_DESIRED_FIELDS = ((0, 3), (3, 12), (12, 18), (18, 24))


def _diag(name: str, value, size: int) -> np.ndarray:
    arr = (
        np.broadcast_to(np.asarray(value, dtype=float), (size,)).copy()
        if np.ndim(value) == 0
        else np.asarray(value, dtype=float)
    )
    if arr.shape != (size,):
        raise ShapeError(name, (size,), arr.shape)
    if not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise ParameterError(name, arr.tolist(), "non-negative")
    return arr


def _regressor_blocks(model: pin.Model, starts: np.ndarray, n_params: int):
    """``(row_starts, parameter_starts)`` of the stacked regressor's diagonal blocks, (k + 1,).

    Joint j's ten parameters are the columns ``10 (j - 1):10 j`` of Pinocchio's regressor,
    and its torque depends only on the bodies it supports: robot i's rows (its joints,
    ``starts[i]:starts[i + 1]``) are zero outside its bodies' columns. Where the robots'
    joints are not in order (each robot's bodies contiguous, in the robots' order), one
    block covers the whole regressor (the plain products).
    """
    bounds = [0]
    for a, b in zip(starts[:-1], starts[1:], strict=True):
        joints = [j for j in range(1, model.njoints) if a <= model.idx_vs[j] < b]
        if not joints or joints != list(range(joints[0], joints[-1] + 1)):
            break
        if 10 * (joints[0] - 1) != bounds[-1]:
            break
        bounds.append(10 * joints[-1])
    if len(bounds) != starts.size or bounds[-1] != n_params:
        return np.array([0, starts[-1]], dtype=np.int64), np.array([0, n_params], dtype=np.int64)
    return starts.copy(), np.array(bounds, dtype=np.int64)


@dataclass(frozen=True)
class Gains:
    """Controller gains; scalars apply to every joint, task row or parameter.

    Attributes
    ----------
    gamma : float
        Task error rate in ``v_o = xdot_d - gamma e`` (1/s).
    k_r : float or array (n,)
        Joint velocity-error gain K_r (N m s/rad).
    k_o : float or array (m,)
        Load velocity-error gain K_o (N s/m, N m s/rad).
    k_f : float or array (m k,)
        Internal-force error gain K_f (dimensionless), 0 for pure feed-forward.
    adaptation_robot : float or array
        Gamma_r^-1, the robot parameter adaptation rate.
    adaptation_load : float or array (10,)
        Gamma_o^-1, the load parameter adaptation rate.
    null_space_gain : float or sequence
        k_H (1/s), per robot or one for all: ``v_r = J^+ v_o - k_H P_J grad H``.
    k_i : float or array (m k,)
        Integral gain K_i on the internal-force error (1/s), 0 for none (the paper);
        see :mod:`coopadapt.control.internal_force`.
    """

    gamma: float = 2.0
    k_r: float | np.ndarray = 10.0
    k_o: float | np.ndarray = 50.0
    k_f: float | np.ndarray = 0.0
    adaptation_robot: float | np.ndarray = 0.05
    adaptation_load: float | np.ndarray = 0.5
    null_space_gain: float | Sequence[float] = 1.0
    k_i: float | np.ndarray = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.gamma) and self.gamma > 0.0):
            raise ParameterError("gain gamma", self.gamma, "positive (1/s)")


@dataclass(frozen=True, eq=False)
class AdaptiveController:
    """The paper's controller and its baselines (``variant``), for one cooperative system.

    Parameters
    ----------
    system : CooperativeSystem
        Robots (kinematics only are used) and grasp placements.
    trajectory : Trajectory
        The desired load path.
    gains : Gains
    weighting : Weighting
    costs : sequence of Cost or None, one per robot
        Redundancy costs H_i; None for no self-motion control of that robot.
    internal_force : array (m k,)
        Desired internal wrenches, per grasp ``[f; eta]`` in load-frame axes (N, N m); the
        controller rotates them to world axes and projects them onto the null space of G.
    variant : str
        ``adaptive`` (the paper), ``no_adaptation`` (the same law, estimates frozen),
        ``no_null_space`` (k_H = 0), ``computed_torque`` (fixed nominal parameters, the
        regressor taken at the measured velocity, no adaptation).
    robust : Robust
        Robust-adaptation remedies (off by default), see :mod:`coopadapt.control.robust`.
    reference_estimates : ControllerState
        Phat_0 for the sigma-modification and the box (usually the initial estimates).
    control_period : float or None
        T (s), needed by the internal-force integral (``gains.k_i``) and the composite
        law's filters; the loop refuses to run the controller at another period.
    """

    system: CooperativeSystem
    trajectory: Trajectory
    gains: Gains = field(default_factory=Gains)
    weighting: Weighting = field(default_factory=Weighting)
    costs: tuple[Cost | None, ...] | None = None
    internal_force: np.ndarray | None = None
    variant: str = "adaptive"
    robust: Robust = field(default_factory=Robust)
    reference_estimates: ControllerState | None = None
    control_period: float | None = None

    LAW_VARIANTS: ClassVar[tuple[str, ...]] = VARIANTS  # the variants this class runs

    VARIANTS = VARIANTS  # the variants this class runs (the family registry reads it)

    #: whether compute may take the kinematics from the compiled recursion instead of
    #: Pinocchio's pass (False where a subclass reads Pinocchio's data after it)
    COMPILED_KINEMATICS: ClassVar[bool] = True

    def __post_init__(self):
        system = self.system
        if self.variant not in self.LAW_VARIANTS:
            raise ParameterError(
                "controller variant", self.variant, f"one of {list(self.LAW_VARIANTS)}"
            )
        k = system.n_robots
        m = system.task.dim
        costs = (None,) * k if self.costs is None else tuple(self.costs)
        if len(costs) != k:
            raise ShapeError("redundancy costs", (k,), (len(costs),))
        object.__setattr__(self, "costs", costs)
        for robot, cost in zip(system.robots, costs, strict=True):
            size = getattr(cost, "q_c", None)
            if size is not None and np.shape(size) != (robot.nv,):
                raise ShapeError(
                    f"redundancy cost q_c of robot {robot.name!r}", (robot.nv,), np.shape(size)
                )
        f_id = (
            np.zeros(m * k)
            if self.internal_force is None
            else np.asarray(self.internal_force, dtype=float)
        )
        if f_id.shape != (m * k,):
            raise ShapeError("desired internal force", (m * k,), f_id.shape)
        object.__setattr__(self, "internal_force", f_id)
        n_params = sum(r.n_parameters for r in system.robots)
        g = self.gains
        kh = g.null_space_gain
        kh = np.full(k, float(kh)) if np.ndim(kh) == 0 else np.asarray(kh, dtype=float)
        if kh.shape != (k,):
            raise ShapeError("null_space_gain", (k,), kh.shape)
        if self.variant == "no_null_space":
            kh = np.zeros(k)
        adapt = self.variant not in ("no_adaptation", "computed_torque")
        object.__setattr__(self, "_k_r", _diag("gain k_r", g.k_r, system.nv))
        object.__setattr__(self, "_k_o", _diag("gain k_o", g.k_o, m))
        object.__setattr__(self, "_k_f", _diag("gain k_f", g.k_f, m * k))
        k_i = _diag("gain k_i", g.k_i, m * k)
        object.__setattr__(self, "_k_i", k_i)
        object.__setattr__(self, "_integral", bool(np.any(k_i > 0.0)))
        object.__setattr__(self, "_zero_integral", np.zeros(m * k))
        if self._integral:
            check_integral_gain(k_i, self._k_f, self.control_period)
        rate_r = _diag("adaptation_robot", g.adaptation_robot, n_params)
        rate_o = _diag("adaptation_load", g.adaptation_load, 10)
        object.__setattr__(self, "_rate_r", rate_r if adapt else np.zeros(n_params))
        object.__setattr__(self, "_rate_o", rate_o if adapt else np.zeros(10))
        object.__setattr__(self, "_k_h", kh)
        object.__setattr__(self, "_gamma", float(g.gamma))  # a float: one compiled type
        object.__setattr__(
            self,
            "_shapes",
            ((system.nv,), (system.nv,), (m,), (m * k,), (n_params,), (10,)),
        )
        for name, rate in (("_gamma_r", self._rate_r), ("_gamma_o", self._rate_o)):
            weight = np.zeros_like(rate)
            weight[rate > 0] = 1.0 / rate[rate > 0]
            object.__setattr__(self, name, weight)
        stacked = system.stacked_model()  # all robots in one Pinocchio model
        object.__setattr__(self, "_stacked", stacked)
        data = stacked.model.createData()
        object.__setattr__(self, "_data", data)
        # views into data that every Pinocchio pass refreshes
        object.__setattr__(self, "_joint_jacobians", data.J)
        object.__setattr__(self, "_joint_jacobian_rates", data.dJ)
        n = system.nv
        # the kernel's scratch in one argument: grad H, Hess H qdot, grasp placements
        work = np.zeros(2 * n + 16 * k)
        object.__setattr__(self, "_work", work)
        object.__setattr__(self, "_gradients", work[:n])
        object.__setattr__(self, "_hessian_qdot", work[n : 2 * n])
        object.__setattr__(self, "_grasps", work[2 * n :].reshape(k, 4, 4))
        placements = FramePlacements(stacked.model, data, stacked.grasp_frame_ids)
        object.__setattr__(self, "_placements", placements)
        # desired internal wrenches in load axes, per grasp, embedded in 6-D: (k, 6)
        f6 = np.stack([system.task.embed(f_id[i * m : (i + 1) * m]) for i in range(k)])
        object.__setattr__(self, "_internal_force6", f6)
        # the kernels' index arrays, constants and scratch (the controller stays a pure
        # function: every output is a fresh array)
        object.__setattr__(self, "_rows", np.array(system.task.rows, dtype=np.int64))
        object.__setattr__(self, "_columns", np.asarray(system.task_columns, dtype=np.int64))
        starts = np.array([0] + [s.stop for s in system.slices], dtype=np.int64)
        object.__setattr__(self, "_starts", starts)
        object.__setattr__(self, "_no_acceleration", np.zeros(n))
        flags = (system.task.has_rotation, self.variant == "computed_torque", self._integral)
        quadratic = stacked_quadratic(costs, system.slices, n)  # all costs in the kernel
        if quadratic is None:  # compute evaluates them
            quadratic, modes = (np.zeros((n, n)), np.zeros(n)), np.zeros(k)
        else:
            modes = [
                0 if c is None else 2 if h != 0.0 else 1 for c, h in zip(costs, kh, strict=True)
            ]
        object.__setattr__(self, "_costs_in_kernel", bool(np.any(modes)))
        constants = control_constants(
            n_params, self._rows, self._columns, starts, stacked.supports, flags,
            self._gamma, SINGULAR_BOUND, system.grasp_points, kh, system.gravity, self._k_o,
            self._rate_o, self._k_f, k_i, f6, modes, *quadratic,
        )  # fmt: skip
        object.__setattr__(self, "_constants", constants)
        row_starts, parameter_starts = _regressor_blocks(stacked.model, starts, n_params)
        object.__setattr__(self, "_regressor_blocks", (row_starts, parameter_starts))
        object.__setattr__(
            self,
            "_torque_constants",
            torque_constants(m, k, self._k_r, self._rate_r, row_starts, parameter_starts),
        )
        # Y_r Phat_r and Y_r^T s_r from one recursion over the joints where the model allows
        # it (kernels/newton_euler.py), else from Pinocchio's polarised regressor
        recursion = recursion_index(stacked.model, n_params)
        recursion_args = refresh = None
        if recursion is not None:
            joints = JointKinematics(stacked.model, data)  # data.oMi after the Jacobians' pass
            refresh = None if joints.in_place else joints.refresh
            gravity = stacked.model.gravity  # fixed with the model, as in control_constants
            recursion_args = (
                recursion,
                np.concatenate([gravity.linear, gravity.angular]),
                data.J,
                joints.placements,
                recursion_work(recursion),
            )
        # the kinematics by the compiled recursion where it covers the joints too: the whole
        # sample is then one compiled call (kernels/control_step.py), in arrays of the
        # controller's own, and Pinocchio's data is not read
        step_args = None
        kinematics = None if recursion is None else terms_layout(stacked.model)
        if kinematics is not None and self.COMPILED_KINEMATICS:
            index, kinematics_constants, _ = kinematics
            frames = [stacked.model.frames[f] for f in stacked.grasp_frame_ids]
            grasp_joints = np.array([f.parentJoint for f in frames], dtype=np.int64)
            grasps_in_joints = np.array(
                [np.concatenate([f.placement.rotation.ravel(), f.placement.translation])
                 for f in frames]
            )  # fmt: skip  # (k, 12)
            arrays = (np.zeros((6, n)), np.zeros((6, n)), np.zeros((stacked.model.njoints, 12)))
            jacobians, jacobian_rates, _ = arrays  # (6, n), (6, n); the placements (njoints, 12)
            object.__setattr__(self, "_joint_jacobians", jacobians)  # what _raise_singular reads
            object.__setattr__(self, "_joint_jacobian_rates", jacobian_rates)
            step_args = (  # the recursion reads the pass's own Jacobians and placements
                (index, kinematics_constants, grasp_joints, grasps_in_joints, terms_work(index)),
                arrays,
                (recursion, recursion_args[1], recursion_args[4]),
            )
        object.__setattr__(self, "_recursion_args", recursion_args)
        object.__setattr__(self, "_refresh_joints", refresh)
        object.__setattr__(self, "_step_args", step_args)
        layout = control_layout(m, n, k, n_params)
        object.__setattr__(self, "_layout", layout)
        # the signals' views in compute's order, the desired state's four last, in one call
        start = layout["desired"].start
        desired = [slice(start + a, start + b) for a, b in _DESIRED_FIELDS]
        fields = [layout[f] for f in _OUTPUT_FIELDS] + desired
        object.__setattr__(self, "_views", itemgetter(*fields))
        object.__setattr__(self, "_status", layout["status"].start)
        object.__setattr__(self, "_path_input", getattr(self.trajectory, "path_input", None))

    def __reduce__(self):
        """Copies and pickles rebuild the controller from its fields (``__post_init__`` again).

        Its scratch holds views into its Pinocchio data (``data.J``, ``data.dJ``, the joints'
        placements) where Pinocchio's pass gives the kinematics, which a copy would turn
        into frozen arrays that no pass fills: the torques would come from the Jacobians of
        the state at the copy. Rebuilt, a copy has data and scratch of its own either way.
        """
        given = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        return (partial(type(self), **given), ())

    @property
    def regressor_passes(self) -> bool:
        """Whether :meth:`compute` forms Pinocchio's polarised regressor (two passes).

        False where the recursion of :mod:`coopadapt.kernels.newton_euler` covers every
        joint of the robots (it then gives the regressor's products without them).
        """
        return self._recursion_args is None

    @property
    def has_lyapunov(self) -> bool:
        """Whether the loop records V (Eq. 53): True but for the computed-torque baseline."""
        return self.variant != "computed_torque"

    @property
    def adaptation_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """(Gamma_r^-1, Gamma_o^-1) as diagonals, zero where nothing adapts."""
        return self._rate_r, self._rate_o

    @property
    def adaptation_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """(Gamma_r, Gamma_o) as diagonals: the inverse rates, zero where nothing adapts."""
        return self._gamma_r, self._gamma_o

    @property
    def task_rows(self) -> np.ndarray:
        """The task rows, as an index array."""
        return self._rows

    @property
    def velocity_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """(K_r, K_o) as diagonals."""
        return self._k_r, self._k_o

    @staticmethod
    def _non_finite(meas: Measurement, state: ControllerState) -> NonFiniteError:
        """The error for a sample whose torques came out non-finite: which input was."""
        inputs = (
            ("measured q", meas.q),
            ("measured qdot", meas.qdot),
            ("measured load position", meas.load_position),
            ("measured load rotation", meas.load_rotation),
            ("measured load twist", meas.load_twist),
            ("measured wrenches F_e", meas.wrenches),
            ("robot parameter estimates", state.robot_parameters),
            ("load parameter estimates", state.load_parameters),
        )
        bad = [name for name, value in inputs if not np.all(np.isfinite(value))]
        if bad:
            verb = "holds" if len(bad) == 1 else "hold"
            return NonFiniteError(f"the {' and '.join(bad)} {verb} NaN or inf (refused)")
        return NonFiniteError("the torques came out non-finite from finite measurements")

    def _robust_rates(self, rate_r, rate_o, s_r, s_o, state):
        robust = self.robust
        if robust.dead_zone > 0.0 and np.sqrt(s_r @ s_r + s_o @ s_o) < robust.dead_zone:
            return np.zeros_like(rate_r), np.zeros_like(rate_o)
        if robust.sigma > 0.0 and self.reference_estimates is not None:
            ref = self.reference_estimates
            rate_r = rate_r - robust.sigma * self._rate_r * (
                state.robot_parameters - ref.robot_parameters
            )
            rate_o = rate_o - robust.sigma * self._rate_o * (
                state.load_parameters - ref.load_parameters
            )
        return rate_r, rate_o

    def _check_sizes(self, meas: Measurement, state: ControllerState) -> None:
        """ShapeError unless the measurement and the estimates fit (the kernels check nothing)."""
        try:  # the fast path: one tuple comparison
            shapes = (
                meas.q.shape,
                meas.qdot.shape,
                meas.load_twist.shape,
                meas.wrenches.shape,
                state.robot_parameters.shape,
                state.load_parameters.shape,
            )
            if shapes == self._shapes:
                return
        except AttributeError:  # not arrays: the slow path says which
            pass
        n, m = self.system.nv, self.system.task.dim
        for name, value, size in (
            ("measured q", meas.q, n),
            ("measured qdot", meas.qdot, n),
            ("measured load twist", meas.load_twist, m),
            ("measured wrenches F_e", meas.wrenches, m * self.system.n_robots),
            ("robot parameter estimates", state.robot_parameters, self._rate_r.size),
            ("load parameter estimates", state.load_parameters, 10),
        ):
            if np.shape(value) != (size,):
                raise ShapeError(name, (size,), np.shape(value))

    def project(self, state: ControllerState) -> ControllerState:
        """The estimates after the projection (identity unless ``robust.projection``)."""
        kind = self.robust.projection
        if kind == "none":
            return state
        if kind == "physical":
            return state._replace(
                robot_parameters=project_physical(state.robot_parameters),
                load_parameters=project_physical(state.load_parameters),
            )
        ref = self.reference_estimates or state
        lo_r, hi_r = box_bounds(ref.robot_parameters, self.robust.box_margin)
        lo_o, hi_o = box_bounds(ref.load_parameters, self.robust.box_margin)
        return state._replace(
            robot_parameters=np.clip(state.robot_parameters, lo_r, hi_r),
            load_parameters=np.clip(state.load_parameters, lo_o, hi_o),
        )

    def compute(self, meas: Measurement, state: ControllerState) -> ControlOutput:
        """The torque and the estimate rates for one sample (pure in its arguments).

        The joints' Jacobians, their rates and placements come from the compiled recursion
        of :func:`coopadapt.kernels.rigid_body.pass_kinematics` where it covers the joints,
        and the whole sample is then one compiled call
        (:func:`coopadapt.kernels.control_step.control_step`); else (and for subclasses
        with ``COMPILED_KINEMATICS`` False) from Pinocchio's pass. The arithmetic of Eqs.
        (29)-(46) runs in the compiled kernels of :mod:`coopadapt.kernels.control`, the
        regressor's products Y_r Phat_r and Y_r^T s_r in one recursion over the joints
        (:mod:`coopadapt.kernels.newton_euler`), or, for a model with joints it does not
        cover, from Pinocchio's polarised regressor.
        The result depends only on the arguments, but the controller computes in its own
        scratch arrays: one controller must not be shared by threads running at once.

        Raises
        ------
        ShapeError
            If the measurement or the estimates do not fit the system.
        SingularJacobianError
            If a robot's grasp Jacobian is singular: its smallest singular value at or below
            ``SINGULAR_THRESHOLD`` (assumption A4).
        NonFiniteError
            If a measurement or an estimate holds NaN or inf (the torques would).
        """
        self._check_sizes(meas, state)
        t = meas.t
        w, lam = self.weighting(t)
        if self._path_input is None:  # a trajectory of the caller's: packed here
            path = np.concatenate(([PACKED], pack_desired(self.trajectory.sample(t))))
        else:
            path = self._path_input(t)  # sampled in the kernel
        q, qdot = meas.q, meas.qdot
        if not self._costs_in_kernel:  # costs other than quadratic ones (or none)
            costs = self._costs_at(q, qdot)
        integral = self._force_integral(state)
        rotation = meas.load_rotation
        if self._step_args is not None:  # the whole sample in one compiled call
            kinematics, kinematics_arrays, recursion = self._step_args
            signals, largest = control_step(
                *kinematics, *self._constants, w, lam, meas.load_position, rotation,
                meas.load_twist, t, path, q, qdot, *kinematics_arrays, self._work,
                state.load_parameters, meas.wrenches, integral, *recursion,
                state.robot_parameters, *self._torque_constants,
            )  # fmt: skip
            status = signals[self._status]
        else:
            signals, largest, status = self._signals_through_pinocchio(
                meas, state, w, lam, path, integral
            )
        if status >= 0:  # a singular robot: neither path made the torques
            self._raise_singular(meas, state)
        (
            e, e_rate, v_o, vdot_o, s_r, s_o, a_r, v_r, vdot_r, null_gradient, rate_o, f_i,
            f_id, kernel_costs, tau, rate_r, position_d, rotation_d, twist_d, acceleration_d,
        ) = self._views(signals)  # fmt: skip
        if self._costs_in_kernel:
            costs = kernel_costs
        if status != -1 or not math.isfinite(largest):  # status -2: G G^T singular
            raise self._non_finite(meas, state)  # or the load's terms non-finite
        if self.robust.active:
            rate_r, rate_o = self._robust_rates(rate_r, rate_o, s_r, s_o, state)
        # as unpack_desired gives it, with tuple.__new__ (_make) instead of the keywords' path
        rotation_d = rotation_d.reshape(3, 3)
        desired = DesiredState._make((position_d, rotation_d, twist_d, acceleration_d))
        next_internal = None
        if self._integral:
            z = integral_step(self._columns, rotation, f_id, f_i, integral, self.control_period)
            next_internal = InternalState(z, None if state.internal is None else
                                          state.internal.prediction)  # fmt: skip
        return ControlOutput._make(  # _make: tuple.__new__, without the keyword handling
            (
                tau, rate_r, rate_o, e, e_rate, s_r, s_o, w, lam, costs, null_gradient, f_i,
                f_id, v_r, a_r, vdot_r, v_o, vdot_o, desired, next_internal,
                None,
            )
        )  # fmt: skip

    def _costs_at(self, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """The costs H_i (k,), their gradients and Hess H qdot into the kernel's scratch."""
        grads, hess_v = self._gradients, self._hessian_qdot
        costs = np.zeros(len(self.system.robots))
        for i, (sl, cost) in enumerate(zip(self.system.slices, self.costs, strict=True)):
            if cost is not None:
                costs[i] = cost.evaluate_into(
                    q[sl], qdot[sl] if self._k_h[i] != 0.0 else None, grads[sl], hess_v[sl]
                )
        return costs

    def _signals_through_pinocchio(self, meas, state, w, lam, path, integral):
        """``(signals, largest, status)`` with Pinocchio's Jacobians' pass and frame placements.

        For models the compiled kinematics do not cover, or subclasses that read more of
        Pinocchio's data; the regressor's products by the recursion where it covers the
        joints, else from Pinocchio's polarised regressor. As
        :func:`~coopadapt.kernels.control_step.control_step`: where the status is a singular
        robot (>= 0) the torques are not made and ``largest`` is NaN.
        """
        q, qdot = meas.q, meas.qdot
        model, data = self._stacked.model, self._data
        pin.computeJointJacobiansTimeVariation(model, data, q, qdot)
        if self._refresh_joints is not None:  # the joints' placements are copies
            self._refresh_joints()
        self._placements.update(self._grasps)
        signals = control_signals(
            *self._constants, w, lam, meas.load_position, meas.load_rotation, meas.load_twist,
            meas.t, path, q, qdot, self._joint_jacobians, self._joint_jacobian_rates,
            self._work, state.load_parameters, meas.wrenches, integral,
        )  # fmt: skip
        status = signals[self._status]
        if status >= 0:
            return signals, math.nan, status
        if self._recursion_args is not None:  # writes tau and rate_r into signals
            largest = recursive_torques_and_rates(
                *self._recursion_args, state.robot_parameters, w, signals, *self._torque_constants
            )
        else:
            layout = self._layout
            y_plus, y_minus = polarised_regressor_terms(
                model, self._stacked.weightless, data, q, signals[layout["half_sum"]],
                signals[layout["half_difference"]], signals[layout["a_r"]], self._no_acceleration,
            )  # fmt: skip  # Y_r = y_plus - y_minus, block-diagonal (n, p)
            largest = torques_and_rates(
                y_plus, y_minus, state.robot_parameters, w, signals, *self._torque_constants
            )
        return signals, largest, status

    def _raise_singular(self, meas: Measurement, state: ControllerState) -> None:
        """Raise the error of a sample where a grasp Jacobian is singular (or q not finite)."""
        if not (np.isfinite(meas.q).all() and np.isfinite(meas.qdot).all()):
            raise self._non_finite(meas, state)
        jac6 = np.empty((6, self.system.nv))
        frame_jacobians(
            self._joint_jacobians, self._stacked.supports, self._starts, self._grasps, jac6
        )
        raise singular_jacobian_error(self.system, jac6)

    def _force_integral(self, state: ControllerState) -> np.ndarray:
        """The internal-force integrator z of ``state`` (zero at a fresh start), (m k,)."""
        internal = state.internal
        if internal is None or internal.force_integral is None:
            return self._zero_integral
        return internal.force_integral
