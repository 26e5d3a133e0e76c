"""A baseline: object-level impedance control with nominal parameters.

Schneider and Cannon (1992) and Caccavale et al. (2008) give the *load* a prescribed
mass-spring-damper behaviour about its desired motion and realise it by inverting the
closed chain's dynamics. With the task error ``e = [p - p_d; log(R R_d^T)]`` and the twist
error ``dv = xdot - [v_d; R_e w_d]`` (world axes, :mod:`coopadapt.control.nominal`) the
target is

    M_d d/dt(dv) + D_d dv + K_d e = 0                                  (the impedance)

(``d/dt e = dv`` on the translation rows; on the rotation rows to first order in ``e``).
The controller asks the load for the acceleration that gives it,

    xdd* = a_ff - M_d^-1 (D_d dv + K_d e),     a_ff = d/dt [v_d; R_e w_d],

the joints for the accelerations that keep the grasps on the load, plus the self-motion
target in each arm's null space, ``qdd = J^+ (G^T xdd* + c) + P_J qdd_post``, and the grasps
for the wrenches that move the load and squeeze it, ``F = G^+ (M^ xdd* + n^_o) + F_Id +
K_f (F_Id - F_I)``; the torque is ``tau = D^ qdd + n^ + J^T F``. With exact parameters the
plant then moves the load at ``xdd*`` (to first order in the control period: the torque is
held over a period), so the load's error obeys the impedance. With the nominal parameters
(the controller's initial estimates) the model error acts as a disturbance on it.

No external wrench is measured in these scenarios (the wrist sensors see the load's own
dynamics and the squeeze), so the impedance's right-hand side is zero: only ``M_d^-1 D_d``
and ``M_d^-1 K_d`` act, and the scale of M_d matters only to a user who adds a measured
environment wrench. The parameters (``[controller.impedance]`` in a scenario) are per task
row: translation rows in kg, N s/m, N/m; rotation rows in kg m^2, N m s/rad, N m/rad.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from coopadapt.control.adaptive import ControllerState, ControlOutput
from coopadapt.control.nominal import attach_chain, row_gains
from coopadapt.control.redundancy import Cost
from coopadapt.control.weighting import Weighting
from coopadapt.model.system import CooperativeSystem
from coopadapt.plant.sensors import Measurement
from coopadapt.trajectory import Trajectory

__all__ = ["Impedance", "ObjectImpedanceController"]


@dataclass(frozen=True)
class Impedance:
    """The load's target impedance and the self-motion rate; scalars apply to every row.

    Attributes
    ----------
    mass : float or array (m,)
        M_d (kg; kg m^2 on rotation rows).
    damping : float or array (m,)
        D_d (N s/m; N m s/rad).
    stiffness : float or array (m,)
        K_d (N/m; N m/rad).
    self_motion_gain : float
        k_v (1/s): the rate at which each arm's self-motion settles at ``-k_H P_J grad H``.
    """

    mass: float | np.ndarray = 1.0
    damping: float | np.ndarray = 40.0
    stiffness: float | np.ndarray = 400.0
    self_motion_gain: float = 10.0


@dataclass(frozen=True, eq=False)
class ObjectImpedanceController:
    """Object-level impedance control of a cooperative system (see the module docstring).

    Parameters
    ----------
    system : CooperativeSystem
    trajectory : Trajectory
    impedance : Impedance
    costs : sequence of Cost or None, one per robot
        The paper's redundancy costs, descended in each arm's null space.
    internal_force : array (m k,) or None
        Desired internal wrenches per grasp, load-frame axes (N, N m).
    k_f : float or array (m k,)
        Internal-force feedback gain (K_f < 1 in a sampled loop, as for the paper's law).
    null_space_gain : float or sequence (k,)
        k_H (1/s).
    """

    system: CooperativeSystem
    trajectory: Trajectory
    impedance: Impedance = field(default_factory=Impedance)
    costs: tuple[Cost | None, ...] | None = None
    internal_force: np.ndarray | None = None
    k_f: float | np.ndarray = 0.0
    null_space_gain: float | Sequence[float] = 1.0
    weighting: Weighting = field(default_factory=lambda: Weighting("constant"))
    variant: str = "object_impedance"
    has_lyapunov: bool = False

    VARIANTS = ("object_impedance",)

    def __post_init__(self):
        m = self.system.task.dim
        imp = self.impedance
        attach_chain(self, imp.self_motion_gain)
        mass = row_gains("impedance mass", imp.mass, m)
        object.__setattr__(
            self, "_damping_rate", row_gains("impedance damping", imp.damping, m) / mass
        )
        object.__setattr__(
            self, "_stiffness_rate", row_gains("impedance stiffness", imp.stiffness, m) / mass
        )

    def describe(self) -> dict:
        """The run conditions: the shared baseline part and ``impedance`` (per task row)."""
        m = self.system.task.dim
        imp = self.impedance
        return {
            **self.chain.describe(),
            "impedance": {
                key: np.broadcast_to(np.asarray(getattr(imp, key), dtype=float), (m,)).tolist()
                for key in ("mass", "damping", "stiffness")
            },
        }

    @property
    def rates(self) -> tuple[np.ndarray, np.ndarray]:
        """``(M_d^-1 D_d, M_d^-1 K_d)`` as diagonals (1/s, 1/s^2)."""
        return self._damping_rate, self._stiffness_rate

    def load_acceleration(self, terms) -> np.ndarray:
        """``xdd* = a_ff - M_d^-1 (D_d dv + K_d e)``, the load's commanded acceleration (m,)."""
        return terms.feedforward - (
            self._damping_rate * terms.twist_error + self._stiffness_rate * terms.error
        )

    def compute(self, meas: Measurement, state: ControllerState) -> ControlOutput:
        """The torque of one sample (the state's parameters are the nominal model).

        Raises
        ------
        SingularJacobianError
            If a robot's grasp Jacobian is singular (assumption A4).
        """
        chain = self.chain
        terms = chain.terms(meas, state)
        load_acceleration = self.load_acceleration(terms)
        tau = chain.torques(
            terms,
            chain.joint_accelerations(terms, load_acceleration),
            chain.grasp_wrenches(terms, load_acceleration),
        )
        return chain.output(terms, tau, state)

    def project(self, state: ControllerState) -> ControllerState:
        """The identity: the nominal parameters never change."""
        return state
