"""The controller's arithmetic, Eqs. (29)-(46), as two compiled kernels a sample.

:func:`control_signals` gives the load and robot reference signals (Eqs. 29, 33-34, 41-42)
from the measured state and the grasp Jacobians, and the load's share of the torque and the
load estimate rate (Eqs. 43-44, 46). :func:`recursive_torques_and_rates` then gives the
torque (Eq. 43) and the robot estimate rates (Eq. 45) at the velocities it returns, by one
recursion over the joints (:mod:`~coopadapt.kernels.newton_euler`); for joints that the
recursion does not cover, the caller evaluates the robot regressors with Pinocchio and
:func:`torques_and_rates` multiplies them (both kernels in
:mod:`~coopadapt.kernels.regressor_products`, re-exported here). The formulas are
derived in :mod:`coopadapt.control.reference` and :mod:`coopadapt.control.adaptive`. Two
calls a sample, with the constants in two arrays (:func:`~.control_layout.control_constants`),
because Numba's dispatch costs about 60 ns an argument and each returned array about
0.35 us. Each kernel takes its matrices as views of one scratch array a call (the
``*_into`` products of :mod:`~coopadapt.kernels.linalg`, the same sums in the same order as
the allocating ones): a temporary array costs some 20 ns to make and free, and its code
crowds the instruction cache that the plant's step shares.

Array conventions: robot i owns the joint columns ``starts[i]:starts[i + 1]`` of the stacked
vectors and of the world-aligned grasp Jacobians ``jac6`` and their rates ``jacdot6`` (6, n,
all six rows), built in the kernels from Pinocchio's ``data.J`` and ``data.dJ``; ``rows`` are
the task rows (m of them).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.control_layout import control_offsets, unpack_constants
from coopadapt.kernels.geometry import (
    frame_jacobian_rates,
    grasp_matrix6_into,
    load_regressor6_into,
)
from coopadapt.kernels.linalg import (
    cholesky_solve_into,
    eigenvalues_above_into,
    gram_into,
    matmul_into,
    matmul_tn_into,
    matvec_into,
    max_abs,
)
from coopadapt.kernels.paths import path_sample_into
from coopadapt.kernels.quadratic_cost import quadratic_costs_into
from coopadapt.kernels.regressor_products import recursive_torques_and_rates, torques_and_rates
from coopadapt.kernels.so3 import jlog3, log3

__all__ = [
    "load_reference6",
    "control_signals",
    "torques_and_rates",
    "recursive_torques_and_rates",
]


@njit(cache=True)
def load_reference6(
    position,
    rotation,
    twist6,
    desired_position,
    desired_rotation,
    desired_twist,
    desired_acceleration,
    has_rotation,
    gamma,
):
    """e, edot, v_o and vdot_o in 6-D (Eqs. 29, 34 and the rate of v_o), world axes.

    See :mod:`coopadapt.control.reference` for the formulas; without rotation rows only the
    position is controlled (the orientation terms are zero and ``v_o``'s angular part is
    ``w_d``).
    """
    rotation_error = np.empty((3, 3))  # R_e = R R_d^T
    for i in range(3):
        for j in range(3):
            rotation_error[i, j] = (
                rotation[i, 0] * desired_rotation[j, 0]
                + rotation[i, 1] * desired_rotation[j, 1]
                + rotation[i, 2] * desired_rotation[j, 2]
            )
    e6 = np.empty(6)
    edot6 = np.empty(6)
    v_o6 = np.empty(6)
    vdot_o6 = np.empty(6)
    # in edot6 and vdot_o6's angular rows until they are written: R_e w_d (w_d moved) and
    # w_err = w - R_e w_d
    w_d_moved = v_o6[3:]
    w_err = vdot_o6[3:]
    e_o = e6[3:]
    edot_o = edot6[3:]
    if has_rotation:
        for i in range(3):
            w_d_moved[i] = (
                rotation_error[i, 0] * desired_twist[3]
                + rotation_error[i, 1] * desired_twist[4]
                + rotation_error[i, 2] * desired_twist[5]
            )
            w_err[i] = twist6[3 + i] - w_d_moved[i]
        log, theta = log3(rotation_error)
        e_o[:] = log
        jlog = jlog3(log, theta)  # its transpose is the left-Jacobian inverse at e_o
        for i in range(3):
            edot_o[i] = jlog[0, i] * w_err[0] + jlog[1, i] * w_err[1] + jlog[2, i] * w_err[2]
    else:  # no orientation task: only positions are controlled
        for i in range(3):
            w_d_moved[i] = desired_twist[3 + i]
            w_err[i] = 0.0
            e_o[i] = 0.0
            edot_o[i] = 0.0
    acceleration_d = desired_acceleration
    turn0 = (w_err[1] * w_d_moved[2] - w_err[2] * w_d_moved[1]) + (
        rotation_error[0, 0] * acceleration_d[3]
        + rotation_error[0, 1] * acceleration_d[4]
        + rotation_error[0, 2] * acceleration_d[5]
    )
    turn1 = (w_err[2] * w_d_moved[0] - w_err[0] * w_d_moved[2]) + (
        rotation_error[1, 0] * acceleration_d[3]
        + rotation_error[1, 1] * acceleration_d[4]
        + rotation_error[1, 2] * acceleration_d[5]
    )
    turn2 = (w_err[0] * w_d_moved[1] - w_err[1] * w_d_moved[0]) + (
        rotation_error[2, 0] * acceleration_d[3]
        + rotation_error[2, 1] * acceleration_d[4]
        + rotation_error[2, 2] * acceleration_d[5]
    )
    for i in range(3):
        v_o6[3 + i] = w_d_moved[i] - gamma * e_o[i]
    vdot_o6[3] = turn0 - gamma * edot_o[0]
    vdot_o6[4] = turn1 - gamma * edot_o[1]
    vdot_o6[5] = turn2 - gamma * edot_o[2]
    for i in range(3):
        e6[i] = position[i] - desired_position[i]
        edot6[i] = twist6[i] - desired_twist[i]
        v_o6[i] = desired_twist[i] - gamma * e6[i]
        vdot_o6[i] = desired_acceleration[i] - gamma * edot6[i]
    return e6, edot6, v_o6, vdot_o6


@njit(cache=True)
def _reference_into(
    out,
    rows,
    has_rotation,
    gamma,
    weight_rate,
    position,
    rotation,
    twist6,
    desired_position,
    desired_rotation,
    desired_twist,
    desired_acceleration,
    q,
    qdot,
    starts,
    grasp_points,
    jac6,
    jacdot6,
    gradients,
    hessian_qdot,
    null_space_gains,
    feedforward_measured,
    singular_bound,
):
    """Load and robot reference signals of one control sample, into ``out``'s first fields.

    Load (Eqs. 29, 34, 42): ``e``, ``edot``, ``v_o``, ``vdot_o`` (task rows), ``s_o = xdot -
    v_o``, and in 6-D the velocity ``v_ff`` and acceleration ``a_o = vdot_o - lambda s_o`` at
    which the load regressor is evaluated (``v_ff = v_o``, or ``xdot`` when
    ``feedforward_measured``, the computed-torque baseline).

    Robots (Eq. 33 and its rate, Eq. 41): ``v_r``, ``vdot_r``, ``s_r = qdot - v_r``,
    ``a_r = vdot_r - lambda s_r``, ``||P_J grad H||`` per robot, and the half sum and half
    difference ``(qdot +- v_ff) / 2`` at which the polarised regressor is evaluated.

    ``grasp_points`` are the grasp points in load axes, (3, k), so that ``r_i = R p_i``;
    ``jac6`` and ``jacdot6`` the world-aligned grasp Jacobians and their rates (6, n);
    ``gradients`` and ``hessian_qdot`` are grad H and Hess H qdot, stacked.

    Writes the fields ``e`` to ``null_gradient`` of :func:`~.control_layout.control_layout`
    and returns the index of the first robot whose ``J_e J_e^T`` has an eigenvalue at or below
    ``singular_bound`` (the square of the threshold of assumption A4 on the smallest
    singular value), or -1.
    """
    m = rows.size
    k = starts.size - 1
    n = q.size
    e6, edot6, v_o6, vdot_o6 = load_reference6(
        position,
        rotation,
        twist6,
        desired_position,
        desired_rotation,
        desired_twist,
        desired_acceleration,
        has_rotation,
        gamma,
    )
    # the load's fields in out, and the load regressor's arguments on the task rows only
    at = 5 * m
    a_o6 = out[at : at + 6]  # zero off the task rows
    v_ff_o6 = out[at + 6 : at + 12]
    a_o6[:] = 0.0
    v_ff_o6[:] = 0.0
    for j in range(m):
        row = rows[j]
        s_o = twist6[row] - v_o6[row]
        out[j] = e6[row]
        out[m + j] = edot6[row]
        out[2 * m + j] = v_o6[row]
        out[3 * m + j] = vdot_o6[row]
        out[4 * m + j] = s_o
        a_o6[row] = vdot_o6[row] - weight_rate * s_o  # Eq. (42)
        v_ff_o6[row] = twist6[row] if feedforward_measured else v_o6[row]
    at += 12
    v_r = out[at : at + n]
    vdot_r = out[at + n : at + 2 * n]
    grad_norm = out[at + 6 * n : at + 6 * n + k]
    widest = 0
    for i in range(k):
        widest = max(widest, starts[i + 1] - starts[i])
    # one scratch array for every robot's matrices (C-contiguous views of its pieces)
    scratch = np.empty(3 * m * m + 14 * m + 12 + widest * (3 * m + 20))
    gram_jac = scratch[: m * m].reshape((m, m))
    gram_inv = scratch[m * m : 2 * m * m].reshape((m, m))
    low = scratch[2 * m * m : 3 * m * m].reshape((m, m))
    piece = scratch[3 * m * m :]
    rhs = piece[: 3 * m].reshape((m, 3))  # [u, J g, u_dot]
    lam = piece[3 * m : 6 * m].reshape((m, 3))
    jdx = piece[6 * m : 9 * m].reshape((m, 3))
    jy = piece[9 * m : 13 * m].reshape((m, 4))
    jg = piece[13 * m : 14 * m]
    wide = piece[14 * m :]
    u6 = wide[:6]
    udot6 = wide[6:12]
    wide = wide[12:]
    w_o = v_o6[3:]
    w_o_rate = vdot_o6[3:]
    w_meas = twist6[3:]
    singular = -1
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        ni = b - a
        jac = wide[: m * ni].reshape((m, ni))  # the task rows of J_i, (m, n_i)
        jac_dot = wide[m * ni : 2 * m * ni].reshape((m, ni))  # (m, n_i)
        cut = 2 * m * ni
        pinv = wide[cut : cut + ni * m].reshape((ni, m))  # J^+, (n_i, m)
        cut += ni * m
        jt_lam = wide[cut : cut + 3 * ni].reshape((ni, 3))
        x = wide[cut + 3 * ni : cut + 6 * ni].reshape((ni, 3))
        pinv_jd_x = wide[cut + 6 * ni : cut + 9 * ni].reshape((ni, 3))
        jdt_lam = wide[cut + 9 * ni : cut + 12 * ni].reshape((ni, 3))
        y = wide[cut + 12 * ni : cut + 16 * ni].reshape((ni, 4))
        pjy = wide[cut + 16 * ni : cut + 20 * ni].reshape((ni, 4))
        for j in range(m):
            for c in range(ni):
                jac[j, c] = jac6[rows[j], a + c]
                jac_dot[j, c] = jacdot6[rows[j], a + c]
        # r = R p_i; the grasp twist that moves with the load, T_i^T v_o, and its rate
        p0, p1, p2 = grasp_points[0, i], grasp_points[1, i], grasp_points[2, i]
        r0 = rotation[0, 0] * p0 + rotation[0, 1] * p1 + rotation[0, 2] * p2
        r1 = rotation[1, 0] * p0 + rotation[1, 1] * p1 + rotation[1, 2] * p2
        r2 = rotation[2, 0] * p0 + rotation[2, 1] * p1 + rotation[2, 2] * p2
        d0 = w_meas[1] * r2 - w_meas[2] * r1  # r_dot = w x r
        d1 = w_meas[2] * r0 - w_meas[0] * r2
        d2 = w_meas[0] * r1 - w_meas[1] * r0
        u6[0] = v_o6[0] + (w_o[1] * r2 - w_o[2] * r1)
        u6[1] = v_o6[1] + (w_o[2] * r0 - w_o[0] * r2)
        u6[2] = v_o6[2] + (w_o[0] * r1 - w_o[1] * r0)
        udot6[0] = vdot_o6[0] + (w_o_rate[1] * r2 - w_o_rate[2] * r1) + (w_o[1] * d2 - w_o[2] * d1)
        udot6[1] = vdot_o6[1] + (w_o_rate[2] * r0 - w_o_rate[0] * r2) + (w_o[2] * d0 - w_o[0] * d2)
        udot6[2] = vdot_o6[2] + (w_o_rate[0] * r1 - w_o_rate[1] * r0) + (w_o[0] * d1 - w_o[1] * d0)
        for j in range(3):
            u6[3 + j] = w_o[j]
            udot6[3 + j] = w_o_rate[j]
        g = gradients[a:b]
        matvec_into(jac, g, jg)
        for j in range(m):
            rhs[j, 0] = u6[rows[j]]
            rhs[j, 1] = jg[j]
            rhs[j, 2] = udot6[rows[j]]
        gram_into(jac, gram_jac)  # J J^T, (m, m)
        for j in range(m):
            for c in range(m):
                gram_inv[j, c] = 1.0 if j == c else 0.0
        # (J J^T)^-1, (m, m), solved in place; then the A4 test
        ok = cholesky_solve_into(gram_jac, gram_inv, low, gram_inv)
        if not (ok and eigenvalues_above_into(gram_jac, singular_bound, low)):  # A4
            if singular < 0:
                singular = i
            v_r[a:b] = np.nan
            vdot_r[a:b] = np.nan
            grad_norm[i] = 0.0
            continue
        matmul_tn_into(jac, gram_inv, pinv)  # J^+ = J^T (J J^T)^-1, (n_i, m)
        matmul_into(gram_inv, rhs, lam)  # (m, 3)
        matmul_tn_into(jac, lam, jt_lam)  # [J^+ u = v0, J^+ J g, J^+ u_dot], (n_i, 3)
        for j in range(ni):  # Jdot applied to [v0, J^+ J g, g]
            x[j, 0] = jt_lam[j, 0]
            x[j, 1] = jt_lam[j, 1]
            x[j, 2] = g[j]
        matmul_into(jac_dot, x, jdx)
        matmul_into(pinv, jdx, pinv_jd_x)  # (n_i, 3)
        matmul_tn_into(jac_dot, lam, jdt_lam)
        for j in range(ni):  # P applied to [Jdot^T lam_u, Jdot^T lam_z, g, Hess qdot]
            y[j, 0] = jdt_lam[j, 0]
            y[j, 1] = jdt_lam[j, 1]
            y[j, 2] = g[j]
            y[j, 3] = hessian_qdot[a + j]
        matmul_into(jac, y, jy)
        matmul_into(pinv, jy, pjy)  # J^+ J y: P_J y = y - J^+ J y, (n_i, 4)
        kh = null_space_gains[i]
        norm2 = 0.0
        for j in range(ni):
            v0 = jt_lam[j, 0]
            # d(J^+)/dt x = -J^+ Jdot J^+ x + P Jdot^T (J J^T)^-1 x, for x = u and x = J g
            vdot0 = -pinv_jd_x[j, 0] + (y[j, 0] - pjy[j, 0]) + jt_lam[j, 2]
            pinv_rate_z = -pinv_jd_x[j, 1] + (y[j, 1] - pjy[j, 1])
            grad_p = y[j, 2] - pjy[j, 2]  # P g
            # d/dt (P g) = -(d(J^+)/dt (J g) + J^+ Jdot g) + P Hess qdot
            grad_p_rate = -(pinv_rate_z + pinv_jd_x[j, 2]) + (y[j, 3] - pjy[j, 3])
            v_r[a + j] = v0 - kh * grad_p
            vdot_r[a + j] = vdot0 - kh * grad_p_rate
            norm2 += grad_p * grad_p
        grad_norm[i] = np.sqrt(norm2)
    for j in range(n):
        s_r = qdot[j] - v_r[j]
        v_ff = qdot[j] if feedforward_measured else v_r[j]
        out[at + 2 * n + j] = s_r
        out[at + 3 * n + j] = vdot_r[j] - weight_rate * s_r  # Eq. (41)
        out[at + 4 * n + j] = 0.5 * (qdot[j] + v_ff)
        out[at + 5 * n + j] = 0.5 * (qdot[j] - v_ff)
    return singular


@njit(cache=True)
def _grasp_wrenches_into(
    out,
    rows,
    task_columns,
    starts,
    weight,
    rotation,
    twist6,
    gravity,
    load_parameters,
    load_rate_gains,
    k_o,
    grasp_points,
    internal_force_load,
    wrenches,
    k_f,
    k_i,
    force_integral,
    use_integral,
    jac6,
    at,
):
    """The load's share of Eqs. (43)-(46), into ``out``'s fields ``rate_o`` to ``jt_wrench``.

    Reads ``s_o``, ``a_o6`` and ``v_ff_o6`` from ``out`` (written by
    :func:`_reference_into`); writes the load estimate rate (Eq. 46), ``F_I = (I - G^+ G)
    F_e``, ``F_Id`` (the desired wrenches in world axes projected the same way) and
    ``J_e^T G^+ [Y_o Phat_o - K_o s_o] + J_e^T tau_f`` per robot (Eqs. 43-44). Returns False
    when ``G G^T`` is singular.

    With ``use_integral``, the internal-force integral ``K_i z`` (``k_i``, ``force_integral``:
    (m k,), task rows per grasp in load axes) is rotated to world axes, projected onto the
    null space of G and added to the commanded grasp wrenches
    (:mod:`coopadapt.control.internal_force`); without it nothing is added.
    """
    m = rows.size
    k = starts.size - 1
    n = jac6.shape[1]
    mk = m * k
    s_o = out[at[4] : at[4] + m]
    load_acceleration6 = out[at[5] : at[5] + 6]
    load_velocity_ff6 = out[at[6] : at[6] + 6]
    f_i = out[at[15] : at[15] + mk]
    f_id = out[at[16] : at[16] + mk]
    w2 = weight * weight
    # one scratch array for the matrices (C-contiguous views of its pieces)
    scratch = np.empty(60 + 12 * m + 2 * m * m + 2 * m * mk + 51 * k + 3 * mk)
    y_o6 = scratch[:60].reshape((6, 10))
    y_o = scratch[60 : 60 + 10 * m].reshape((m, 10))  # the task rows of Y_o, (m, 10)
    cut = 60 + 10 * m
    gram_g = scratch[cut : cut + m * m].reshape((m, m))
    low = scratch[cut + m * m : cut + 2 * m * m].reshape((m, m))
    cut += 2 * m * m
    grasp = scratch[cut : cut + m * mk].reshape((m, mk))  # G, (m, m k)
    gram_inv_g = scratch[cut + m * mk : cut + 2 * m * mk].reshape((m, mk))
    cut += 2 * m * mk
    full = scratch[cut : cut + 36 * k].reshape((6, 6 * k))  # G in 6-D
    offsets = scratch[cut + 36 * k : cut + 39 * k].reshape((k, 3))  # r_i
    f_world6 = scratch[cut + 39 * k : cut + 45 * k]  # [R f; R eta] per grasp
    held6 = scratch[cut + 45 * k : cut + 51 * k]  # K_i z, then R K_i z per grasp
    cut += 51 * k
    f_world = scratch[cut : cut + mk]
    wrench_cmd = scratch[cut + mk : cut + 2 * mk]
    held = scratch[cut + 2 * mk : cut + 3 * mk]
    load_wrench = scratch[cut + 3 * mk : cut + 3 * mk + m]
    grasp_x = scratch[cut + 3 * mk + m : cut + 3 * mk + 2 * m]  # G x, (m,)
    load_regressor6_into(rotation, twist6, load_velocity_ff6, load_acceleration6, gravity, y_o6)
    for j in range(m):
        for c in range(10):
            y_o[j, c] = y_o6[rows[j], c]
    matvec_into(y_o, load_parameters, load_wrench)
    for j in range(m):
        load_wrench[j] = load_wrench[j] - k_o[j] * s_o[j]
    rate_o = out[at[14] : at[14] + 10]  # Eq. (46)
    rate_o[:] = 0.0
    for t in range(m):
        for c in range(10):
            rate_o[c] += y_o[t, c] * s_o[t]
    for c in range(10):
        rate_o[c] = -w2 * load_rate_gains[c] * rate_o[c]
    for i in range(k):
        for j in range(3):
            offsets[i, j] = (
                rotation[j, 0] * grasp_points[0, i]
                + rotation[j, 1] * grasp_points[1, i]
                + rotation[j, 2] * grasp_points[2, i]
            )
    grasp_matrix6_into(offsets, full)
    for j in range(m):
        for c in range(mk):
            grasp[j, c] = full[rows[j], task_columns[c]]
    # (G G^T)^-1 G, (m, m k): G^+ = G^T (G G^T)^-1 is its transpose, so G^+ x is
    # A^T x for A = gram_inv_g (contiguous rows; the sums of G^+ x in their order)
    gram_into(grasp, gram_g)
    ok = cholesky_solve_into(gram_g, grasp, low, gram_inv_g)
    for i in range(k):
        for j in range(3):
            f_world6[6 * i + j] = (
                rotation[j, 0] * internal_force_load[i, 0]
                + rotation[j, 1] * internal_force_load[i, 1]
                + rotation[j, 2] * internal_force_load[i, 2]
            )
            f_world6[6 * i + 3 + j] = (
                rotation[j, 0] * internal_force_load[i, 3]
                + rotation[j, 1] * internal_force_load[i, 4]
                + rotation[j, 2] * internal_force_load[i, 5]
            )
    for c in range(mk):
        f_world[c] = f_world6[task_columns[c]]
    # (I - G^+ G) x = x - G^+ (G x)
    _null_projection_into(grasp, gram_inv_g, f_world, grasp_x, f_id)
    _null_projection_into(grasp, gram_inv_g, wrenches, grasp_x, f_i)
    for c in range(mk):  # G^+ (Y_o Phat_o - K_o s_o), Eq. (44) with F_Id and K_F
        g_plus = 0.0
        for t in range(m):
            g_plus += gram_inv_g[t, c] * load_wrench[t]
        wrench_cmd[c] = g_plus + f_id[c] + k_f[c] * (f_id[c] - f_i[c])
    if use_integral:  # K_i z in world axes, kept in the null space of G
        held6[:] = 0.0
        for c in range(mk):
            held6[task_columns[c]] = k_i[c] * force_integral[c]
        for i in range(k):
            for h in range(2):
                base = 6 * i + 3 * h
                z0, z1, z2 = held6[base], held6[base + 1], held6[base + 2]
                for j in range(3):
                    held6[base + j] = (
                        rotation[j, 0] * z0 + rotation[j, 1] * z1 + rotation[j, 2] * z2
                    )
        for c in range(mk):
            held[c] = held6[task_columns[c]]
        _null_projection_into(grasp, gram_inv_g, held, grasp_x, held)  # in place
        for c in range(mk):
            wrench_cmd[c] += held[c]
    jt_wrench = out[at[17] : at[17] + n]
    for i in range(k):  # J_i^T wrench_i on the task rows (matvec_t's sums in their order)
        a, b = starts[i], starts[i + 1]
        jt_wrench[a:b] = 0.0
        for t in range(m):
            row, wt = rows[t], wrench_cmd[i * m + t]
            for c in range(a, b):
                jt_wrench[c] += jac6[row, c] * wt  # Eq. (43)
    return ok


@njit(cache=True)
def _null_projection_into(grasp, gram_inv_g, x, grasp_x, out):
    """``out = x - G^+ (G x)``, the part of ``x`` (m k,) in the null space of G.

    ``gram_inv_g`` is ``(G G^T)^-1 G`` (m, m k), so ``G^+ y`` is its transpose times y;
    ``grasp_x`` (m,) is scratch. The sums in :func:`~.linalg.matvec` and
    :func:`~.linalg.matvec_t`'s order. ``out`` may be ``x`` itself (each entry of x is read
    before its place in ``out`` is written).
    """
    matvec_into(grasp, x, grasp_x)
    for c in range(x.size):
        g_plus = 0.0
        for t in range(grasp_x.size):
            g_plus += gram_inv_g[t, c] * grasp_x[t]
        out[c] = x[c] - g_plus


@njit(cache=True)
def control_signals(
    index,
    values,
    weight,
    weight_rate,
    position,
    rotation,
    load_twist,
    t,
    path,
    q,
    qdot,
    joint_jacobians,
    joint_jacobian_rates,
    work,
    load_parameters,
    wrenches,
    force_integral,
):
    """Everything of one control sample but the robot regressor's products, Eqs. (29)-(46).

    ``index`` and ``values`` are the controller's constants
    (:func:`~.control_layout.control_constants`); ``load_twist`` the measured load twist on
    the task rows (m,); ``path`` the desired path's ``path_input`` at the time ``t`` (s), sampled
    here into the signals' ``desired`` (:func:`~.paths.path_sample_into`: position, rotation
    row-major, twist, acceleration); ``joint_jacobians`` and ``joint_jacobian_rates`` with the grasp
    placements give the grasp Jacobians and their rates
    (:func:`~coopadapt.kernels.geometry.frame_jacobian_rates`). ``work`` (2 n + 16 k,) holds
    the caller's ``[gradients (n), hessian_qdot (n), grasps (k, 4, 4) row-major]``: grad H
    and Hess H qdot, stacked (written here first when the constants hold quadratic costs,
    :func:`~.quadratic_cost.quadratic_costs_into`, read as given otherwise), and the grasp
    frames' world placements; ``wrenches`` the measured F_e (m k,); ``force_integral`` the
    internal-force integrator z (m k,).

    Returns one flat array (its layout: :func:`~.control_layout.control_layout`; one array
    because each returned array costs Numba's boxing) with the reference signals of
    :func:`_reference_into`, the load's share of the torque and rates of
    :func:`_grasp_wrenches_into`, room for the torque and the robot estimate rates
    (written by :func:`torques_and_rates`), the desired state and, last, a status: the
    index of the first robot whose grasp Jacobian is singular (assumption A4), else -2 when
    ``G G^T`` is singular or the load's rate or the internal wrenches are not finite, else
    -1.
    """
    (
        p, rows, task_columns, starts, supports, has_rotation, feedforward_measured,
        use_integral, gamma, singular_bound, grasp_points, null_space_gains, gravity, k_o,
        load_rate_gains, k_f, k_i, internal_force_load, cost_modes, cost_weights,
        cost_centres,
    ) = unpack_constants(index, values)  # fmt: skip
    m = rows.size
    k = starts.size - 1
    n = q.size
    gradients = work[:n]
    hessian_qdot = work[n : 2 * n]
    grasps = work[2 * n : 2 * n + 16 * k].reshape((k, 4, 4))
    at = control_offsets(m, n, k, p)
    out = np.empty(at[-1])
    desired = out[at[21] : at[21] + 24]
    path_sample_into(t, path, desired)
    desired_position = desired[:3]
    desired_rotation = desired[3:12].reshape((3, 3))
    desired_twist = desired[12:18]
    desired_acceleration = desired[18:24]
    quadratic_costs_into(
        cost_weights, cost_centres, starts, cost_modes, q, qdot, gradients, hessian_qdot,
        out[at[18] : at[18] + k],
    )  # fmt: skip
    twist6 = np.zeros(6)  # the task rows in 6-D, zero elsewhere
    for j in range(m):
        twist6[rows[j]] = load_twist[j]
    jac6 = np.empty((6, n))
    jacdot6 = np.empty((6, n))
    frame_jacobian_rates(
        joint_jacobians, joint_jacobian_rates, supports, starts, grasps, qdot, jac6, jacdot6
    )
    singular = _reference_into(
        out, rows, has_rotation, gamma, weight_rate, position, rotation, twist6,
        desired_position, desired_rotation, desired_twist, desired_acceleration, q, qdot,
        starts, grasp_points, jac6, jacdot6, gradients, hessian_qdot, null_space_gains,
        feedforward_measured, singular_bound,
    )  # fmt: skip
    ok = _grasp_wrenches_into(
        out, rows, task_columns, starts, weight, rotation, twist6, gravity, load_parameters,
        load_rate_gains, k_o, grasp_points, internal_force_load, wrenches, k_f, k_i,
        force_integral, use_integral, jac6, at,
    )  # fmt: skip
    if singular >= 0:
        out[at[-2]] = singular
    else:
        finite = max_abs(out[at[14] : at[17]]) < np.inf  # rate_o, F_I, F_Id
        out[at[-2]] = -1 if ok and finite else -2
    return out
