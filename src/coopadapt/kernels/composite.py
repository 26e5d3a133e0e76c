"""The composite law's per-sample arithmetic (see :mod:`coopadapt.control.composite`).

Three kernels: the load's and a robot's prediction equations in momentum form (the
regressors of the momentum and of the rest, and the measured generalised force), and one
step of the filters and of the least-squares update. Notation: ``Y_p P`` is a momentum,
``Y_q P`` the rest, so that the measured generalised force is ``u = d/dt(Y_p P) + Y_q P``;
the filter ``F(s) = l / (s + l)`` runs on ``z = [Y_q - l Y_p | u]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.geometry import grasp_matrix6, inertia_action, matvec3, restrict_rows
from coopadapt.kernels.linalg import matvec

__all__ = [
    "load_prediction_terms",
    "robot_prediction_terms",
    "net_joint_torques",
    "composite_step",
]


@njit(cache=True)
def _skew_times(a, m):
    """``S(a) M`` for a 3-vector a and a (3, c) matrix M."""
    out = np.empty((3, m.shape[1]))
    for j in range(m.shape[1]):
        out[0, j] = a[1] * m[2, j] - a[2] * m[1, j]
        out[1, j] = a[2] * m[0, j] - a[0] * m[2, j]
        out[2, j] = a[0] * m[1, j] - a[1] * m[0, j]
    return out


@njit(cache=True)
def load_prediction_terms(
    rows, task_columns, rotation, twist6, gravity, grasp_points, wrenches, bandwidth
):
    """The load's prediction equation ``G F_e = d/dt(M xdot) + [-m g; v x (w x h) - h x g]``.

    ``M xdot = [m v + w x h; I_p w + h x v]`` is the momentum about the load frame origin
    (h = R m c, ``I_p = R I_o R^T``), so ``Y_p`` (6, 10) has the columns m: ``[v; 0]``,
    m c: ``[S(w) R; -S(v) R]``, I_o: ``[0; R L(R^T w)]``, and ``Y_q`` the columns m: ``[-g;
    0]``, m c: ``[0; (S(v) S(w) + S(g)) R]``. ``wrenches`` F_e (m k,) as measured, world
    axes, task rows per grasp; ``grasp_points`` (3, k) in load axes. Returns ``z`` (m, 11),
    ``[Y_q - l Y_p | G F_e]``, and ``l Y_p`` (m, 10), task rows only.
    """
    v = twist6[:3]
    w = twist6[3:]
    y_p = np.zeros((6, 10))
    y_q = np.zeros((6, 10))
    for i in range(3):
        y_p[i, 0] = v[i]
        y_q[i, 0] = -gravity[i]
    y_p[:3, 1:4] = _skew_times(w, rotation)
    y_p[3:, 1:4] = -_skew_times(v, rotation)
    body_w = np.empty(3)  # R^T w
    for j in range(3):
        body_w[j] = rotation[0, j] * w[0] + rotation[1, j] * w[1] + rotation[2, j] * w[2]
    lw = inertia_action(body_w)
    for i in range(3):
        for j in range(6):
            y_p[3 + i, 4 + j] = (
                rotation[i, 0] * lw[0, j] + rotation[i, 1] * lw[1, j] + rotation[i, 2] * lw[2, j]
            )
    y_q[3:, 1:4] = _skew_times(v, _skew_times(w, rotation)) + _skew_times(gravity, rotation)
    k = grasp_points.shape[1]
    offsets = np.empty((k, 3))
    for i in range(k):
        offsets[i] = matvec3(rotation, grasp_points[:, i])  # r_i
    grasp = restrict_rows(grasp_matrix6(offsets), rows)[:, task_columns]  # G, (m, m k)
    wrench_on_load = matvec(grasp, wrenches)
    m = rows.size
    z = np.empty((m, 11))
    scaled = np.empty((m, 10))
    for r in range(m):
        for j in range(10):
            scaled[r, j] = bandwidth * y_p[rows[r], j]
            z[r, j] = y_q[rows[r], j] - scaled[r, j]
        z[r, 10] = wrench_on_load[r]
    return z, scaled


@njit(cache=True)
def robot_prediction_terms(
    placements, joint_jacobians, joint_jacobian_rates, qdot, body_supports, gravity, bandwidth,
    net_torque,
):  # fmt: skip
    """One robot's ``tau - J_e^T F_e = d/dt(D qdot) - sum_b Jdot_b^T h_b + g``, per body.

    In world coordinates at the world origin each body b has the momentum ``h_b = X_b^*
    A(v_b) P_b`` (``X_b^*`` the force transform of its placement, ``v_b`` its local twist,
    ``A(v) P = I v`` with Pinocchio's ten parameters about the joint frame) and the joints
    see ``sum_b J_b^T d/dt(h_b)``: with ``D qdot = sum_b J_b^T h_b`` that is
    ``d/dt(D qdot) - sum_b Jdot_b^T h_b``; gravity adds ``-sum_b J_b^T [m g; c_b x m g]``.
    ``J_b`` are the columns of Pinocchio's ``data.J`` (world frame) on body b's support,
    ``Jdot_b`` those of ``data.dJ``.

    ``placements`` (nb, 3, 4): ``[R | p]`` of each body (its joint frame) in the world;
    ``joint_jacobians``, ``joint_jacobian_rates`` (6, n_i): this robot's columns of
    ``data.J`` and ``data.dJ`` at ``qdot`` (n_i,); ``body_supports`` (nb, n_i) bool: the
    joints that move each body; ``net_torque`` the measured ``tau - J_e^T F_e`` (n_i,).
    Returns ``z`` (n_i, 10 nb + 1), ``[Y_q - l Y_p | net_torque]``, and ``l Y_p``.
    """
    nb = placements.shape[0]
    n = qdot.size
    p = 10 * nb
    y_p = np.zeros((n, p))
    y_q = np.zeros((n, p))
    for b in range(nb):
        rot = placements[b, :, :3]
        pos = placements[b, :, 3]
        twist = np.zeros(6)  # world frame, at the world origin
        for c in range(n):
            if body_supports[b, c]:
                for r in range(6):
                    twist[r] += joint_jacobians[r, c] * qdot[c]
        w = twist[3:]
        v_origin = np.empty(3)  # velocity of the body point at the frame origin p
        v_origin[0] = twist[0] + w[1] * pos[2] - w[2] * pos[1]
        v_origin[1] = twist[1] + w[2] * pos[0] - w[0] * pos[2]
        v_origin[2] = twist[2] + w[0] * pos[1] - w[1] * pos[0]
        lin = np.empty(3)  # local twist [R^T v_origin; R^T w]
        ang = np.empty(3)
        for j in range(3):
            lin[j] = rot[0, j] * v_origin[0] + rot[1, j] * v_origin[1] + rot[2, j] * v_origin[2]
            ang[j] = rot[0, j] * w[0] + rot[1, j] * w[1] + rot[2, j] * w[2]
        local = np.zeros((6, 10))  # A(v): I v = [m lin + ang x mc; I ang + mc x lin]
        for i in range(3):
            local[i, 0] = lin[i]
        local[:3, 1:4] = _skew_times(ang, np.eye(3))
        local[3:, 1:4] = -_skew_times(lin, np.eye(3))
        local[3:, 4:] = inertia_action(ang)
        world = np.empty((6, 10))  # X^* A: [R f; R n + p x R f]
        for j in range(10):
            f = matvec3(rot, local[:3, j])
            moment = matvec3(rot, local[3:, j])
            world[0, j], world[1, j], world[2, j] = f[0], f[1], f[2]
            world[3, j] = moment[0] + pos[1] * f[2] - pos[2] * f[1]
            world[4, j] = moment[1] + pos[2] * f[0] - pos[0] * f[2]
            world[5, j] = moment[2] + pos[0] * f[1] - pos[1] * f[0]
        weight = np.zeros((6, 10))  # [m g; c x m g] with m c_world = m p + R (m c)
        for i in range(3):
            weight[i, 0] = gravity[i]
        weight[3, 0] = pos[1] * gravity[2] - pos[2] * gravity[1]
        weight[4, 0] = pos[2] * gravity[0] - pos[0] * gravity[2]
        weight[5, 0] = pos[0] * gravity[1] - pos[1] * gravity[0]
        weight[3:, 1:4] = -_skew_times(gravity, rot)
        for c in range(n):
            if not body_supports[b, c]:
                continue
            for j in range(10):
                momentum = 0.0
                rest = 0.0
                for r in range(6):
                    momentum += joint_jacobians[r, c] * world[r, j]
                    rest -= joint_jacobian_rates[r, c] * world[r, j]
                    rest -= joint_jacobians[r, c] * weight[r, j]
                y_p[c, 10 * b + j] = momentum
                y_q[c, 10 * b + j] = rest
    z = np.empty((n, p + 1))
    scaled = bandwidth * y_p
    z[:, :p] = y_q - scaled
    z[:, p] = net_torque
    return z, scaled


@njit(cache=True)
def net_joint_torques(rows, starts, grasp_jacobians, previous_torque, wrenches):
    """``tau - J_e^T F_e`` (n,): the torque held over the last period less the grasp load.

    ``grasp_jacobians`` (6, n): every robot's world-aligned grasp Jacobian at its grasp
    point (zero off its own columns); ``wrenches`` the measured F_e (m k,).
    """
    m = rows.size
    out = previous_torque.copy()
    for i in range(starts.size - 1):
        for c in range(starts[i], starts[i + 1]):
            for j in range(m):
                out[c] -= grasp_jacobians[rows[j], c] * wrenches[i * m + j]
    return out


@njit(cache=True)
def composite_step(
    filter_state, z, scaled_momentum, decay, information, covariance, weights, period,
    tracking, estimates, start,
):  # fmt: skip
    """One period of the filters and of the least-squares composite update, for one group.

    The filters ``zeta(k) = decay zeta(k - 1) + (1 - decay) z(k)`` (``decay = exp(-l T)``:
    the exact solution of ``zeta' = l (z - zeta)`` for z held at its sample over the
    period) start, with ``start``, at ``[-l Y_p(0) | 0]``. Then the filtered regressor and
    measurement are ``W = l Y_p + zeta[:, :p]`` and ``y = zeta[:, p]``, the prediction
    error ``eps = W Phat - y``, the information ``Gamma(k + 1) = Gamma(k) + T W^T R W``
    and the estimate rate ``-Gamma(k + 1)^-1 (tracking + W^T R eps)``, with ``tracking``
    the paper's ``w^2 Y^T s`` and R the diagonal ``weights`` (one per equation row).

    ``covariance`` is ``Gamma(k)^-1``, carried along so that no (p, p) system is solved:
    with ``B = sqrt(T R) W`` (rows, p), Woodbury's identity gives ``Gamma(k + 1)^-1 =
    P - P B^T (I + B P B^T)^-1 B P`` (a (rows, rows) solve; ``I + B P B^T >= I``).
    Returns ``(zeta(k), Gamma(k + 1), Gamma(k + 1)^-1, eps, rate, ok)``; ``ok`` False
    (and the rate NaN) when something came out non-finite.
    """
    rows, p = scaled_momentum.shape
    if start:
        new = np.zeros((rows, p + 1))
        new[:, :p] = -scaled_momentum
    else:
        new = decay * filter_state + (1.0 - decay) * z
    regressor = scaled_momentum + new[:, :p]  # W, (rows, p)
    eps = regressor @ estimates - new[:, p]
    # every product on C-contiguous operands: Numba's BLAS path (a transposed view is
    # copied first; measured 25 times slower otherwise)
    root = np.sqrt(period * weights).reshape(rows, 1)
    scaled = np.ascontiguousarray(regressor * root)  # B = sqrt(T R) W, (rows, p)
    scaled_t = np.ascontiguousarray(scaled.T)  # (p, rows)
    gain = information + scaled_t @ scaled  # Gamma(k + 1)
    spread = covariance @ scaled_t  # P B^T, (p, rows)
    inner = np.eye(rows) + scaled @ spread  # I + B P B^T, (rows, rows)
    if not np.all(np.isfinite(inner)):
        return new, gain, covariance, eps, np.full(p, np.nan), False
    update = np.linalg.solve(inner, np.ascontiguousarray(spread.T))  # (rows, p)
    new_covariance = covariance - spread @ update
    new_covariance = 0.5 * (new_covariance + new_covariance.T)
    rhs = tracking + np.ascontiguousarray(regressor.T) @ (weights * eps)
    rate = -(new_covariance @ rhs)
    ok = np.all(np.isfinite(rate)) and np.all(np.isfinite(gain))
    return new, gain, new_covariance, eps, rate, ok
