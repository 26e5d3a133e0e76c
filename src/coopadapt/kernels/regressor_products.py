"""The robot regressor's products of one control sample, Eqs. (43) and (45), compiled.

:func:`torques_and_rates` multiplies the polarised regressor
(:func:`coopadapt.model.robot.polarised_regressor_terms`) by the estimates and by s_r over
its diagonal blocks only; :func:`recursive_torques_and_rates` gets the same two products
from one Newton-Euler recursion over Pinocchio's kinematics, without forming the regressor
(:mod:`coopadapt.kernels.newton_euler`). Both write the torque and the robot estimate rates
into the signals' array of :func:`~coopadapt.kernels.control.control_signals`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.control_layout import control_offsets, unpack_torque_constants
from coopadapt.kernels.linalg import max_abs
from coopadapt.kernels.newton_euler import polarised_products

__all__ = ["torques_and_rates", "recursive_torques_and_rates"]


@njit(cache=True)
def _difference_times(plus, minus, x, r0, r1, c0, c1, out):
    """``out[i] = plus[i, c0:c1] @ x[c0:c1] - minus[i, c0:c1] @ x[c0:c1]`` for rows r0 to r1.

    Each sum adds its terms in column order, as a plain loop would (the same numbers bit for
    bit); four rows at a time, then two, so that eight sums are in flight instead of one.
    """
    i = r0
    while i + 3 < r1:
        p0 = p1 = p2 = p3 = m0 = m1 = m2 = m3 = 0.0
        for t in range(c0, c1):
            xt = x[t]
            p0 += plus[i, t] * xt
            p1 += plus[i + 1, t] * xt
            p2 += plus[i + 2, t] * xt
            p3 += plus[i + 3, t] * xt
            m0 += minus[i, t] * xt
            m1 += minus[i + 1, t] * xt
            m2 += minus[i + 2, t] * xt
            m3 += minus[i + 3, t] * xt
        out[i] = p0 - m0
        out[i + 1] = p1 - m1
        out[i + 2] = p2 - m2
        out[i + 3] = p3 - m3
        i += 4
    while i + 1 < r1:
        p0 = p1 = m0 = m1 = 0.0
        for t in range(c0, c1):
            xt = x[t]
            p0 += plus[i, t] * xt
            p1 += plus[i + 1, t] * xt
            m0 += minus[i, t] * xt
            m1 += minus[i + 1, t] * xt
        out[i] = p0 - m0
        out[i + 1] = p1 - m1
        i += 2
    if i < r1:
        p0 = m0 = 0.0
        for t in range(c0, c1):
            xt = x[t]
            p0 += plus[i, t] * xt
            m0 += minus[i, t] * xt
        out[i] = p0 - m0


@njit(cache=True)
def torques_and_rates(
    regressor_plus, regressor_minus, robot_parameters, weight, signals, index, values
):
    """Torques (Eq. 43) and robot estimate rates (Eq. 45), into ``signals``' last fields.

    ``signals`` is the array of :func:`control_signals` (its ``s_r`` and ``jt_wrench``, the
    load's share of the torque, are read; ``tau`` and ``rate_r`` written), ``index`` and
    ``values`` the constants of :func:`~.control_layout.torque_constants` (K_r, Gamma_r^-1
    and the regressor's diagonal blocks). ``Y_r = regressor_plus - regressor_minus`` (n, p)
    is block-diagonal: block i has the rows ``row_starts[i]:row_starts[i + 1]`` and the
    columns ``parameter_starts[i]:parameter_starts[i + 1]``
    (:func:`coopadapt.model.robot.polarised_regressor_terms`), and the products run over
    the blocks only (the entries elsewhere are zero, so the full products give the same
    numbers bit for bit, for finite operands; one block covering everything is the plain
    product):

        tau = Y_r Phat_r - K_r s_r + jt_wrench,   rate_r = -w^2 Gamma_r^-1 Y_r^T s_r

    with ``Y_r x`` as ``(Y+ x) - (Y- x)`` and ``Y_r^T s_r`` as ``(Y+^T s_r) - (Y-^T s_r)``.
    Returns ``max |[tau, rate_r]|`` (inf if any is not finite).
    """
    m, k, n, p, row_starts, parameter_starts, k_r, robot_rate_gains = unpack_torque_constants(
        index, values
    )
    at = control_offsets(m, n, k, p)
    s_r = signals[at[9] : at[9] + n]
    y_p = np.zeros(n)  # Y_r Phat_r
    y_s = np.zeros(p)  # Y_r^T s_r
    plus_t, minus_t = regressor_plus.T, regressor_minus.T
    for blk in range(row_starts.size - 1):
        r0, r1 = row_starts[blk], row_starts[blk + 1]
        c0, c1 = parameter_starts[blk], parameter_starts[blk + 1]
        _difference_times(regressor_plus, regressor_minus, robot_parameters, r0, r1, c0, c1, y_p)
        _difference_times(plus_t, minus_t, s_r, c0, c1, r0, r1, y_s)
    return _write_torques_and_rates(signals, at, y_p, y_s, k_r, robot_rate_gains, weight)


@njit(cache=True)
def recursive_torques_and_rates(
    recursion, gravity6, joint_jacobians, joint_placements, work, robot_parameters, weight,
    signals, index, values,
):  # fmt: skip
    """:func:`torques_and_rates` with ``Y_r Phat_r`` and ``Y_r^T s_r`` from the recursion.

    ``recursion``, ``gravity6``, ``joint_jacobians``, ``joint_placements`` and ``work`` are
    the arguments of :func:`~coopadapt.kernels.newton_euler.polarised_products` (the
    Jacobians' pass of this sample at q); the velocities ``(qdot +- v_r) / 2``, ``a_r`` and
    ``s_r`` are read from ``signals``. The same numbers as :func:`torques_and_rates` on
    Pinocchio's polarised regressor to round-off, without its two passes.
    """
    m, k, n, p, _, _, k_r, robot_rate_gains = unpack_torque_constants(index, values)
    at = control_offsets(m, n, k, p)
    y_p = signals[at[19] : at[19] + n]  # Y_r Phat_r, in tau's place
    y_s = signals[at[20] : at[20] + p]  # Y_r^T s_r, in rate_r's place
    polarised_products(
        recursion, gravity6, joint_jacobians, joint_placements,
        signals[at[11] : at[11] + n], signals[at[12] : at[12] + n], signals[at[10] : at[10] + n],
        signals[at[9] : at[9] + n], robot_parameters, work, y_p, y_s,
    )  # fmt: skip
    return _write_torques_and_rates(signals, at, y_p, y_s, k_r, robot_rate_gains, weight)


@njit(cache=True)
def _write_torques_and_rates(signals, at, y_p, y_s, k_r, robot_rate_gains, weight):
    """The torque (Eq. 43) and rate_r (Eq. 45) into ``signals``, from Y_r Phat_r and Y_r^T s_r.

    ``y_p`` and ``y_s`` may be the fields ``tau`` and ``rate_r`` themselves (each entry is
    read before it is written). Returns ``max |[tau, rate_r]|`` (inf if any is not finite).
    """
    n, p = y_p.size, y_s.size
    s_r = signals[at[9] : at[9] + n]
    jt_wrench = signals[at[17] : at[17] + n]
    w2 = weight * weight
    tau = at[19]
    for i in range(n):
        signals[tau + i] = y_p[i] - k_r[i] * s_r[i] + jt_wrench[i]  # Eq. (43)
    rate = at[20]
    for i in range(p):
        signals[rate + i] = -w2 * robot_rate_gains[i] * y_s[i]  # Eq. (45)
    return max_abs(signals[tau : rate + p])
