"""The manipulability cost ``H = -w/2 log det(J J^T)``, its gradient and Hessian-vector product.

One compiled call from the world-frame joint twists of one robot's grasp frame (what
Pinocchio's ``getFrameJacobian(..., WORLD)`` gives): the derivatives of the Jacobian
columns are Lie brackets of those twists, so no further Pinocchio call is needed. The
formulas are those of :class:`coopadapt.control.redundancy.ManipulabilityCost`:

* twists ``xi_j = (v0_j, w_j)`` at the world origin; for joint k a strict ancestor of joint
  j, ``d xi_j / dq_k = ad(xi_k) xi_j`` with ``ad(a) b = (a_w x b_v + a_v x b_w, a_w x b_w)``,
  else 0;
* the grasp Jacobian's columns ``(v0_j + w_j x p, w_j)`` at the grasp point p, whose
  derivative by q_k adds ``w_j x dp/dq_k`` with ``dp/dq_k`` the k-th linear column;
* ``dH/dq_k = -w tr(J^+ dJ/dq_k) = -w <(J J^T)^-1 J, dJ/dq_k>``;
* along ``qdot = v``: ``xidot_j = ad(sum_{i anc j} xi_i v_i) xi_j``, ``d/dt ad(xi_k) xi_j
  = ad(xidot_k) xi_j + ad(xi_k) xidot_j``, ``pdot = J v``, and ``Hess H v = -w [tr(d(J^+)/dt
  dJ/dq_k) + tr(J^+ d/dt dJ/dq_k)]`` with ``d(J^+)/dt = -J^+ Jdot J^+ + P_J Jdot^T (J
  J^T)^-1``, ``Jdot = sum_k dJ/dq_k v_k``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.linalg import _cholesky_lower, cholesky_solve, gram, matmul, matmul_tn

__all__ = ["manipulability_into"]


@njit(cache=True)
def _bracket_into(out, a, b):
    """``out = ad(a) b = (a_w x b_v + a_v x b_w, a_w x b_w)`` for twists ``(v, w)`` (6,)."""
    av0, av1, av2, aw0, aw1, aw2 = a[0], a[1], a[2], a[3], a[4], a[5]
    bv0, bv1, bv2, bw0, bw1, bw2 = b[0], b[1], b[2], b[3], b[4], b[5]
    out[0] = aw1 * bv2 - aw2 * bv1 + av1 * bw2 - av2 * bw1
    out[1] = aw2 * bv0 - aw0 * bv2 + av2 * bw0 - av0 * bw2
    out[2] = aw0 * bv1 - aw1 * bv0 + av0 * bw1 - av1 * bw0
    out[3] = aw1 * bw2 - aw2 * bw1
    out[4] = aw2 * bw0 - aw0 * bw2
    out[5] = aw0 * bw1 - aw1 * bw0


@njit(cache=True)
def _add_cross(out, a, b):
    """``out[:3] += a x b`` for 3-vectors."""
    out[0] += a[1] * b[2] - a[2] * b[1]
    out[1] += a[2] * b[0] - a[0] * b[2]
    out[2] += a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _point_rows_into(out, d_twist, point, w_j, lin_k):
    """``out = (dv0 + dw x p + w_j x lin_k, dw)``: a Jacobian column's derivative (6,)."""
    for r in range(6):
        out[r] = d_twist[r]
    _add_cross(out, d_twist[3:], point)
    _add_cross(out, w_j, lin_k)


@njit(cache=True)
def manipulability_into(spatial, point, ancestor, rows, v, has_v, weight, gradient, hessian_v):
    """H, writing grad H into ``gradient`` (n,) and Hess H v into ``hessian_v`` (n,).

    ``spatial`` (6, n): world-frame twists of the joints supporting the grasp frame (zero
    columns elsewhere); ``point`` (3,): the grasp point (m, world); ``ancestor`` (n, n)
    bool: ``[k, j]`` when q_k moves joint j's axis; ``rows`` (m,): the task rows;
    ``hessian_v`` is zeroed when ``has_v`` is False. Where ``J J^T`` is singular to within
    round-off H is inf and the outputs NaN.
    """
    n = spatial.shape[1]
    m = rows.size
    xi = np.empty((n, 6))  # the twists, one a row
    lin = np.empty((n, 3))  # the point-velocity columns v0_j + w_j x p, one a row
    for j in range(n):
        for r in range(6):
            xi[j, r] = spatial[r, j]
        for r in range(3):
            lin[j, r] = xi[j, r]
        _add_cross(lin[j], xi[j, 3:], point)
    jac = np.empty((m, n))  # the task rows of the grasp Jacobian
    for a in range(m):
        row = rows[a]
        for j in range(n):
            jac[a, j] = lin[j, row] if row < 3 else xi[j, row]
    d_twist = np.zeros((n, n, 6))  # [k, j]: d xi_j / d q_k
    d_jac = np.empty((n, m, n))  # [k]: dJ / d q_k, task rows
    column = np.empty(6)
    for k in range(n):
        for j in range(n):
            if ancestor[k, j]:
                _bracket_into(d_twist[k, j], xi[k], xi[j])
            _point_rows_into(column, d_twist[k, j], point, xi[j, 3:], lin[k])
            for a in range(m):
                d_jac[k, a, j] = column[rows[a]]
    gram_jj = gram(jac)  # (m, m)
    solved, ok = cholesky_solve(gram_jj, jac)  # (J J^T)^-1 J, (m, n)
    if not ok:
        gradient[:] = np.nan
        hessian_v[:] = np.nan if has_v else 0.0
        return np.inf
    log_det = 0.0  # log det(J J^T) from the Cholesky factor's pivots
    low, _ = _cholesky_lower(gram_jj, 0.0, 0.0)
    for a in range(m):
        log_det += 2.0 * np.log(low[a, a])
    for k in range(n):
        s = 0.0
        for a in range(m):
            for j in range(n):
                s += solved[a, j] * d_jac[k, a, j]
        gradient[k] = -weight * s
    if not has_v:
        hessian_v[:] = 0.0
        return -0.5 * weight * log_det
    jac_dot = np.zeros((m, n))
    for k in range(n):
        for a in range(m):
            for j in range(n):
                jac_dot[a, j] += d_jac[k, a, j] * v[k]
    # d(J^+)/dt^T = -(J^+)^T Jdot^T (J^+)^T + G^-1 Jdot P_J, with (J^+)^T = G^-1 J = solved
    gram_inv_jac_dot, _ = cholesky_solve(gram_jj, jac_dot)  # G^-1 Jdot, (m, n)
    proj = -matmul_tn(jac, solved)  # P_J = I - J^+ J, (n, n)
    for i in range(n):
        proj[i, i] += 1.0
    inner = matmul(jac_dot, solved.T)  # Jdot J^+, (m, m)
    pinv_dot_t = -matmul(inner.T, solved) + matmul(gram_inv_jac_dot, proj)  # (m, n)
    # the twists' rates along v, and the grasp point's
    xi_dot = np.empty((n, 6))
    parent = np.empty(6)  # the spatial velocity of joint j's parent
    for j in range(n):
        parent[:] = 0.0
        for i in range(n):
            if ancestor[i, j]:
                for r in range(6):
                    parent[r] += xi[i, r] * v[i]
        _bracket_into(xi_dot[j], parent, xi[j])
    p_dot = np.zeros(3)
    for j in range(n):
        for r in range(3):
            p_dot[r] += lin[j, r] * v[j]
    lin_dot = np.empty((n, 3))
    for k in range(n):
        for r in range(3):
            lin_dot[k, r] = xi_dot[k, r]
        _add_cross(lin_dot[k], xi_dot[k, 3:], point)
        _add_cross(lin_dot[k], xi[k, 3:], p_dot)
    rate = np.empty(6)  # d/dt of column j of dJ/dq_k, all six rows
    other = np.empty(6)
    for k in range(n):
        s = 0.0
        for j in range(n):
            rate[:] = 0.0
            if ancestor[k, j]:
                _bracket_into(rate, xi_dot[k], xi[j])
                _bracket_into(other, xi[k], xi_dot[j])
                for r in range(6):
                    rate[r] += other[r]
                _add_cross(rate, rate[3:], point)  # reads rows 3-5, writes rows 0-2
                _add_cross(rate, d_twist[k, j, 3:], p_dot)
            _add_cross(rate, xi_dot[j, 3:], lin[k])
            _add_cross(rate, xi[j, 3:], lin_dot[k])
            for a in range(m):
                s += pinv_dot_t[a, j] * d_jac[k, a, j] + solved[a, j] * rate[rows[a]]
        hessian_v[k] = -weight * s
    return -0.5 * weight * log_det
