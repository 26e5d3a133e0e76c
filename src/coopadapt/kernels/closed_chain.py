"""The closed chain's forward dynamics and grasp projection, compiled.

The KKT system of :mod:`coopadapt.plant.dynamics` (unknowns qdd, xdd, F_e)

    D qdd + J^T F = tau - h,    M xdd - G F = w_ext - b_o,    J qdd - G^T xdd = c - Jdot qdot

is solved through the Schur complement of the wrenches: with ``r_r = tau - h``,
``r_o = w_ext - b_o`` and ``r_c = c - Jdot qdot``,

    (J D^-1 J^T + G^T M^-1 G) F = J D^-1 r_r - G^T M^-1 r_o - r_c,
    qdd = D^-1 (r_r - J^T F),   xdd = M^-1 (G F + r_o).

The Schur matrix is symmetric positive definite when the stacked grasp Jacobian has full row
rank; since each grasp block of G is invertible it can stay definite with one robot
singular, so each robot's Jacobian is tested first against assumption A4 (``sigma_min(J_i)
> threshold``, as ``lambda_min(J_i J_i^T) > threshold^2``), the same test as the
controller's and the grasp projection's.

Array conventions as in :mod:`coopadapt.kernels.control`: robot i owns the joint columns
``starts[i]:starts[i + 1]``; ``jac6`` (6, n) holds the world-aligned grasp Jacobians; ``rows``
are the task rows and ``task_columns`` the task rows of every grasp in a 6k-vector.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.geometry import (
    cross3,
    frame_jacobians,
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
from coopadapt.kernels.so3 import log3

__all__ = [
    "load_state_into",
    "kkt_solve",
    "grasp_errors",
    "position_steps",
    "velocity_mismatches",
    "velocity_steps",
    "closure_check",
    "closure_errors",
]


@njit(cache=True)
def kkt_solve(starts, mass_matrix, bias, jacobian, drift, load_mass, load_bias, grasp,
              rotation_drift, tau, load_wrench, singular_bound):  # fmt: skip
    """``(qdd, xdd, F_e, ok)`` of the KKT system above (task rows; ``ok`` False if singular).

    ``ok`` is False too when a robot's ``J_i J_i^T`` has an eigenvalue at or below
    ``singular_bound`` (assumption A4, the same test as the controller's): the chain could
    be solved through one robot's singularity, but the model is taken to fail there.

    ``mass_matrix`` D (n, n) symmetric block-diagonal and ``jacobian`` the block-diagonal
    J_e (m k, n), robot i's blocks at joints ``starts[i]:starts[i + 1]``; ``load_mass`` M
    (m, m), ``grasp`` G (m, m k); ``load_wrench`` an external wrench on the load (m,). The
    robots' part of the Schur matrix, ``J D^-1 J^T``, is block-diagonal and built per robot.
    """
    n = bias.size
    mk = drift.size
    m = load_bias.size
    k = starts.size - 1
    r_r = tau - bias
    r_o = load_wrench - load_bias
    schur = np.zeros((mk, mk))
    rhs = np.empty(mk)
    solved = np.empty((n, 1 + m))  # robot i's rows: D_i^-1 [r_i, J_i^T], (n_i, 1 + m)
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        rows_i = slice(i * m, (i + 1) * m)
        jac_i = np.ascontiguousarray(jacobian[rows_i, a:b])  # (m, n_i)
        if not eigenvalues_above(gram(jac_i), singular_bound):
            return np.zeros(n), np.zeros(m), np.zeros(mk), False
        rhs_i = np.empty((b - a, 1 + m))
        rhs_i[:, 0] = r_r[a:b]
        rhs_i[:, 1:] = jac_i.T
        x_i, ok = cholesky_solve(np.ascontiguousarray(mass_matrix[a:b, a:b]), rhs_i)
        if not ok:
            return np.zeros(n), np.zeros(m), np.zeros(mk), False
        solved[a:b] = x_i
        jx = matmul(jac_i, x_i)  # [J D^-1 r, J D^-1 J^T], (m, 1 + m)
        for r in range(m):
            rhs[i * m + r] = jx[r, 0] - (rotation_drift[i * m + r] - drift[i * m + r])
            for c in range(m):
                schur[i * m + r, i * m + c] = jx[r, 1 + c]
    rhs_m = np.empty((m, 1 + mk))  # M^-1 [r_o, G]
    rhs_m[:, 0] = r_o
    rhs_m[:, 1:] = grasp
    m_inv, ok_m = cholesky_solve(load_mass, rhs_m)
    if not ok_m:
        return np.zeros(n), np.zeros(m), np.zeros(mk), False
    gm = matmul_tn(grasp, m_inv)  # [G^T M^-1 r_o, G^T M^-1 G], (m k, 1 + m k)
    for r in range(mk):
        rhs[r] -= gm[r, 0]
        for c in range(mk):
            schur[r, c] += gm[r, 1 + c]
    sol, ok = cholesky_solve(schur, rhs.reshape(mk, 1))
    if not ok:
        return np.zeros(n), np.zeros(m), np.zeros(mk), False
    wrenches = sol[:, 0]
    qdd = np.empty(n)
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        for j in range(a, b):
            acc = solved[j, 0]
            for c in range(m):
                acc -= solved[j, 1 + c] * wrenches[i * m + c]
            qdd[j] = acc
    xdd = m_inv[:, 0] + matvec(np.ascontiguousarray(m_inv[:, 1:]), wrenches)
    return qdd, xdd, wrenches, True


@njit(cache=True)
def load_state(grasp0, load_to_grasp0, grasp_points, grasp_twist0):
    """Load pose and twist from robot 0's grasp: ``(p (3,), R (3, 3), twist (6,), r (k, 3))``.

    As new arrays; :func:`load_state_into` has the formulas.
    """
    position, rotation = np.empty(3), np.empty((3, 3))
    twist, offsets = np.empty(6), np.empty((grasp_points.shape[1], 3))
    load_state_into(grasp0, load_to_grasp0, grasp_points, grasp_twist0, position, rotation,
                    twist, offsets)  # fmt: skip
    return position, rotation, twist, offsets


@njit(cache=True)
def load_state_into(
    grasp0, load_to_grasp0, grasp_points, grasp_twist0, position, rotation, twist, offsets
):
    """Load pose and twist from robot 0's grasp, into the four arrays given.

    ``position`` (3,), ``rotation`` (3, 3), ``twist`` (6,), ``offsets`` (k, 3).
    ``grasp0`` and ``load_to_grasp0`` are 4x4 homogeneous placements (``X_load = X_grasp0
    X_load_to_grasp0``); the load twist is ``T_0^-T`` of the grasp twist ``J_e0 qdot_0``;
    ``offsets`` are the grasp offsets ``r_i = R p_i`` (world).
    """
    for i in range(3):
        position[i] = grasp0[i, 3]
        for j in range(3):
            rotation[i, j] = (
                grasp0[i, 0] * load_to_grasp0[0, j]
                + grasp0[i, 1] * load_to_grasp0[1, j]
                + grasp0[i, 2] * load_to_grasp0[2, j]
            )
            position[i] += grasp0[i, j] * load_to_grasp0[j, 3]
    for i in range(grasp_points.shape[1]):
        for r in range(3):  # matvec3(rotation, p_i)
            offsets[i, r] = (
                rotation[r, 0] * grasp_points[0, i]
                + rotation[r, 1] * grasp_points[1, i]
                + rotation[r, 2] * grasp_points[2, i]
            )
    wx, wy, wz = grasp_twist0[3], grasp_twist0[4], grasp_twist0[5]
    ox, oy, oz = offsets[0, 0], offsets[0, 1], offsets[0, 2]
    twist[0] = grasp_twist0[0] - (wy * oz - wz * oy)  # v_grasp0 - w x r_0
    twist[1] = grasp_twist0[1] - (wz * ox - wx * oz)
    twist[2] = grasp_twist0[2] - (wx * oy - wy * ox)
    twist[3], twist[4], twist[5] = wx, wy, wz


@njit(cache=True)
def grasp_errors(rows, grasps, load_to_grasp0, grasp_to_load):
    """Task-row pose errors ``[p_target - p; log(R_target R^T)]`` of every grasp, (k, m).

    ``grasps`` (k, 4, 4) are the grasp frames' world placements; robot 0's defines the load
    (``X_load = X_grasp0 X_load_to_grasp0``) and grasp i's target is ``X_load
    X_grasp_to_load[i]`` (k, 4, 4); the first row (robot 0's) is zero by construction.
    """
    k = grasps.shape[0]
    m = rows.size
    load = matmul(grasps[0], load_to_grasp0)
    out = np.zeros((k, m))
    for i in range(1, k):
        target = matmul(load, grasp_to_load[i])
        err = np.empty(6)
        current = grasps[i]
        rel = np.empty((3, 3))  # R_target R^T
        for r in range(3):
            err[r] = target[r, 3] - current[r, 3]
            for c in range(3):
                rel[r, c] = (
                    target[r, 0] * current[c, 0]
                    + target[r, 1] * current[c, 1]
                    + target[r, 2] * current[c, 2]
                )
        err[3:] = log3(rel)[0]
        for j in range(m):
            out[i, j] = err[rows[j]]
    return out


@njit(cache=True)
def _min_norm_step(jac, residual, singular_bound):
    """``(J^T (J J^T)^-1 r, ok)``: the smallest joint change that removes the residual.

    ``ok`` is False where ``J J^T`` has an eigenvalue at or below ``singular_bound`` (A4).
    """
    m = residual.size
    gram_jac = gram(jac)
    lam, ok = cholesky_solve(gram_jac, residual.reshape(m, 1))
    ok = ok and eigenvalues_above(gram_jac, singular_bound)
    return matvec_t(jac, lam[:, 0]), ok


@njit(cache=True)
def position_steps(rows, starts, jac6, errors, tolerance, singular_bound):
    """Gauss-Newton steps ``dq_i = J_i^+ e_i`` where a grasp error exceeds the tolerance.

    ``tolerance`` is in m and rad (task rows). Returns ``(dq (n,), moved (k,) bool, ok)``;
    ``ok`` is False if a robot to move is singular (``singular_bound``: :func:`_min_norm_step`).
    """
    k = starts.size - 1
    n = jac6.shape[1]
    dq = np.zeros(n)
    moved = np.zeros(k, dtype=np.bool_)
    for i in range(1, k):
        if np.abs(errors[i]).max() <= tolerance:
            continue
        a, b = starts[i], starts[i + 1]
        step, ok = _min_norm_step(restrict_rows(jac6[:, a:b], rows), errors[i], singular_bound)
        if not ok:
            return dq, moved, False
        dq[a:b] = step
        moved[i] = True
    return dq, moved, True


@njit(cache=True)
def velocity_mismatches(rows, starts, qdot, jac6, grasp0, load_to_grasp0, grasp_points):
    """``T_i^T xdot - J_i qdot_i`` per robot (task rows, m/s and rad/s), (k, m).

    xdot is the load twist that robot 0 gives, so row 0 is zero by construction.
    """
    k = starts.size - 1
    m = rows.size
    a0, b0 = starts[0], starts[1]
    _, _, twist, offsets = load_state(
        grasp0, load_to_grasp0, grasp_points, matvec(jac6[:, a0:b0], qdot[a0:b0])
    )
    w = twist[3:]
    out = np.zeros((k, m))
    grasp_twist = np.empty(6)  # T_i^T xdot: the grasp point's twist
    for i in range(1, k):
        a, b = starts[i], starts[i + 1]
        grasp_twist[:3] = twist[:3] + cross3(w, offsets[i])
        grasp_twist[3:] = w
        moving = matvec(restrict_rows(jac6[:, a:b], rows), qdot[a:b])
        for j in range(m):
            out[i, j] = grasp_twist[rows[j]] - moving[j]
    return out


@njit(cache=True)
def velocity_steps(
    rows, starts, qdot, jac6, grasp0, load_to_grasp0, grasp_points, tolerance, singular_bound
):
    """Minimum-norm velocity corrections ``J_i^+ (T_i^T xdot - J_i qdot_i)``, robots 1..k-1.

    Only where a mismatch exceeds ``tolerance``. Returns ``(dqdot (n,), ok)``.
    """
    k = starts.size - 1
    mismatch = velocity_mismatches(rows, starts, qdot, jac6, grasp0, load_to_grasp0, grasp_points)
    dqdot = np.zeros(qdot.size)
    for i in range(1, k):
        if np.abs(mismatch[i]).max() > tolerance:
            a, b = starts[i], starts[i + 1]
            step, ok = _min_norm_step(
                restrict_rows(jac6[:, a:b], rows), mismatch[i], singular_bound
            )
            if not ok:
                return dqdot, False
            dqdot[a:b] = step
    return dqdot, True


@njit(cache=True)
def closure_check(
    rows,
    starts,
    supports,
    qdot,
    joint_jacobians,
    grasps,
    load_to_grasp0,
    grasp_to_load,
    grasp_points,
):
    """The largest grasp pose error (m, rad) and grasp velocity mismatch (m/s, rad/s).

    The task-row errors that :func:`grasp_errors` and :func:`velocity_mismatches` give and
    :func:`position_steps` and :func:`velocity_steps` correct; the Jacobians come from
    Pinocchio's ``data.J`` as in :func:`coopadapt.kernels.kkt_factors.chain_factor`.
    """
    jac6 = np.empty((6, qdot.size))
    frame_jacobians(joint_jacobians, supports, starts, grasps, jac6)
    return closure_errors(rows, starts, qdot, jac6, grasps, load_to_grasp0, grasp_to_load,
                          grasp_points)  # fmt: skip


@njit(cache=True)
def closure_errors(rows, starts, qdot, jac6, grasps, load_to_grasp0, grasp_to_load, grasp_points):
    """:func:`closure_check` from the grasp Jacobians ``jac6`` (6, n), world-aligned, given."""
    pose_error = np.abs(grasp_errors(rows, grasps, load_to_grasp0, grasp_to_load)).max()
    mismatch = velocity_mismatches(
        rows, starts, qdot, jac6, grasps[0], load_to_grasp0, grasp_points
    )
    return pose_error, np.abs(mismatch).max()
