"""The Lyapunov function V of Eq. (53) and its dissipation rate, compiled."""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.linalg import quadratic_form_upper

__all__ = ["lyapunov_value", "lyapunov_of_sample"]


@njit(cache=True)
def lyapunov_value(
    weight,
    s_r,
    s_o,
    mass_upper,
    rotation,
    load_body_mass,
    rows,
    robot_error,
    robot_weights,
    load_error,
    load_weights,
    k_r,
    k_o,
):
    """``(V, rho^T K rho)`` with ``rho = w s``.

    ``V = 1/2 rho_r^T D rho_r + 1/2 rho_o^T M(R) rho_o + 1/2 Pt_r^T Gamma_r Pt_r +
    1/2 Pt_o^T Gamma_o Pt_o``, with D's upper triangle ``mass_upper``, ``M(R) = X M(I) X^T``
    (X = diag(R, R), ``load_body_mass`` = M(I)), ``rho_o`` on the task ``rows`` and the
    parameter errors Pt weighted by the diagonals Gamma (``*_weights``).
    """
    rho_r = weight * s_r
    kinetic = 0.5 * quadratic_form_upper(mass_upper, rho_r)
    rho6 = np.zeros(6)
    for j in range(rows.size):
        rho6[rows[j]] = weight * s_o[j]
    body = np.empty(6)  # [R^T rho_lin; R^T rho_ang]
    for i in range(3):
        body[i] = rotation[0, i] * rho6[0] + rotation[1, i] * rho6[1] + rotation[2, i] * rho6[2]
        body[3 + i] = rotation[0, i] * rho6[3] + rotation[1, i] * rho6[4] + rotation[2, i] * rho6[5]
    for i in range(6):
        for j in range(6):
            kinetic += 0.5 * body[i] * load_body_mass[i, j] * body[j]
    potential = 0.5 * (
        np.sum(robot_error * robot_weights * robot_error)
        + np.sum(load_error * load_weights * load_error)
    )
    dissipation = np.sum(rho_r * k_r * rho_r) + weight * weight * np.sum(s_o * k_o * s_o)
    return kinetic + potential, dissipation


@njit(cache=True)
def lyapunov_of_sample(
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
    """:func:`lyapunov_value` of one sample, its velocity and parameter errors formed here.

    ``s_r = qdot - v_r`` (n,), ``s_o = xdot - v_o`` (m,, task rows), ``Pt_r = Phat_r - P_r``
    and ``Pt_o = Phat_o - P_o``: one compiled call instead of four array subtractions and
    the call (the same operations in the same order, so the same numbers).
    """
    return lyapunov_value(
        weight,
        qdot - reference_velocity,
        load_twist - load_reference_velocity,
        mass_upper,
        rotation,
        load_body_mass,
        rows,
        robot_estimate - robot_truth,
        robot_weights,
        load_estimate - load_truth,
        load_weights,
        k_r,
        k_o,
    )
