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

with ``r_r = tau - h``, ``r_o = w_ext - b_o``, ``r_c = c - Jdot qdot``. For a spatial task
(all six rows) the load needs no factorisation: ``M^-1 = X M_body^-1 X^T``, with ``X =
diag(R, R)`` and ``M_body^-1`` a constant of the chain, so the work array keeps ``M^-1`` where
``L_M`` would be and ``M^-1 G`` where B would be, and

    S = blockdiag(W_i^T W_i) + G^T (M^-1 G),    S F = W^T L^-1 r_r - (M^-1 G)^T r_o - r_c,
    xdd = M^-1 r_o + (M^-1 G) F,

the same solution with some 0.9 us less a factorisation (:func:`_spatial_load_coupling`;
a task on fewer rows restricts M to them, whose inverse is not the restriction of M^-1, and
keeps ``L_M``). Everything but the
torque and the external wrench is a function of the state (q, qdot), so
:func:`chain_factor` computes it once per state into a work array and
:func:`chain_resolve` solves for one torque with substitutions only: the sensors' sample
(under the torque held so far) and RK4's first stage (under the new torque) share one
factorisation. A whole solve is the two in turn, so a shared factorisation gives the same
numbers bit for bit.

The factors live in a 2-D work array, and what is fixed for a chain travels packed in two
arrays made once, so that a call passes few arguments: their layouts are in
:mod:`coopadapt.kernels.kkt_layout`. :func:`chain_solve` is the two kernels in one call,
for a state solved once.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.closed_chain import closure_check, closure_errors, load_state_into
from coopadapt.kernels.geometry import (
    frame_bias_acceleration,
    frame_jacobians,
    frame_placement,
    grasp_matrix6_into,
    load_bias6_into,
)
from coopadapt.kernels.kkt_layout import constant_views, index_views, work_views
from coopadapt.kernels.linalg import cholesky_into, forward_substitute, matvec_into

__all__ = [
    "chain_grasps",
    "chain_closure",
    "chain_factored_closure",
    "chain_factor",
    "robots_regular",
    "chain_resolve",
    "chain_solve",
]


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
def _spatial_load_coupling(rotation, inverse_body, offsets, minv, minv_g, low_s):
    """A spatial task's load terms: ``M^-1`` (6, 6) and ``M^-1 G`` (6, 6k), ``S += G^T M^-1 G``.

    ``M^-1 = X M_body^-1 X^T`` (X = diag(R, R)) from ``inverse_body``, the constant inverse
    in the load's axes, into ``minv``; with ``G_i = [[I, 0], [S(r_i), I]]`` (the ``offsets``
    r_i), ``M^-1 G_i = [M^-1[:, :3] + M^-1[:, 3:] S(r_i), M^-1[:, 3:]]`` into ``minv_g``
    (each row's ``x S(r) = x x r``), and ``G_i^T Y = [Y_top - r_i x Y_bottom; Y_bottom]``
    column by column for S's upper triangle, mirrored.
    """
    for a in range(2):  # the blocks (0, 0), (0, 1), (1, 1): R A_ab R^T; (1, 0) mirrored
        for bb in range(a, 2):
            for r in range(3):
                for c in range(3):
                    s = 0.0
                    for p in range(3):
                        rp = rotation[r, p]
                        for t in range(3):
                            s += rp * inverse_body[3 * a + p, 3 * bb + t] * rotation[c, t]
                    minv[3 * a + r, 3 * bb + c] = s
    for r in range(3):
        for c in range(3):
            minv[3 + c, r] = minv[r, 3 + c]
    for r in range(3):  # the diagonal blocks' lower triangles, mirrored
        for c in range(r):
            minv[r, c] = minv[c, r]
            minv[3 + r, 3 + c] = minv[3 + c, 3 + r]
    k = offsets.shape[0]
    for i in range(k):
        rx, ry, rz = offsets[i, 0], offsets[i, 1], offsets[i, 2]
        o = 6 * i
        for row in range(6):
            x0, x1, x2 = minv[row, 3], minv[row, 4], minv[row, 5]
            minv_g[row, o] = minv[row, 0] + x1 * rz - x2 * ry
            minv_g[row, o + 1] = minv[row, 1] + x2 * rx - x0 * rz
            minv_g[row, o + 2] = minv[row, 2] + x0 * ry - x1 * rx
            minv_g[row, o + 3] = x0
            minv_g[row, o + 4] = x1
            minv_g[row, o + 5] = x2
    mk = 6 * k
    for big_r in range(mk):
        i, r = big_r // 6, big_r % 6
        rx, ry, rz = offsets[i, 0], offsets[i, 1], offsets[i, 2]
        for big_c in range(big_r, mk):
            top0, top1, top2 = minv_g[0, big_c], minv_g[1, big_c], minv_g[2, big_c]
            y0, y1, y2 = minv_g[3, big_c], minv_g[4, big_c], minv_g[5, big_c]
            if r == 0:  # (Y_top - r_i x Y_bottom)[r]
                s = top0 - (ry * y2 - rz * y1)
            elif r == 1:
                s = top1 - (rz * y0 - rx * y2)
            elif r == 2:
                s = top2 - (rx * y1 - ry * y0)
            else:
                s = minv_g[r, big_c]
            low_s[big_r, big_c] += s
            if big_c != big_r:
                low_s[big_c, big_r] = low_s[big_r, big_c]


@njit(cache=True)
def chain_grasps(index, constants, joint_placements, grasps):
    """The grasp frames' world placements (k, 4, 4) into ``grasps``, from their joints'.

    ``joint_placements`` (njoints, 12): Pinocchio's ``data.oMi`` (see
    :class:`coopadapt.model.placements.JointKinematics`); each grasp frame's parent joint and
    placement in it are in ``index`` and ``constants``.
    """
    _, _, starts, _, grasp_joints = index_views(index)
    k = starts.size - 1
    grasp_in_joint = constant_views(constants, k)[6]
    for i in range(k):
        frame_placement(joint_placements[grasp_joints[i]], grasp_in_joint[i], grasps[i])


@njit(cache=True)
def chain_closure(index, constants, qdot, joint_jacobians, joint_placements, grasp_to_load, grasps):
    """The grasps' largest pose error (m, rad) and velocity mismatch (m/s, rad/s) at a state.

    :func:`chain_grasps` (into ``grasps``) then
    :func:`~coopadapt.kernels.closed_chain.closure_check`; ``grasp_to_load`` (k, 4, 4): each
    grasp frame's target in the load frame.
    """
    rows, _, starts, supports, _ = index_views(index)
    load_to_grasp0, grasp_points = constant_views(constants, starts.size - 1)[2:4]
    chain_grasps(index, constants, joint_placements, grasps)
    return closure_check(rows, starts, supports, qdot, joint_jacobians, grasps, load_to_grasp0,
                         grasp_to_load, grasp_points)  # fmt: skip


@njit(cache=True)
def chain_factor(
    index,
    constants,
    qdot,
    mass_upper,
    bias,
    joint_jacobians,
    joint_placements,
    joint_velocities,
    joint_bias_accelerations,
    grasps,
    work,
):
    """The state's part of the KKT solve, from Pinocchio's per-robot terms, into ``work``.

    ``index`` and ``constants``: the chain's packed fields
    (:mod:`coopadapt.kernels.kkt_layout`); ``mass_upper``: the block-diagonal D with each
    block's upper triangle filled (as Pinocchio's CRBA leaves it); ``bias``: C qdot + G;
    ``joint_jacobians``: Pinocchio's ``data.J``; ``joint_placements`` (njoints, 12),
    ``joint_velocities`` and ``joint_bias_accelerations`` (njoints, 6): ``data.oMi``,
    ``data.v`` and ``data.a_gf`` (:class:`coopadapt.model.placements.JointKinematics`). The
    grasp placements (:func:`chain_grasps`, written into ``grasps`` (k, 4, 4)) give the grasp
    Jacobians (:func:`~coopadapt.kernels.geometry.frame_jacobians`), and the grasp joints'
    motions each robot's drift ``Jdot_e qdot``
    (:func:`~coopadapt.kernels.geometry.frame_bias_acceleration`); the load's spatial
    inertia about its frame origin in its own axes gives ``M = X M_body X^T`` with ``X =
    diag(R, R)`` (a spatial task: ``M^-1 = X M_body^-1 X^T`` from the constant inverse, no
    factorisation, as the module's docstring says); the load's bias ``N xdot + G_l = Y_o(R,
    xdot, xdot, 0) P_o`` (Eq. 18) in closed form
    (:func:`~coopadapt.kernels.geometry.load_bias6_into`).

    Returns False if a factorisation fails (a pivot below 1e-13 of its matrix's largest
    diagonal entry, as :func:`~coopadapt.kernels.linalg.cholesky_solve` decides; NaN fails it
    too). The A4 test on the grasp Jacobians it writes is :func:`robots_regular`'s, apart, so
    that one compiled copy of this function serves every stage of an RK4 step (a flag here
    would be a literal at each call, and each literal its own copy of some 8000
    instructions).
    """
    n = bias.size
    rows, task_columns, starts, supports, grasp_joints = index_views(index)
    m = rows.size
    k = starts.size - 1
    (_, gravity, load_to_grasp0, grasp_points, load_mass_body, load_parameters,
     grasp_in_joint, load_mass_inverse_body) = constant_views(constants, k)  # fmt: skip
    (low_d, w_t, low_m, b, low_s, r_c, bias_out, load_bias, pose, jac6, drift6, _,
     load_mass, grasp_twist0, load_mass6, load_bias6, full, twist6, offsets,
     rotation, _, _) = work_views(work, n, m, k)  # fmt: skip
    chain_grasps(index, constants, joint_placements, grasps)
    frame_jacobians(joint_jacobians, supports, starts, grasps, jac6)
    a0, b0 = starts[0], starts[1]
    matvec_into(jac6[:, a0:b0], qdot[a0:b0], grasp_twist0)  # J_e0 qdot_0
    position = pose[:3]  # written in place
    load_state_into(grasps[0], load_to_grasp0, grasp_points, grasp_twist0, position, rotation,
                    twist6, offsets)  # fmt: skip
    wx, wy, wz = twist6[3], twist6[4], twist6[5]
    for i in range(k):
        a, e = starts[i], starts[i + 1]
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
        # the grasp point's acceleration from the rotation of r_i: w x (w x r_i)
        ox, oy, oz = offsets[i, 0], offsets[i, 1], offsets[i, 2]
        ux, uy, uz = wy * oz - wz * oy, wz * ox - wx * oz, wx * oy - wy * ox
        c6x, c6y, c6z = wy * uz - wz * uy, wz * ux - wx * uz, wx * uy - wy * ux
        joint = grasp_joints[i]
        frame_bias_acceleration(joint_velocities[joint], joint_bias_accelerations[joint],
                                joint_placements[joint], grasp_in_joint[i, 9:], gravity,
                                drift6)  # fmt: skip
        for j in range(m):  # r_c = c - Jdot_e qdot
            row = rows[j]
            centripetal = c6x if row == 0 else c6y if row == 1 else c6z if row == 2 else 0.0
            r_c[i * m + j] = centripetal - drift6[row]
        for j in range(k):  # the off-diagonal robot blocks start from zero
            if j != i:
                for r in range(m):
                    for c in range(m):
                        low_s[i * m + r, j * m + c] = 0.0
    # the load's bias N xdot + G_l = Y_o(R, xdot, xdot, 0) P_o, task rows
    load_bias6_into(rotation, twist6, gravity, load_parameters, load_bias6)
    for r in range(m):
        load_bias[r] = load_bias6[rows[r]]
    mk = m * k
    if m == 6:  # M^-1 from the constant M_body^-1: no factorisation, S += G^T M^-1 G
        _spatial_load_coupling(rotation, load_mass_inverse_body, offsets, low_m, b, low_s)
    else:  # M = X M_body X^T on the task rows, L_M and B = L_M^-1 G, S += B^T B
        for r in range(6):
            for c in range(6):
                s = 0.0
                rr, cc = r // 3, c // 3  # X's block of the row and of the column
                for p in range(3):
                    xp = rotation[r - 3 * rr, p]
                    for t in range(3):
                        s += xp * load_mass_body[3 * rr + p, 3 * cc + t] * rotation[c - 3 * cc, t]
                load_mass6[r, c] = s
        scale = 0.0
        for r in range(m):
            for c in range(m):
                load_mass[r, c] = load_mass6[rows[r], rows[c]]
            scale = max(scale, abs(load_mass[r, r]))
        if not cholesky_into(load_mass, low_m, 0.0, 1e-13 * scale):
            return False
        grasp_matrix6_into(offsets, full)  # G, (6, 6k), on the task rows and columns
        for r in range(m):
            for c in range(mk):
                b[r, c] = full[rows[r], task_columns[c]]
        forward_substitute(low_m, b)
        for r in range(mk):
            for c in range(r, mk):
                s = 0.0
                for t in range(m):
                    s += b[t, r] * b[t, c]
                low_s[r, c] += s
                if c != r:
                    low_s[c, r] = low_s[r, c]
    scale = 0.0
    for r in range(mk):
        scale = max(scale, abs(low_s[r, r]))
    if not cholesky_into(low_s, low_s, 0.0, 1e-13 * scale):
        return False
    bias_out[:] = bias
    for r in range(3):
        for c in range(3):
            pose[3 + 3 * r + c] = rotation[r, c]
    for j in range(m):
        pose[12 + j] = twist6[rows[j]]
    return True


@njit(cache=True)
def chain_factored_closure(index, constants, qdot, work, grasp_to_load, grasps):
    """:func:`chain_closure` at the state :func:`chain_factor` has just worked on.

    Its grasp placements (``grasps``) and grasp Jacobians (in ``work``), which it writes
    before it factors anything, so also where a factorisation failed; the same numbers as
    :func:`chain_closure`, without making them again.
    """
    rows, _, starts, _, _ = index_views(index)
    n, m, k = index[0], rows.size, starts.size - 1
    load_to_grasp0, grasp_points = constant_views(constants, k)[2:4]
    jac6 = work_views(work, n, m, k)[9]
    return closure_errors(rows, starts, qdot, jac6, grasps, load_to_grasp0, grasp_to_load,
                          grasp_points)  # fmt: skip


@njit(cache=True)
def robots_regular(index, constants, work):
    """Assumption A4 at the state :func:`chain_factor` has just factored (the controller's test).

    False if a robot's ``J_i J_i^T`` (task rows, from the grasp Jacobians in ``work``) has an
    eigenvalue at or below the A4 bound, as its Cholesky factorisation with that pivot bound
    decides (NaN fails it too). RK4's inner stages skip it (0.85 us of a factorisation's 3.8
    us on the development machine): they are points inside a step, whose start is tested, as
    is the next one's; and one robot singular alone leaves S positive definite (``F^T S F =
    sum |W_i F_i|^2 + |B F|^2`` is zero only where every ``J_i^T F_i`` and ``G F`` are, and
    each grasp's block of G is invertible), so :func:`chain_factor`'s factorisation of S
    still guards the solve.
    """
    rows, _, starts, _, _ = index_views(index)
    n, m, k = index[0], rows.size, starts.size - 1
    singular_bound = constant_views(constants, k)[0]
    (_, _, _, _, _, _, _, _, _, jac6, _, gram_i, _, _, _, _, _, _, _, _, _,
     _) = work_views(work, n, m, k)  # fmt: skip
    for i in range(k):
        a, e = starts[i], starts[i + 1]
        for r in range(m):  # J_i (m, n_i), task rows
            for c in range(r, m):
                s = 0.0
                for j in range(a, e):
                    s += jac6[rows[r], j] * jac6[rows[c], j]
                gram_i[r, c] = s
                gram_i[c, r] = s
        if not cholesky_into(gram_i, gram_i, singular_bound, 0.0):
            return False
    return True


@njit(cache=True)
def chain_resolve(index, work, tau, load_wrench6, out):
    """The solve under ``tau`` with the factors of :func:`chain_factor`, into ``out``.

    ``load_wrench6``: an external wrench on the load (6,), world axes, about its origin.
    ``out``: ``[qdd (n), xdd (m), F_e (m k)]``; returns False if qdd is not finite.
    """
    rows, _, starts, _, _ = index_views(index)
    m = rows.size
    k = starts.size - 1
    n = tau.size
    mk = m * k
    views = work_views(work, n, m, k)
    low_d, w_t, low_m, b, low_s, r_c, bias, load_bias = views[:8]
    y, z = views[-2:]  # L^-1 r_r (n), L_M^-1 r_o (m)
    for j in range(n):
        y[j] = tau[j] - bias[j]
    for r in range(m):
        z[r] = load_wrench6[rows[r]] - load_bias[r]
    if m != 6:  # z = L_M^-1 r_o; a spatial task's B is M^-1 G and z stays r_o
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
        s = 0.0
        if m == 6:  # M^-1 (r_o + G F), low_m holding M^-1
            for t in range(6):
                s += low_m[r, t] * z[t]
        else:  # L_M^-T (L_M^-1 r_o + B F)
            s = z[r]
        for c in range(mk):
            s += b[r, c] * wrenches[c]
        xdd[r] = s
    if m != 6:
        _back1(low_m, xdd)
    return np.isfinite(qdd.sum())


@njit(cache=True)
def chain_solve(
    index,
    constants,
    qdot,
    mass_upper,
    bias,
    joint_jacobians,
    joint_placements,
    joint_velocities,
    joint_bias_accelerations,
    grasps,
    work,
    tau,
    load_wrench6,
    out,
    test_singular,
):
    """:func:`chain_factor`, :func:`robots_regular` if ``test_singular``, :func:`chain_resolve`.

    The same numbers as the three. Returns 0 when solved, 1 when the factorisation failed or a
    robot is singular (``work`` then holds no factors to use), 2 when qdd is not finite.
    """
    if not chain_factor(index, constants, qdot, mass_upper, bias, joint_jacobians,
                        joint_placements, joint_velocities, joint_bias_accelerations, grasps,
                        work):  # fmt: skip
        return 1
    if test_singular and not robots_regular(index, constants, work):
        return 1
    if not chain_resolve(index, work, tau, load_wrench6, out):
        return 2
    return 0
