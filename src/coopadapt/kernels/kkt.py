"""The KKT solve of the closed chain, in two halves: the factors of a state, then a torque.

The system of :mod:`coopadapt.kernels.closed_chain` (unknowns qdd, xdd, F_e) is solved by
the Schur complement of the wrenches. Everything but ``r_r = tau - h`` depends on the state
alone: the Cholesky factors of each robot's D_i, ``D_i^-1 J_i^T``, ``M^-1 [r_o, G]`` and the
Schur matrix's factor. :func:`kkt_factor` computes them, :func:`kkt_resolve` finishes the
solve for one torque; :func:`kkt_solve` is the two in a row. Two torques at one state (the
sensors' sample under the torque held so far, then RK4's first stage under the new one)
share the factors: the second solve is a few substitutions, and gives the same numbers as a
whole solve, bit for bit (each column of a Cholesky substitution is computed on its own).

Conventions as in :mod:`coopadapt.kernels.closed_chain`: robot i owns the joints
``starts[i]:starts[i + 1]`` and the task rows ``i m:(i + 1) m`` of the grasp Jacobian.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.linalg import (
    cholesky_factor,
    cholesky_solve,
    cholesky_substitute,
    eigenvalues_above,
    gram,
    matmul,
    matmul_tn,
    matvec,
)

__all__ = ["kkt_factor", "kkt_resolve", "kkt_solve", "factor_size", "factor_views"]


@njit(cache=True)
def factor_size(n, m, k):
    """The length of the flat array that holds the factors of one state (see factor_views)."""
    mk = m * k
    return n * n + n * m + mk * n + n + 2 * mk + mk * mk + m * (1 + mk) + 12 + m


@njit(cache=True)
def factor_views(work, n, m, k):
    """Views into ``work`` (:func:`factor_size`) for the factors of one state.

    ``(low_d (n, n), solved_j (n, m), jacobian (m k, n), bias (n,), drift_rhs (m k,),
    load_rhs (m k,), low_s (m k, m k), m_inv (m, 1 + m k), tail (12 + m,))``: robot i's
    Cholesky factor of D_i at ``low_d[a:b, a:b]`` and ``D_i^-1 J_i^T`` at ``solved_j[a:b]``;
    the grasp Jacobian J_e and the bias ``C qdot + G``; ``c - Jdot qdot`` and ``G^T M^-1
    r_o``, which enter the Schur system's right side; its factor; ``M^-1 [r_o, G]``; the
    load's position, rotation and twist (task rows) of the state, for the caller.
    """
    mk = m * k
    sizes = (n * n, n * m, mk * n, n, mk, mk, mk * mk, m * (1 + mk), 12 + m)
    ends = np.cumsum(np.array(sizes))
    starts = ends - np.array(sizes)
    low_d = work[starts[0] : ends[0]].reshape((n, n))
    solved_j = work[starts[1] : ends[1]].reshape((n, m))
    jacobian = work[starts[2] : ends[2]].reshape((mk, n))
    bias = work[starts[3] : ends[3]]
    drift_rhs = work[starts[4] : ends[4]]
    load_rhs = work[starts[5] : ends[5]]
    low_s = work[starts[6] : ends[6]].reshape((mk, mk))
    m_inv = work[starts[7] : ends[7]].reshape((m, 1 + mk))
    tail = work[starts[8] : ends[8]]
    return low_d, solved_j, jacobian, bias, drift_rhs, load_rhs, low_s, m_inv, tail


@njit(cache=True)
def kkt_factor(starts, mass_matrix, bias, jacobian, drift, load_mass, load_bias, grasp,
               rotation_drift, load_wrench, singular_bound, work):  # fmt: skip
    """The torque-free half of :func:`kkt_solve`, written into ``work``; False if singular.

    Arguments as :func:`kkt_solve`'s (without tau); ``work`` (:func:`factor_size`) receives
    the factors (:func:`factor_views`) but the tail.
    """
    n = bias.size
    mk = drift.size
    m = load_bias.size
    k = starts.size - 1
    low_d, solved_j, jac_out, bias_out, drift_rhs, load_rhs, low_s, m_inv, _ = factor_views(
        work, n, m, k
    )
    jac_out[:] = jacobian
    bias_out[:] = bias
    schur = np.zeros((mk, mk))
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        rows_i = slice(i * m, (i + 1) * m)
        jac_i = np.ascontiguousarray(jacobian[rows_i, a:b])  # (m, n_i)
        if not eigenvalues_above(gram(jac_i), singular_bound):
            return False
        low_i, ok = cholesky_factor(np.ascontiguousarray(mass_matrix[a:b, a:b]))
        if not ok:
            return False
        low_d[a:b, a:b] = low_i
        x_i = cholesky_substitute(low_i, np.ascontiguousarray(jac_i.T))  # D_i^-1 J_i^T
        solved_j[a:b] = x_i
        jx = matmul(jac_i, x_i)  # J D^-1 J^T, (m, m)
        for r in range(m):
            drift_rhs[i * m + r] = rotation_drift[i * m + r] - drift[i * m + r]
            for c in range(m):
                schur[i * m + r, i * m + c] = jx[r, c]
    rhs_m = np.empty((m, 1 + mk))  # M^-1 [r_o, G]
    rhs_m[:, 0] = load_wrench - load_bias
    rhs_m[:, 1:] = grasp
    solved_m, ok_m = cholesky_solve(load_mass, rhs_m)
    if not ok_m:
        return False
    m_inv[:] = solved_m
    gm = matmul_tn(grasp, solved_m)  # [G^T M^-1 r_o, G^T M^-1 G], (m k, 1 + m k)
    for r in range(mk):
        load_rhs[r] = gm[r, 0]
        for c in range(mk):
            schur[r, c] += gm[r, 1 + c]
    low, ok = cholesky_factor(schur)
    low_s[:] = low
    return ok


@njit(cache=True)
def kkt_resolve(starts, tau, work, m, k):
    """``(qdd, xdd, F_e)`` for joint torques ``tau`` from the factors of :func:`kkt_factor`."""
    n = tau.size
    mk = m * k
    low_d, solved_j, jacobian, bias, drift_rhs, load_rhs, low_s, m_inv, _ = factor_views(
        work, n, m, k
    )
    r_r = tau - bias
    rhs = np.empty(mk)
    solved0 = np.empty(n)  # D^-1 r_r
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        x0 = cholesky_substitute(
            np.ascontiguousarray(low_d[a:b, a:b]), np.ascontiguousarray(r_r[a:b]).reshape(b - a, 1)
        )
        solved0[a:b] = x0[:, 0]
        jx0 = matmul(np.ascontiguousarray(jacobian[i * m : (i + 1) * m, a:b]), x0)  # (m, 1)
        for r in range(m):
            rhs[i * m + r] = jx0[r, 0] - drift_rhs[i * m + r]
    for r in range(mk):
        rhs[r] -= load_rhs[r]
    sol = cholesky_substitute(low_s, rhs.reshape(mk, 1))
    wrenches = sol[:, 0]
    qdd = np.empty(n)
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        for j in range(a, b):
            acc = solved0[j]
            for c in range(m):
                acc -= solved_j[j, c] * wrenches[i * m + c]
            qdd[j] = acc
    xdd = m_inv[:, 0] + matvec(np.ascontiguousarray(m_inv[:, 1:]), wrenches)
    return qdd, xdd, wrenches


@njit(cache=True)
def kkt_solve(starts, mass_matrix, bias, jacobian, drift, load_mass, load_bias, grasp,
              rotation_drift, tau, load_wrench, singular_bound):  # fmt: skip
    """``(qdd, xdd, F_e, ok)`` of the closed chain's KKT system (``ok`` False if singular).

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
    work = np.zeros(factor_size(n, m, k))
    if not kkt_factor(starts, mass_matrix, bias, jacobian, drift, load_mass, load_bias, grasp,
                      rotation_drift, load_wrench, singular_bound, work):  # fmt: skip
        return np.zeros(n), np.zeros(m), np.zeros(mk), False
    qdd, xdd, wrenches = kkt_resolve(starts, tau, work, m, k)
    return qdd, xdd, wrenches, True
