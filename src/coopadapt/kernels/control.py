"""The controller's arithmetic, Eqs. (29)-(46), as two compiled kernels around the regressors.

:func:`reference_signals` gives the load and robot reference signals (Eqs. 29, 33-34, 41-42)
from the measured state and the grasp Jacobians; the caller then evaluates the robot
regressors with Pinocchio at the velocities it returns; :func:`torques_and_rates` gives the
torque (Eqs. 43-44) and the update laws (Eqs. 45-46). The formulas are derived in
:mod:`coopadapt.control.reference` and :mod:`coopadapt.control.adaptive`.

Array conventions: robot i owns the joint columns ``starts[i]:starts[i + 1]`` of the stacked
vectors and of the world-aligned grasp Jacobians ``jac6`` and their rates ``jacdot6`` (6, n,
all six rows), built in the kernels from Pinocchio's ``data.J`` and ``data.dJ``; ``rows`` are
the task rows (m of them).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.geometry import (
    cross3,
    frame_jacobian_rates,
    frame_jacobians,
    grasp_matrix6,
    load_regressor6,
    matvec3,
    restrict_rows,
)
from coopadapt.kernels.linalg import (
    cholesky_solve,
    eigenvalues_above,
    gram,
    matmul,
    matmul_tn,
    matvec,
    matvec_t,
)
from coopadapt.kernels.so3 import jlog3, log3

__all__ = [
    "load_reference6",
    "reference_signals",
    "reference_layout",
    "torques_and_rates",
    "quadratic_cost_into",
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
    w = twist6[3:]
    w_d = desired_twist[3:]
    if has_rotation:
        w_d_moved = matvec3(rotation_error, w_d)
        w_err = w - w_d_moved
        e_o, theta = log3(rotation_error)
        edot_o = matvec3(jlog3(e_o, theta).T, w_err)  # left-Jacobian inverse at e_o
    else:  # no orientation task: only positions are controlled
        w_d_moved = w_d.copy()
        w_err = np.zeros(3)
        e_o = np.zeros(3)
        edot_o = np.zeros(3)
    turn = cross3(w_err, w_d_moved) + matvec3(rotation_error, desired_acceleration[3:])
    for i in range(3):
        e6[i] = position[i] - desired_position[i]
        e6[3 + i] = e_o[i]
        edot6[i] = twist6[i] - desired_twist[i]
        edot6[3 + i] = edot_o[i]
        v_o6[i] = desired_twist[i] - gamma * e6[i]
        v_o6[3 + i] = w_d_moved[i] - gamma * e_o[i]
        vdot_o6[i] = desired_acceleration[i] - gamma * edot6[i]
        vdot_o6[3 + i] = turn[i] - gamma * edot_o[i]
    return e6, edot6, v_o6, vdot_o6


@njit(cache=True)
def reference_signals(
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
    supports,
    joint_jacobians,
    joint_jacobian_rates,
    grasps,
    gradients,
    hessian_qdot,
    null_space_gains,
    feedforward_measured,
    singular_bound,
):
    """Load and robot reference signals of one control sample.

    Load (Eqs. 29, 34, 42): ``e``, ``edot``, ``v_o``, ``vdot_o`` (task rows), ``s_o = xdot -
    v_o``, and in 6-D the velocity ``v_ff`` and acceleration ``a_o = vdot_o - lambda s_o`` at
    which the load regressor is evaluated (``v_ff = v_o``, or ``xdot`` when
    ``feedforward_measured``, the computed-torque baseline).

    Robots (Eq. 33 and its rate, Eq. 41): ``v_r``, ``vdot_r``, ``s_r = qdot - v_r``,
    ``a_r = vdot_r - lambda s_r``, ``||P_J grad H||`` per robot, and the half sum and half
    difference ``(qdot +- v_ff) / 2`` at which the polarised regressor is evaluated.

    ``grasp_points`` are the grasp points in load axes, (3, k), so that ``r_i = R p_i``;
    ``supports``, ``joint_jacobians``, ``joint_jacobian_rates`` and ``grasps`` give the grasp
    Jacobians and their rates (:func:`~coopadapt.kernels.geometry.frame_jacobian_rates`);
    ``gradients`` and ``hessian_qdot`` are grad H and Hess H qdot, stacked.

    Returns one flat array (its layout: :func:`reference_layout`; one array because each
    returned array costs about 1 us to hand back to Python) and the index of the first
    robot whose ``J_e J_e^T`` has an eigenvalue at or below ``singular_bound`` (the
    square of the threshold of assumption A4 on the smallest singular value), or -1.
    """
    m = rows.size
    k = starts.size - 1
    n = q.size
    jac6 = np.empty((6, n))
    jacdot6 = np.empty((6, n))
    frame_jacobian_rates(
        joint_jacobians, joint_jacobian_rates, supports, starts, grasps, qdot, jac6, jacdot6
    )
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
    # the load regressor's arguments, task rows only (zero elsewhere)
    a_o6 = np.zeros(6)
    v_ff_o6 = np.zeros(6)
    s_o = np.empty(m)
    for j in range(m):
        row = rows[j]
        s_o[j] = twist6[row] - v_o6[row]
        a_o6[row] = vdot_o6[row] - weight_rate * s_o[j]  # Eq. (42)
        v_ff_o6[row] = twist6[row] if feedforward_measured else v_o6[row]
    v_r = np.empty(n)
    vdot_r = np.empty(n)
    grad_norm = np.zeros(k)
    w_o = v_o6[3:]
    w_o_rate = vdot_o6[3:]
    w_meas = twist6[3:]
    singular = -1
    u6 = np.empty(6)
    udot6 = np.empty(6)
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        ni = b - a
        jac = restrict_rows(jac6[:, a:b], rows)  # (m, n_i)
        jac_dot = restrict_rows(jacdot6[:, a:b], rows)  # (m, n_i)
        r = matvec3(rotation, grasp_points[:, i])
        # the grasp twist that moves with the load, T_i^T v_o, and its rate
        r_dot = cross3(w_meas, r)
        lin = v_o6[:3] + cross3(w_o, r)
        lin_rate = vdot_o6[:3] + cross3(w_o_rate, r) + cross3(w_o, r_dot)
        for j in range(3):
            u6[j], u6[3 + j] = lin[j], w_o[j]
            udot6[j], udot6[3 + j] = lin_rate[j], w_o_rate[j]
        g = gradients[a:b]
        rhs = np.empty((m, 3))  # [u, J g, u_dot]
        jg = matvec(jac, g)
        for j in range(m):
            rhs[j, 0] = u6[rows[j]]
            rhs[j, 1] = jg[j]
            rhs[j, 2] = udot6[rows[j]]
        gram_jac = gram(jac)  # J J^T, (m, m)
        gram_inv, ok = cholesky_solve(gram_jac, np.eye(m))  # (J J^T)^-1, (m, m)
        if not (ok and eigenvalues_above(gram_jac, singular_bound)):  # A4
            if singular < 0:
                singular = i
            v_r[a:b] = np.nan
            vdot_r[a:b] = np.nan
            continue
        pinv = matmul_tn(jac, gram_inv)  # J^+, (n_i, m)
        lam = matmul(gram_inv, rhs)  # (m, 3)
        jt_lam = matmul_tn(jac, lam)  # [J^+ u = v0, J^+ J g, J^+ u_dot], (n_i, 3)
        x = np.empty((ni, 3))  # Jdot applied to [v0, J^+ J g, g]
        x[:, 0] = jt_lam[:, 0]
        x[:, 1] = jt_lam[:, 1]
        x[:, 2] = g
        pinv_jd_x = matmul(pinv, matmul(jac_dot, x))  # (n_i, 3)
        y = np.empty((ni, 4))  # P applied to [Jdot^T lam_u, Jdot^T lam_z, g, Hess qdot]
        jdt_lam = matmul_tn(jac_dot, lam)
        y[:, 0] = jdt_lam[:, 0]
        y[:, 1] = jdt_lam[:, 1]
        y[:, 2] = g
        y[:, 3] = hessian_qdot[a:b]
        proj_terms = y - matmul(pinv, matmul(jac, y))  # P_J y = y - J^+ J y, (n_i, 4)
        kh = null_space_gains[i]
        norm2 = 0.0
        for j in range(ni):
            v0 = jt_lam[j, 0]
            # d(J^+)/dt x = -J^+ Jdot J^+ x + P Jdot^T (J J^T)^-1 x, for x = u and x = J g
            vdot0 = -pinv_jd_x[j, 0] + proj_terms[j, 0] + jt_lam[j, 2]
            pinv_rate_z = -pinv_jd_x[j, 1] + proj_terms[j, 1]
            grad_p = proj_terms[j, 2]  # P g
            # d/dt (P g) = -(d(J^+)/dt (J g) + J^+ Jdot g) + P Hess qdot
            grad_p_rate = -(pinv_rate_z + pinv_jd_x[j, 2]) + proj_terms[j, 3]
            v_r[a + j] = v0 - kh * grad_p
            vdot_r[a + j] = vdot0 - kh * grad_p_rate
            norm2 += grad_p * grad_p
        grad_norm[i] = np.sqrt(norm2)
    s_r = qdot - v_r
    a_r = vdot_r - weight_rate * s_r  # Eq. (41)
    v_ff = qdot if feedforward_measured else v_r
    out = np.empty(5 * m + 12 + 6 * n + k)  # the layout of reference_layout
    at = 0
    for j in range(m):
        row = rows[j]
        out[j] = e6[row]
        out[m + j] = edot6[row]
        out[2 * m + j] = v_o6[row]
        out[3 * m + j] = vdot_o6[row]
        out[4 * m + j] = s_o[j]
    at = 5 * m
    out[at : at + 6] = a_o6
    out[at + 6 : at + 12] = v_ff_o6
    at += 12
    out[at : at + n] = v_r
    out[at + n : at + 2 * n] = vdot_r
    out[at + 2 * n : at + 3 * n] = s_r
    out[at + 3 * n : at + 4 * n] = a_r
    out[at + 4 * n : at + 5 * n] = 0.5 * (qdot + v_ff)
    out[at + 5 * n : at + 6 * n] = 0.5 * (qdot - v_ff)
    out[at + 6 * n :] = grad_norm
    return out, singular


REFERENCE_FIELDS = (
    "e", "e_rate", "v_o", "vdot_o", "s_o", "a_o6", "v_ff_o6",
    "v_r", "vdot_r", "s_r", "a_r", "half_sum", "half_difference", "null_gradient",
)  # fmt: skip


def reference_layout(m: int, n: int, k: int) -> dict[str, slice]:
    """Where each signal lies in the flat array that :func:`reference_signals` returns."""
    sizes = (m, m, m, m, m, 6, 6, n, n, n, n, n, n, k)
    out, at = {}, 0
    for name, size in zip(REFERENCE_FIELDS, sizes, strict=True):
        out[name] = slice(at, at + size)
        at += size
    return out


@njit(cache=True)
def torques_and_rates(
    rows,
    task_columns,
    regressor_plus,
    regressor_minus,
    robot_parameters,
    robot_rate_gains,
    s_r,
    k_r,
    weight,
    rotation,
    twist6,
    load_velocity_ff6,
    load_acceleration6,
    gravity,
    load_parameters,
    load_rate_gains,
    s_o,
    k_o,
    grasp_points,
    internal_force_load,
    wrenches,
    k_f,
    k_i,
    force_integral,
    use_integral,
    starts,
    supports,
    joint_jacobians,
    grasps,
):
    """Torques (Eqs. 43-44) and estimate rates (Eqs. 45-46) of one control sample.

    ``Y_r = regressor_plus - regressor_minus`` is the block-diagonal regressor (n, p) of all
    robots (:func:`coopadapt.model.robot.polarised_regressor_terms`); ``grasp_points`` and
    the grasp Jacobians' inputs as in :func:`reference_signals`; ``internal_force_load``
    the desired internal wrenches per grasp in load axes, (k, 6); ``wrenches`` the measured
    F_e (m k,). Returns one flat array ``[tau, rate_r, rate_o, F_I, F_Id]`` with
    ``F_I = (I - G^+ G) F_e`` and ``F_Id`` the desired wrenches in world axes projected the
    same way, and False when ``G G^T`` is singular.

    With ``use_integral``, the internal-force integral ``K_i z`` (``k_i``, ``force_integral``:
    (m k,), task rows per grasp in load axes) is rotated to world axes, projected onto the
    null space of G and added to the commanded grasp wrenches
    (:mod:`coopadapt.control.internal_force`); without it nothing is added.
    """
    jac6 = np.empty((6, joint_jacobians.shape[1]))
    frame_jacobians(joint_jacobians, supports, starts, grasps, jac6)
    m = rows.size
    k = starts.size - 1
    w2 = weight * weight
    # Y_r = regressor_plus - regressor_minus (the polarised regressor, Eq. 17)
    tau = matvec(regressor_plus, robot_parameters) - matvec(regressor_minus, robot_parameters)
    tau -= k_r * s_r
    y_s = matvec_t(regressor_plus, s_r) - matvec_t(regressor_minus, s_r)  # Y_r^T s_r
    rate_r = -w2 * robot_rate_gains * y_s  # Eq. (45)
    y_o6 = load_regressor6(rotation, twist6, load_velocity_ff6, load_acceleration6, gravity)
    y_o = restrict_rows(y_o6, rows)  # (m, 10)
    load_wrench = matvec(y_o, load_parameters) - k_o * s_o
    rate_o = -w2 * load_rate_gains * matvec_t(y_o, s_o)  # Eq. (46)
    offsets = np.empty((k, 3))
    for i in range(k):
        offsets[i] = matvec3(rotation, grasp_points[:, i])  # r_i
    grasp = restrict_rows(grasp_matrix6(offsets), rows)[:, task_columns]  # G, (m, m k)
    gram_inv_g, ok = cholesky_solve(gram(grasp), grasp)  # (G G^T)^-1 G, (m, m k)
    g_pinv = gram_inv_g.T  # G^+ = G^T (G G^T)^-1, (m k, m)
    f_world6 = np.empty(6 * k)  # [R f; R eta] per grasp
    for i in range(k):
        f_world6[6 * i : 6 * i + 3] = matvec3(rotation, internal_force_load[i, :3])
        f_world6[6 * i + 3 : 6 * i + 6] = matvec3(rotation, internal_force_load[i, 3:])
    f_world = f_world6[task_columns]
    # (I - G^+ G) x = x - G^+ (G x)
    f_id = f_world - matvec(g_pinv, matvec(grasp, f_world))
    f_i = wrenches - matvec(g_pinv, matvec(grasp, wrenches))
    wrench_cmd = matvec(g_pinv, load_wrench) + f_id + k_f * (f_id - f_i)  # Eq. (44)
    if use_integral:  # K_i z in world axes, kept in the null space of G
        held6 = np.zeros(6 * k)
        scaled = np.zeros(6 * k)
        scaled[task_columns] = k_i * force_integral
        for i in range(k):
            held6[6 * i : 6 * i + 3] = matvec3(rotation, scaled[6 * i : 6 * i + 3])
            held6[6 * i + 3 : 6 * i + 6] = matvec3(rotation, scaled[6 * i + 3 : 6 * i + 6])
        held = held6[task_columns]
        wrench_cmd += held - matvec(g_pinv, matvec(grasp, held))
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        jac = restrict_rows(jac6[:, a:b], rows)
        tau[a:b] += matvec_t(jac, wrench_cmd[i * m : (i + 1) * m])  # Eq. (43)
    n, p, mk = tau.size, rate_r.size, f_i.size
    out = np.empty(n + p + 10 + 2 * mk)  # [tau, rate_r, rate_o, F_I, F_Id]
    out[:n] = tau
    out[n : n + p] = rate_r
    out[n + p : n + p + 10] = rate_o
    out[n + p + 10 : n + p + 10 + mk] = f_i
    out[n + p + 10 + mk :] = f_id
    return out, ok


@njit(cache=True)
def quadratic_cost_into(m_h, q_c, q, v, gradient, hessian_v):
    """Eq. (103), ``H = 1/2 (q - q_c)^T M_h (q - q_c)``, with its gradient and Hessian.

    Returns H and writes ``M_h (q - q_c)`` into ``gradient`` and ``M_h v`` into
    ``hessian_v`` (zero when v is None).
    """
    n = q.size
    value = 0.0
    for i in range(n):
        g = 0.0
        for j in range(n):
            g += m_h[i, j] * (q[j] - q_c[j])
        gradient[i] = g
        value += 0.5 * (q[i] - q_c[i]) * g
    if v is None:
        hessian_v[:] = 0.0
    else:
        for i in range(n):
            h = 0.0
            for j in range(n):
                h += m_h[i, j] * v[j]
            hessian_v[i] = h
    return value
