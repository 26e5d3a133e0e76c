"""The composite adaptive law: the paper's tracking term plus a prediction-error term.

Slotine and Li's composite adaptation (1989), written for the cooperative system. The
wrist sensors give, at every sample, equations that are linear in the true parameters
whatever the tracking error (docs/identification.md derives them):

* the load: ``G F_e = d/dt(M xdot) + [-m g; v x (w x h) - h x g]`` (momentum about the
  load frame origin, ``h = R m c``);
* each robot: ``tau - J_e^T F_e = d/dt(D qdot) - sum_b Jdot_b^T h_b + g`` (``h_b`` the
  momentum of body b at the world origin; ``sum_b Jdot_b^T h_b = C^T qdot``).

Both read ``u = d/dt(Y_p P) + Y_q P``, with regressors of the measured pose and velocities
only. Through the filter ``F(s) = l / (s + l)``, ``F[d/dt x] = l (x - F[x])`` when F[x]
starts at x(0), so ``y = F[u]`` and ``W = l Y_p - l F[Y_p] + F[Y_q]`` satisfy ``y = W P``
exactly, with no acceleration measured. The law, with the prediction error
``eps = W Phat - y`` and a least-squares gain (the information matrix Gamma(t)):

    d/dt Phat = -Gamma(t)^-1 (w^2 Y^T s + W^T R eps),    d/dt Gamma = W^T R W,
    Gamma(0) = the paper's Gamma (1 / the adaptation rate)

for the load (Y = Y_o, s = s_o) and for each robot (Y = Y_r, s = s_r) alike. With
``V = 1/2 rho^T D rho + 1/2 rho_o^T M rho_o + 1/2 Pt^T Gamma(t) Pt`` (Eq. 53 with the gain
that grows) the proof of Theorem 1 gives ``dV/dt = -rho^T K rho - 1/2 eps^T R eps``: the
balance ``V(t) + int(rho^T K rho + 1/2 eps^T R eps) = V(0)`` is checked as Theorem 1's.

Sampled, every period: the filters step exactly for their input held at its sample
(:func:`~coopadapt.kernels.composite.composite_step`), the information takes the step
``Gamma(k + 1) = Gamma(k) + T W^T R W`` and the rate uses ``Gamma(k + 1)``: the prediction
term's update ``Pt(k + 1) = (I - Gamma(k + 1)^-1 T W^T R W) Pt(k)`` is then a contraction
for any R and T (the eigenvalues lie in [0, 1)). The measured ``u`` of a robot uses the
torque the controller held over the last period: torque limits that clip it make the
prediction wrong (a fault the verdicts name).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

import numpy as np

from coopadapt.control.adaptive import AdaptiveController
from coopadapt.control.state import ControllerState, ControlOutput, InternalState
from coopadapt.errors import NonFiniteError, ParameterError
from coopadapt.kernels.composite import (
    composite_step,
    load_prediction_terms,
    net_joint_torques,
    robot_prediction_terms,
)
from coopadapt.kernels.geometry import frame_jacobians
from coopadapt.plant.sensors import Measurement

__all__ = ["Composite", "CompositeController", "PredictionState"]


@dataclass(frozen=True)
class Composite:
    """The prediction term's settings.

    Attributes
    ----------
    bandwidth : float
        l (rad/s) of the filter ``F(s) = l / (s + l)``.
    load_force_gain, load_moment_gain : float
        R on the load's force rows (m/(N s)) and moment rows (1/(N m s)): ``1/2 eps^T R
        eps`` is a power (W).
    robot_gain : float
        R on every joint row (1/(N m s); 1/(N s) for a prismatic joint).
    """

    bandwidth: float = 10.0
    load_force_gain: float = 1.0
    load_moment_gain: float = 100.0
    robot_gain: float = 10.0

    def __post_init__(self):
        if not (math.isfinite(self.bandwidth) and self.bandwidth > 0.0):
            raise ParameterError("composite bandwidth", self.bandwidth, "positive (rad/s)")
        for name in ("load_force_gain", "load_moment_gain", "robot_gain"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"composite {name}", value, "a non-negative number")


class PredictionState(NamedTuple):
    """The composite law's internal state after a sample: filters and information."""

    load_filter: np.ndarray  # F[Y_q - l Y_p | G F_e], (m, 11)
    robot_filters: tuple[np.ndarray, ...]  # F[Y_q - l Y_p | tau - J^T F_e], (n_i, p_i + 1)
    load_information: np.ndarray  # Gamma_o(k + 1), (10, 10)
    robot_information: tuple[np.ndarray, ...]  # Gamma_i(k + 1), (p_i, p_i)
    load_covariance: np.ndarray  # Gamma_o(k + 1)^-1, (10, 10)
    robot_covariance: tuple[np.ndarray, ...]  # Gamma_i(k + 1)^-1, (p_i, p_i)
    torque: np.ndarray  # the torque commanded at the sample, held until the next (n,)


@dataclass(frozen=True, eq=False)
class CompositeController(AdaptiveController):
    """The paper's controller (:class:`AdaptiveController`) with the composite update law.

    The torque is the paper's (Eqs. 43-44, with the internal-force integral if
    ``gains.k_i``); the estimate rates are the composite law of the module docstring.
    Needs ``control_period``, positive adaptation rates (they give Gamma(0)) and no
    sigma-modification or dead zone (projection is allowed).
    """

    variant: str = "composite"
    composite: Composite = field(default_factory=Composite)

    LAW_VARIANTS: ClassVar[tuple[str, ...]] = ("composite",)

    #: the prediction terms read the joints' placements in Pinocchio's data (``data.oMi``)
    COMPILED_KINEMATICS: ClassVar[bool] = False

    def __post_init__(self):
        super().__post_init__()
        if self.control_period is None or not self.control_period > 0.0:
            raise ParameterError(
                "control period", self.control_period, "a positive number of seconds"
            )
        if self.robust.sigma > 0.0 or self.robust.dead_zone > 0.0:
            raise ParameterError(
                "controller.robust", "sigma or dead_zone", "off with the composite law"
            )
        rate_r, rate_o = self.adaptation_gains
        if np.any(rate_r <= 0.0) or np.any(rate_o <= 0.0):
            raise ParameterError(
                "adaptation rates", "zero", "positive with the composite law (Gamma(0))"
            )
        system, settings = self.system, self.composite
        model = self._stacked.model
        joint_of_dof = {int(model.idx_vs[j]): j for j in range(1, model.njoints)}
        robots = []
        offset = 0
        for robot, sl in zip(system.robots, system.slices, strict=True):
            joints = [joint_of_dof[c] for c in range(sl.start, sl.stop) if c in joint_of_dof]
            supports = np.zeros((len(joints), robot.nv), dtype=bool)
            for b, joint in enumerate(joints):
                for up in model.supports[joint][1:]:
                    start = model.idx_vs[up] - sl.start
                    supports[b, start : start + model.nvs[up]] = True
            count = 10 * len(joints)
            robots.append((sl, slice(offset, offset + count), tuple(joints), supports))
            offset += count
        object.__setattr__(self, "_robot_groups", tuple(robots))
        object.__setattr__(self, "_body_joints", [j for g in robots for j in g[2]])
        rows = np.asarray(system.task.rows)
        load_weights = np.where(rows < 3, settings.load_force_gain, settings.load_moment_gain)
        object.__setattr__(self, "_load_weights", load_weights.astype(float))
        object.__setattr__(self, "_robot_weights", np.full(system.nv, settings.robot_gain))
        object.__setattr__(self, "_decay", math.exp(-settings.bandwidth * self.control_period))
        gamma_r, gamma_o = self._gamma_r, self._gamma_o
        object.__setattr__(self, "_initial_load_information", np.diag(gamma_o))
        object.__setattr__(
            self, "_initial_robot_information", tuple(np.diag(gamma_r[g[1]]) for g in robots)
        )
        object.__setattr__(self, "_initial_load_covariance", np.diag(rate_o))
        object.__setattr__(
            self, "_initial_robot_covariance", tuple(np.diag(rate_r[g[1]]) for g in robots)
        )

    @property
    def prediction_weights(self) -> np.ndarray:
        """R's diagonal over the prediction rows ``[load task rows; joints]``, (m + n,)."""
        return np.concatenate([self._load_weights, self._robot_weights])

    def information(self, state: ControllerState) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
        """Gamma of ``state``: per robot (p_i, p_i) and the load's (10, 10)."""
        pred = None if state.internal is None else state.internal.prediction
        if pred is None:
            return self._initial_robot_information, self._initial_load_information
        return pred.robot_information, pred.load_information

    def _covariance(self, pred: PredictionState | None):
        """Gamma^-1 per robot and the load's, as :meth:`information`."""
        if pred is None:
            return self._initial_robot_covariance, self._initial_load_covariance
        return pred.robot_covariance, pred.load_covariance

    def lyapunov_extension(
        self,
        state: ControllerState,
        out: ControlOutput,
        true_robot: np.ndarray,
        true_load: np.ndarray,
    ) -> tuple[float, float]:
        """``(1/2 Pt^T Gamma(t) Pt, 1/2 eps^T R eps)``: V's parameter term and extra rate.

        The loop (:func:`coopadapt.sim.lyapunov_terms`) calls it with the plant's true
        parameters; the controller itself never sees them.
        """
        robot_info, load_info = self.information(state)
        error_o = state.load_parameters - true_load
        energy = 0.5 * float(error_o @ load_info @ error_o)
        for (_, ps, _, _), info in zip(self._robot_groups, robot_info, strict=True):
            error = state.robot_parameters[ps] - true_robot[ps]
            energy += 0.5 * float(error @ info @ error)
        eps = out.prediction_error
        return energy, 0.5 * float(np.sum(self.prediction_weights * eps * eps))

    def compute(self, meas: Measurement, state: ControllerState) -> ControlOutput:
        """The paper's torque and the composite estimate rates for one sample.

        Raises what :meth:`AdaptiveController.compute` raises, and NonFiniteError when an
        information matrix is not positive definite (a non-finite prediction).
        """
        out = super().compute(meas, state)
        system, task = self.system, self.system.task
        pred = None if state.internal is None else state.internal.prediction
        start = pred is None
        robot_info, load_info = self.information(state)
        robot_cov, load_cov = self._covariance(pred)
        settings, decay, period = self.composite, self._decay, self.control_period
        z_o, scaled_o = load_prediction_terms(
            self._rows,
            self._columns,
            meas.load_rotation,
            task.embed(meas.load_twist),
            system.gravity,
            system.grasp_points,
            meas.wrenches,
            settings.bandwidth,
        )
        filter_o, info_o, cov_o, eps_o, rate_o, ok = composite_step(
            np.empty((0, 0)) if start else pred.load_filter,
            z_o,
            scaled_o,
            decay,
            load_info,
            load_cov,
            self._load_weights,
            period,
            -out.load_parameter_rate * self._gamma_o,  # w^2 Y_o^T s_o
            state.load_parameters,
            start,
        )
        n = system.nv
        jac6 = np.empty((6, n))
        frame_jacobians(self._joint_jacobians, self._stacked.supports, self._starts,
                        self._grasps, jac6)  # fmt: skip
        held = np.zeros(n) if start else pred.torque
        net = net_joint_torques(self._rows, self._starts, jac6, held, meas.wrenches)
        data = self._data
        placements = np.array([data.oMi[j].homogeneous[:3] for j in self._body_joints])
        tracking_r = -out.robot_parameter_rate * self._gamma_r  # w^2 Y_r^T s_r
        rate_r = np.empty_like(tracking_r)
        eps_r = np.empty(n)
        filters, infos, covs = [], [], []
        first = 0
        for i, (sl, ps, joints, supports) in enumerate(self._robot_groups):
            z, scaled = robot_prediction_terms(
                placements[first : first + len(joints)],
                self._joint_jacobians[:, sl],
                self._joint_jacobian_rates[:, sl],
                meas.qdot[sl],
                supports,
                system.gravity,
                settings.bandwidth,
                net[sl],
            )
            first += len(joints)
            filt, info, cov, eps, rate, ok_i = composite_step(
                np.empty((0, 0)) if start else pred.robot_filters[i],
                z,
                scaled,
                decay,
                robot_info[i],
                robot_cov[i],
                self._robot_weights[sl],
                period,
                tracking_r[ps],
                state.robot_parameters[ps],
                start,
            )
            ok = ok and ok_i
            filters.append(filt)
            infos.append(info)
            covs.append(cov)
            rate_r[ps] = rate
            eps_r[sl] = eps
        if not ok:
            raise NonFiniteError("the composite law's information matrix is not finite")
        integral = None if out.next_internal is None else out.next_internal.force_integral
        prediction = PredictionState(
            filter_o, tuple(filters), info_o, tuple(infos), cov_o, tuple(covs), out.tau
        )
        return out._replace(
            robot_parameter_rate=rate_r,
            load_parameter_rate=rate_o,
            next_internal=InternalState(integral, prediction),
            prediction_error=np.concatenate([eps_o, eps_r]),
        )
