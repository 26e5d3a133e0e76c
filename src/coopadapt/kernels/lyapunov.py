"""The Lyapunov function V of Eq. (53) and its dissipation rate, compiled."""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.linalg import quadratic_form_upper

__all__ = ["lyapunov_value"]


@njit(cache=True)
def lyapunov_value(
    weight,
    qdot,
    reference_velocity,
    load_twist,
    load_reference_velocity,
    mass_upper,
    rotation,
    load_body_mass,
    rows,
    robot_estimate,
    robot_truth,
    robot_weights,
    load_estimate,
    load_truth,
    load_weights,
    k_r,
    k_o,
):
    """``(V, rho^T K rho)`` with ``rho = w s``, from one sample's velocities and estimates.

    ``V = 1/2 rho_r^T D rho_r + 1/2 rho_o^T M(R) rho_o + 1/2 Pt_r^T Gamma_r Pt_r +
    1/2 Pt_o^T Gamma_o Pt_o``, with the velocity errors ``s_r = qdot - v_r`` (n,) and
    ``s_o = xdot - v_o`` (m,, on the task ``rows``), the parameter errors
    ``Pt = Phat - P`` (``*_estimate - *_truth``) weighted by the diagonals Gamma
    (``*_weights``), D's upper triangle ``mass_upper`` and ``M(R) = X M(I) X^T``
    (X = diag(R, R), ``load_body_mass`` = M(I)). Loops, no temporary arrays; each sum runs
    in index order from zero.
    """
    n = qdot.size
    rho_r = np.empty(n)
    for i in range(n):
        rho_r[i] = weight * (qdot[i] - reference_velocity[i])
    kinetic = 0.5 * quadratic_form_upper(mass_upper, rho_r)
    rho6 = np.zeros(6)
    for j in range(rows.size):
        rho6[rows[j]] = weight * (load_twist[j] - load_reference_velocity[j])
    body = np.empty(6)  # [R^T rho_lin; R^T rho_ang]
    for i in range(3):
        body[i] = rotation[0, i] * rho6[0] + rotation[1, i] * rho6[1] + rotation[2, i] * rho6[2]
        body[3 + i] = rotation[0, i] * rho6[3] + rotation[1, i] * rho6[4] + rotation[2, i] * rho6[5]
    for i in range(6):
        for j in range(6):
            kinetic += 0.5 * body[i] * load_body_mass[i, j] * body[j]
    robot_energy = 0.0
    for i in range(robot_estimate.size):
        error = robot_estimate[i] - robot_truth[i]
        robot_energy += error * robot_weights[i] * error
    load_energy = 0.0
    for i in range(load_estimate.size):
        error = load_estimate[i] - load_truth[i]
        load_energy += error * load_weights[i] * error
    robot_rate = 0.0
    for i in range(n):
        robot_rate += rho_r[i] * k_r[i] * rho_r[i]
    load_rate = 0.0
    for j in range(rows.size):
        s_o = load_twist[j] - load_reference_velocity[j]
        load_rate += s_o * k_o[j] * s_o
    return kinetic + 0.5 * (robot_energy + load_energy), robot_rate + weight * weight * load_rate
