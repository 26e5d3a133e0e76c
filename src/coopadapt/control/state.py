"""What a controller carries from one sample to the next, and what it returns per sample.

:class:`ControllerState` holds the estimates the loop integrates and the internal states it
hands back unchanged (:class:`InternalState`: the internal-force integrator, the composite
law's filters); :class:`ControlOutput` the torque, the estimate rates, the signals the
checks read and, in ``next_internal``, the internal states for the next sample. Fields
added beyond the paper's have defaults, so a controller that has no such state ignores them.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from coopadapt.trajectory import DesiredState

__all__ = ["ControllerState", "InternalState", "ControlOutput"]


class InternalState(NamedTuple):
    """A controller's internal states beyond its estimates; None where there is none."""

    force_integral: np.ndarray | None = None  # z, (m k,), load axes (N s, N m s)
    prediction: Any = None  # the composite law's filters and information matrices


class ControllerState(NamedTuple):
    """The controller's own state: its parameter estimates and internal states.

    ``internal`` None is a fresh start (integrator at zero, filters not started).
    """

    robot_parameters: np.ndarray  # Phat_r, (sum of 10 n_bodies,)
    load_parameters: np.ndarray  # Phat_o, (10,)
    internal: InternalState | None = None


class ControlOutput(NamedTuple):
    """The torque command, the estimate rates and the signals the checks need."""

    tau: np.ndarray  # (n,)
    robot_parameter_rate: np.ndarray
    load_parameter_rate: np.ndarray
    error: np.ndarray  # e, (m,)
    error_rate: np.ndarray  # edot, (m,)
    joint_velocity_error: np.ndarray  # s_r = qdot - v_r, (n,)
    load_velocity_error: np.ndarray  # s_o = xdot - v_o, (m,)
    weight: float  # w
    weight_rate: float  # lambda = wdot / w
    cost: np.ndarray  # H_i, (k,)
    null_gradient: np.ndarray  # ||P_J grad H_i||, (k,)
    internal_force: np.ndarray  # F_I, (m k,), world
    internal_force_desired: np.ndarray  # F_Id projected, (m k,), world
    reference_velocity: np.ndarray  # v_r, (n,)
    reference_acceleration: np.ndarray  # a_r, (n,)
    reference_velocity_rate: np.ndarray  # vdot_r, (n,)
    load_reference_velocity: np.ndarray  # v_o, (m,)
    load_reference_velocity_rate: np.ndarray  # vdot_o, (m,)
    desired: DesiredState  # the desired load motion at this sample
    next_internal: InternalState | None = None  # the internal states for the next sample
    prediction_error: np.ndarray | None = None  # composite: eps = W Phat - y, (m + n,)
