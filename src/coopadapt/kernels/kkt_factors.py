"""The closed chain's KKT solve in two parts: the factors of a state, the substitutions of a torque.

The KKT system of :mod:`coopadapt.plant.dynamics` (unknowns qdd, xdd, F_e)

    D qdd + J^T F = tau - h,    M xdd - G F = w_ext - b_o,    J qdd - G^T xdd = c - Jdot qdot

is solved, as :func:`coopadapt.kernels.closed_chain.kkt_solve` does, through the Schur
complement of the wrenches, here with the Cholesky factors ``D_i = L_i L_i^T`` (each robot)
and ``M = L_M L_M^T`` kept: with ``W_i = L_i^-1 J_i^T`` (n_i, m) and ``B = L_M^-1 G``
(m, m k),

    S = J D^-1 J^T + G^T M^-1 G = blockdiag(W_i^T W_i) + B^T B = L_S L_S^T,
    S F = W^T L^-1 r_r - B^T L_M^-1 r_o - r_c,
    qdd_i = L_i^-T (L_i^-1 r_i - W_i F_i),   xdd = L_M^-T (B F + L_M^-1 r_o),

with ``r_r = tau - h``, ``r_o = w_ext - b_o``, ``r_c = c - Jdot qdot``. Everything but the
torque and the external wrench is a function of the state (q, qdot), so
:func:`chain_factor` computes it once per state into a work array and
:func:`chain_resolve` solves for one torque with substitutions only: the sensors' sample
(under the torque held so far) and RK4's first stage (under the new torque) share one
factorisation. A whole solve is the two in turn, so a shared factorisation gives the same
numbers bit for bit.

The work array's layout (:func:`work_layout`, offsets into one float64 vector): ``low_d``
(n, n; robot i's factor in its diagonal block, lower triangle), ``w`` (n, m; robot i's
rows hold W_i), ``low_m`` (m, m), ``b`` (m, m k), ``low_s`` (m k, m k), ``r_c`` (m k),
``bias`` h (n), ``load_bias`` b_o (m), ``pose`` (the load's position (3), rotation (9,
row-major) and twist (m, task rows)).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.closed_chain import load_state
from coopadapt.kernels.geometry import (
    cross3,
    frame_jacobian_rates,
    grasp_matrix6,
    load_regressor6,
)
from coopadapt.kernels.linalg import cholesky_into, forward_substitute, matvec

__all__ = ["work_layout", "work_size", "chain_factor", "chain_resolve"]

# the work array's fields, in order; their sizes are in work_layout
WORK_FIELDS = ("low_d", "w", "low_m", "b", "low_s", "r_c", "bias", "load_bias", "pose")


@njit(cache=True, inline="always")
def _offsets(n, m, k):
    """The offsets of :data:`WORK_FIELDS` in the work array, and its size last (10 ints)."""
    mk = m * k
    o1 = n * n  # low_d
    o2 = o1 + n * m  # w
    o3 = o2 + m * m  # low_m
    o4 = o3 + m * mk  # b
    o5 = o4 + mk * mk  # low_s
    o6 = o5 + mk  # r_c
    o7 = o6 + n  # bias
    o8 = o7 + m  # load_bias
    return (0, o1, o2, o3, o4, o5, o6, o7, o8, o8 + 12 + m)  # pose last


def work_layout(n: int, m: int, k: int) -> np.ndarray:
    """Offsets (10,) of :data:`WORK_FIELDS` in the work array, and its size last."""
    return np.array(_offsets(n, m, k), dtype=np.int64)


def work_size(n: int, m: int, k: int) -> int:
    """Length of the work array for n joints, m task rows and k robots."""
    return int(work_layout(n, m, k)[-1])


@njit(cache=True, inline="always")
def _forward1(low, x):
    """``x <- L^-1 x`` in place, x (m,)."""
    for i in range(x.size):
        s = x[i]
        for p in range(i):
            s -= low[i, p] * x[p]
        x[i] = s / low[i, i]


@njit(cache=True, inline="always")
def _back1(low, x):
    """``x <- L^-T x`` in place, x (m,)."""
    for i in range(x.size - 1, -1, -1):
        s = x[i]
        for p in range(i + 1, x.size):
            s -= low[p, i] * x[p]
        x[i] = s / low[i, i]


@njit(cache=True, inline="always")
def _views(work, n, m, k):
    """The fields of the work array as views, in :data:`WORK_FIELDS`' order."""
    at = _offsets(n, m, k)
    mk = m * k
    return (
        work[at[0] : at[1]].reshape((n, n)),
        work[at[1] : at[2]].reshape((n, m)),
        work[at[2] : at[3]].reshape((m, m)),
        work[at[3] : at[4]].reshape((m, mk)),
        work[at[4] : at[5]].reshape((mk, mk)),
        work[at[5] : at[6]],
        work[at[6] : at[7]],
        work[at[7] : at[8]],
        work[at[8] : at[9]],
    )


@njit(cache=True)
def chain_factor(
    rows,
    task_columns,
    starts,
    supports,
    qdot,
    mass_upper,
    bias,
    joint_jacobians,
    joint_jacobian_rates,
    grasps,
    load_to_grasp0,
    grasp_points,
    load_mass_body,
    load_parameters,
    gravity,
    singular_bound,
    work,
):
    """The state's part of the KKT solve, from Pinocchio's per-robot terms, into ``work``.

    ``mass_upper``: the block-diagonal D with each block's upper triangle filled (as
    Pinocchio's CRBA leaves it); ``bias``: C qdot + G; ``joint_jacobians`` and
    ``joint_jacobian_rates``: Pinocchio's ``data.J`` and ``data.dJ``; ``supports`` and
    ``grasps`` (k, 4, 4) the grasp placements, from which
    :func:`~coopadapt.kernels.geometry.frame_jacobian_rates` gives the grasp Jacobians and
    their rates (each robot's drift is ``Jdot_e qdot``); ``load_mass_body``: the load's
    spatial inertia about its frame origin in its own axes (6, 6), so ``M = X M_body X^T``
    with ``X = diag(R, R)``; the load's bias ``N xdot + G_l = Y_o(R, xdot, xdot, 0) P_o``
    (Eq. 18).

    Returns False if a robot's ``J_i J_i^T`` has an eigenvalue at or below
    ``singular_bound`` (assumption A4, the controller's test) or a factorisation fails (a
    pivot below 1e-13 of its matrix's largest diagonal entry, as
    :func:`~coopadapt.kernels.linalg.cholesky_solve` decides; NaN fails it too).
    """
    n = bias.size
    m = rows.size
    k = starts.size - 1
    low_d, w_t, low_m, b, low_s, r_c, bias_out, load_bias, pose = _views(work, n, m, k)
    jac6 = np.empty((6, n))
    jacdot6 = np.empty((6, n))
    frame_jacobian_rates(
        joint_jacobians, joint_jacobian_rates, supports, starts, grasps, qdot, jac6, jacdot6
    )
    a0, b0 = starts[0], starts[1]
    position, rotation, twist6, offsets = load_state(
        grasps[0], load_to_grasp0, grasp_points, matvec(jac6[:, a0:b0], qdot[a0:b0])
    )
    gram_i = np.empty((m, m))
    drift6 = np.empty(6)
    c6 = np.zeros(6)  # the grasp point's acceleration from the rotation of r_i
    for i in range(k):
        a, e = starts[i], starts[i + 1]
        for r in range(m):  # assumption A4 on J_i (m, n_i), task rows
            for c in range(r, m):
                s = 0.0
                for j in range(a, e):
                    s += jac6[rows[r], j] * jac6[rows[c], j]
                gram_i[r, c] = s
                gram_i[c, r] = s
        if not cholesky_into(gram_i, gram_i, singular_bound, 0.0):
            return False
        block = low_d[a:e, a:e]
        scale = 0.0
        for j in range(a, e):
            scale = max(scale, abs(mass_upper[j, j]))
        # D_i's lower triangle is the transpose of the upper one Pinocchio fills
        if not cholesky_into(mass_upper[a:e, a:e].T, block, 0.0, 1e-13 * scale):
            return False
        w_i = w_t[a:e]  # W_i = L_i^-1 J_i^T, (n_i, m)
        for j in range(e - a):
            for c in range(m):
                w_i[j, c] = jac6[rows[c], a + j]
        forward_substitute(block, w_i)
        for r in range(m):  # S_ii = W_i^T W_i
            for c in range(r, m):
                s = 0.0
                for j in range(e - a):
                    s += w_i[j, r] * w_i[j, c]
                low_s[i * m + r, i * m + c] = s
                low_s[i * m + c, i * m + r] = s
        for r in range(6):  # Jdot_e qdot
            s = 0.0
            for j in range(a, e):
                s += jacdot6[r, j] * qdot[j]
            drift6[r] = s
        c6[:3] = cross3(twist6[3:], cross3(twist6[3:], offsets[i]))
        for j in range(m):
            r_c[i * m + j] = c6[rows[j]] - drift6[rows[j]]
        for j in range(k):  # the off-diagonal robot blocks start from zero
            if j != i:
                for r in range(m):
                    for c in range(m):
                        low_s[i * m + r, j * m + c] = 0.0
    # the load: M = X M_body X^T and its bias, task rows
    load_mass6 = np.empty((6, 6))
    for r in range(6):
        for c in range(6):
            s = 0.0
            rr, cc = r // 3, c // 3  # X's block of the row and of the column
            for p in range(3):
                xp = rotation[r - 3 * rr, p]
                for t in range(3):
                    s += xp * load_mass_body[3 * rr + p, 3 * cc + t] * rotation[c - 3 * cc, t]
            load_mass6[r, c] = s
    load_bias6 = matvec(load_regressor6(rotation, twist6, twist6, np.zeros(6), gravity),
                        load_parameters)  # fmt: skip
    load_mass = np.empty((m, m))
    scale = 0.0
    for r in range(m):
        load_bias[r] = load_bias6[rows[r]]
        for c in range(m):
            load_mass[r, c] = load_mass6[rows[r], rows[c]]
        scale = max(scale, abs(load_mass[r, r]))
    if not cholesky_into(load_mass, low_m, 0.0, 1e-13 * scale):
        return False
    full = grasp_matrix6(offsets)  # G, (6, 6k); B = L_M^-1 G on the task rows and columns
    for r in range(m):
        for c in range(m * k):
            b[r, c] = full[rows[r], task_columns[c]]
    forward_substitute(low_m, b)
    mk = m * k
    scale = 0.0
    for r in range(mk):  # S += B^T B
        for c in range(r, mk):
            s = 0.0
            for t in range(m):
                s += b[t, r] * b[t, c]
            low_s[r, c] += s
            if c != r:
                low_s[c, r] = low_s[r, c]
        scale = max(scale, abs(low_s[r, r]))
    if not cholesky_into(low_s, low_s, 0.0, 1e-13 * scale):
        return False
    bias_out[:] = bias
    pose[:3] = position
    for r in range(3):
        for c in range(3):
            pose[3 + 3 * r + c] = rotation[r, c]
    for j in range(m):
        pose[12 + j] = twist6[rows[j]]
    return True


@njit(cache=True)
def chain_resolve(rows, starts, work, tau, load_wrench6, out):
    """The solve under ``tau`` with the factors of :func:`chain_factor`, into ``out``.

    ``load_wrench6``: an external wrench on the load (6,), world axes, about its origin.
    ``out``: ``[qdd (n), xdd (m), F_e (m k)]``; returns False if qdd is not finite.
    """
    m = rows.size
    k = starts.size - 1
    n = tau.size
    mk = m * k
    low_d, w_t, low_m, b, low_s, r_c, bias, load_bias, _ = _views(work, n, m, k)
    y = np.empty(n)  # L^-1 r_r
    for j in range(n):
        y[j] = tau[j] - bias[j]
    z = np.empty(m)  # L_M^-1 r_o
    for r in range(m):
        z[r] = load_wrench6[rows[r]] - load_bias[r]
    _forward1(low_m, z)
    wrenches = out[n + m : n + m + mk]
    for i in range(k):
        a, e = starts[i], starts[i + 1]
        _forward1(low_d[a:e, a:e], y[a:e])
        for c in range(m):
            s = 0.0
            for j in range(a, e):
                s += w_t[j, c] * y[j]
            wrenches[i * m + c] = s
    for c in range(mk):
        s = 0.0
        for t in range(m):
            s += b[t, c] * z[t]
        wrenches[c] -= s + r_c[c]
    _forward1(low_s, wrenches)
    _back1(low_s, wrenches)
    qdd = out[:n]
    for i in range(k):
        a, e = starts[i], starts[i + 1]
        for j in range(a, e):
            s = y[j]
            for c in range(m):
                s -= w_t[j, c] * wrenches[i * m + c]
            qdd[j] = s
        _back1(low_d[a:e, a:e], qdd[a:e])
    xdd = out[n : n + m]
    for r in range(m):
        s = z[r]
        for c in range(mk):
            s += b[r, c] * wrenches[c]
        xdd[r] = s
    _back1(low_m, xdd)
    return np.isfinite(qdd.sum())
