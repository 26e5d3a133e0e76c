"""Reference signals, Eqs. (33)-(42), computed from measured positions and velocities only.

Load (6-D, then restricted to the task rows). With ``R_e = R R_d^T`` and the errors

    e = [p - p_d; log(R_e)]                                  Eq. (29), SO(3) orientation error
    v_o = [v_d; R_e w_d] - gamma e                           Eq. (34)

the closed loop ``xdot = v_o`` gives ``edot = -gamma e`` exactly (the log's left-Jacobian
inverse maps ``-gamma e`` to itself), so position and orientation errors decay as
``exp(-gamma t)``; for ``R_e = I`` this is the paper's ``v_o = xdot_d - gamma e``.
Its rate, with ``w_e = w - R_e w_d`` and ``edot_o = J_l^-1(e_o) w_e``:

    vdot_o = [a_d - gamma (v - v_d); w_e x (R_e w_d) + R_e wdot_d - gamma edot_o].

Robot i (Eq. 33, with the paper's mu_i = -k_H): with ``u_i = T_i^T v_o`` (the grasp twist that
moves with the load),

    v_r = J_e^+ u - k_H P_J grad H,      J_e^+ = J_e^T (J_e J_e^T)^-1,  P_J = I - J_e^+ J_e,

which equals ``J_i^+ v_o - k_H P_Ji grad H`` since ``J_i^+ = J_e^+ T_i^T``; its rate uses
``d(J^+)/dt = -J^+ Jdot J^+ + P_J Jdot^T (J J^T)^-1``, ``Pdot = -(d(J^+)/dt J + J^+ Jdot)``,
``rdot_i = w x r_i`` and ``d/dt grad H = Hess H qdot``.

The arithmetic runs compiled in :func:`coopadapt.kernels.control.control_signals` (load and
robots, one call per sample); :func:`load_reference` exposes the load part on its own.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from coopadapt.kernels.control import load_reference6
from coopadapt.model.task import TaskSpace
from coopadapt.trajectory import DesiredState

__all__ = ["LoadReference", "load_reference"]


class LoadReference(NamedTuple):
    """The load's error and reference velocity, 6-D (world axes) and on the task rows."""

    error: np.ndarray  # e, (m,)
    error_rate: np.ndarray  # edot, (m,)
    velocity: np.ndarray  # v_o, (m,)
    velocity_rate: np.ndarray  # vdot_o, (m,)
    velocity6: np.ndarray  # v_o, (6,)
    velocity_rate6: np.ndarray  # vdot_o, (6,)


def load_reference(
    task: TaskSpace,
    position: np.ndarray,
    rotation: np.ndarray,
    twist: np.ndarray,
    desired: DesiredState,
    gamma: float,
) -> LoadReference:
    """Eqs. (29), (34) and the rate of v_o, from the measured pose and twist (task rows)."""
    e6, edot6, v_o6, vdot_o6 = load_reference6(
        np.asarray(position, dtype=float),
        np.asarray(rotation, dtype=float),
        task.embed(twist),
        desired.position,
        desired.rotation,
        desired.twist,
        desired.acceleration,
        task.has_rotation,
        float(gamma),
    )
    return LoadReference(
        task.select(e6),
        task.select(edot6),
        task.select(v_o6),
        task.select(vdot_o6),
        v_o6,
        vdot_o6,
    )
