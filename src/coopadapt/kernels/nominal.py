"""The baselines' arithmetic: the nominal closed chain's blocks at one sample.

:func:`chain_blocks` gives each robot's grasp Jacobian, its pseudo-inverse, its null-space
projector and the grasp acceleration drift; :func:`grasp_terms` the grasp matrix, its
pseudo-inverse and the internal wrenches; :func:`load_terms` the load's mass matrix and bias
wrench from its ten parameters. The formulas are those of
:mod:`coopadapt.control.nominal`; the tests check each against Pinocchio, NumPy and
:class:`coopadapt.model.load.RigidLoad`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.geometry import (
    cross3,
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
)

__all__ = ["chain_blocks", "grasp_terms", "load_terms"]


@njit(cache=True)
def chain_blocks(jac6, jacdot6, qdot, starts, rows, offsets, omega, singular_bound):
    """Per-robot blocks of the rigid-grasp rows ``J qdd = G^T xdd + c``.

    ``jac6`` and ``jacdot6`` (6, n) are the world-aligned grasp Jacobians and their rates
    (robot i on columns ``starts[i]:starts[i + 1]``), ``offsets`` (k, 3) the grasp offsets
    r_i (m, world), ``omega`` the load's angular velocity. Returns the block-diagonal
    ``J`` (m k, n), ``J^+ = J^T (J J^T)^-1`` (n, m k), ``P_J = I - J^+ J`` (n, n), the drift
    ``c_i = [w x (w x r_i); 0] - Jdot_i qdot_i`` (m k,) and the index of the first robot
    whose ``J_i J_i^T`` has an eigenvalue at or below ``singular_bound`` (-1 if none).
    """
    m = rows.size
    k = starts.size - 1
    n = qdot.size
    jacobian = np.zeros((m * k, n))
    jacobian_pinv = np.zeros((n, m * k))
    projector = np.zeros((n, n))
    drift = np.empty(m * k)
    singular = -1
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        jac = restrict_rows(jac6[:, a:b], rows)  # (m, n_i)
        jac_dot = restrict_rows(jacdot6[:, a:b], rows)
        gram_jac = gram(jac)
        gram_inv, ok = cholesky_solve(gram_jac, np.eye(m))
        if not (ok and eigenvalues_above(gram_jac, singular_bound)):
            if singular < 0:
                singular = i
            continue
        pinv = matmul_tn(jac, gram_inv)  # (n_i, m)
        proj = -matmul(pinv, jac)
        for j in range(b - a):
            proj[j, j] += 1.0
        centripetal = np.zeros(6)
        centripetal[:3] = cross3(omega, cross3(omega, offsets[i]))
        jd_qdot = matvec(jac_dot, qdot[a:b])
        for r in range(m):
            drift[i * m + r] = centripetal[rows[r]] - jd_qdot[r]
            for c in range(b - a):
                jacobian[i * m + r, a + c] = jac[r, c]
                jacobian_pinv[a + c, i * m + r] = pinv[c, r]
        projector[a:b, a:b] = proj
    return jacobian, jacobian_pinv, projector, drift, singular


@njit(cache=True)
def grasp_terms(offsets, rows, task_columns, rotation, internal_force_load, wrenches, k_f):
    """``G``, ``G^+``, ``F_I = (I - G^+ G) F_e``, ``F_Id`` and ``F_Id + K_f (F_Id - F_I)``.

    ``internal_force_load`` (k, 6) holds the desired internal wrenches in load axes, rotated
    to world axes and projected here; ``wrenches`` the measured F_e (m k,); ``k_f`` (m k,).
    The last output is False when ``G G^T`` is singular.
    """
    k = offsets.shape[0]
    grasp = restrict_rows(grasp_matrix6(offsets), rows)[:, task_columns]  # (m, m k)
    gram_inv_g, ok = cholesky_solve(gram(grasp), grasp)  # (G G^T)^-1 G
    grasp_pinv = np.ascontiguousarray(gram_inv_g.T)  # (m k, m)
    world6 = np.empty(6 * k)
    for i in range(k):
        world6[6 * i : 6 * i + 3] = matvec3(rotation, internal_force_load[i, :3])
        world6[6 * i + 3 : 6 * i + 6] = matvec3(rotation, internal_force_load[i, 3:])
    world = world6[task_columns]
    desired = world - matvec(grasp_pinv, matvec(grasp, world))
    internal = wrenches - matvec(grasp_pinv, matvec(grasp, wrenches))
    command = desired + k_f * (desired - internal)
    return grasp, grasp_pinv, internal, desired, command, ok


@njit(cache=True)
def load_terms(parameters, rotation, twist6, gravity, rows):
    """The load's ``M`` (m, m) and ``N xdot + G_l`` (m,) in task rows, from its 10 parameters.

    From the load regressor (Eq. 18), the single implementation of the load's dynamics:
    ``Y_o(x, xdot, 0, a) P = M a + G_l`` gives M's columns, ``Y_o(x, xdot, xdot, 0) P`` the bias.
    """
    m = rows.size
    zero = np.zeros(6)
    weight = matvec(load_regressor6(rotation, twist6, zero, zero, gravity), parameters)
    mass = np.empty((m, m))
    unit = np.zeros(6)
    for j in range(m):
        unit[:] = 0.0
        unit[rows[j]] = 1.0
        column = matvec(load_regressor6(rotation, twist6, zero, unit, gravity), parameters)
        for r in range(m):
            mass[r, j] = column[rows[r]] - weight[rows[r]]
    full_bias = matvec(load_regressor6(rotation, twist6, twist6, zero, gravity), parameters)
    bias = np.empty(m)
    for r in range(m):
        bias[r] = full_bias[rows[r]]
    return mass, bias
