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
row-major) and twist (m, task rows)), then ``scratch``, the kernels' temporaries (no kernel
allocates). What is fixed for a chain travels packed in two arrays made once
(:func:`pack_index`, :func:`pack_constants`; :data:`INDEX_FIELDS`, :data:`CONSTANT_FIELDS`),
so that a call passes few arguments (Numba's dispatch costs about 60 ns an argument).
:func:`chain_solve` is the two kernels in one call, for a state solved once.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.closed_chain import closure_check, load_state_into
from coopadapt.kernels.geometry import (
    frame_bias_acceleration,
    frame_jacobians,
    frame_placement,
    grasp_matrix6_into,
    load_regressor6_into,
)
from coopadapt.kernels.linalg import cholesky_into, forward_substitute

__all__ = [
    "INDEX_FIELDS",
    "CONSTANT_FIELDS",
    "WORK_FIELDS",
    "pack_index",
    "pack_constants",
    "work_layout",
    "work_size",
    "chain_grasps",
    "chain_closure",
    "chain_factor",
    "chain_resolve",
    "chain_solve",
]

#: the integer array's fields, after its three sizes ``[n, m, k]``: the task rows (m), the
#: task rows of every grasp in a 6k-vector (m k), each robot's first joint and the end (k + 1),
#: 1 where a joint supports its robot's grasp frame (n), each grasp frame's parent joint (k)
INDEX_FIELDS = ("rows", "task_columns", "starts", "supports", "grasp_joints")
#: the float array's fields: the A4 bound on lambda_min(J_i J_i^T) (1), gravity (3), the load
#: frame in grasp 0's frame (4x4, 16), the grasp points in the load frame (3, k), the load's
#: spatial inertia in its own axes (6x6, 36), its parameters P_o (10) and each grasp frame's
#: placement in its parent joint (k, 12: rotation, translation); row-major
CONSTANT_FIELDS = (
    "singular_bound",
    "gravity",
    "load_to_grasp0",
    "grasp_points",
    "load_mass_body",
    "load_parameters",
    "grasp_in_joint",
)
# the work array's fields, in order; their sizes are in work_layout
WORK_FIELDS = ("low_d", "w", "low_m", "b", "low_s", "r_c", "bias", "load_bias", "pose", "scratch")


def pack_index(rows, task_columns, starts, supports, grasp_joints) -> np.ndarray:
    """The integer array of :data:`INDEX_FIELDS`, after the sizes ``[n, m, k]``."""
    rows, task_columns = np.asarray(rows), np.asarray(task_columns)
    starts, supports = np.asarray(starts), np.asarray(supports)
    sizes = [supports.size, rows.size, starts.size - 1]
    parts = [sizes, rows, task_columns, starts, supports.astype(np.int64), grasp_joints]
    return np.concatenate([np.asarray(p, dtype=np.int64).ravel() for p in parts])


def pack_constants(
    singular_bound,
    gravity,
    load_to_grasp0,
    grasp_points,
    load_mass_body,
    load_parameters,
    grasp_in_joint,
) -> np.ndarray:
    """The float array of :data:`CONSTANT_FIELDS`, each field row-major."""
    parts = [[singular_bound], gravity, load_to_grasp0, grasp_points, load_mass_body,
             load_parameters, grasp_in_joint]  # fmt: skip
    return np.concatenate([np.asarray(p, dtype=np.float64).ravel() for p in parts])


@njit(cache=True, inline="always")
def _index(index):
    """The fields of :func:`pack_index`'s array, as views in :data:`INDEX_FIELDS`' order."""
    n, m, k = index[0], index[1], index[2]
    o1 = 3 + m
    o2 = o1 + m * k
    o3 = o2 + k + 1
    o4 = o3 + n
    return index[3:o1], index[o1:o2], index[o2:o3], index[o3:o4], index[o4 : o4 + k]


@njit(cache=True, inline="always")
def _constants(constants, k):
    """The fields of :func:`pack_constants`' array, as views in :data:`CONSTANT_FIELDS`' order."""
    o = 4 + 16 + 3 * k
    return (
        constants[0],
        constants[1:4],
        constants[4:20].reshape((4, 4)),
        constants[20:o].reshape((3, k)),
        constants[o : o + 36].reshape((6, 6)),
        constants[o + 36 : o + 46],
        constants[o + 46 : o + 46 + 12 * k].reshape((k, 12)),
    )


@njit(cache=True, inline="always")
def _scratch_size(n, m, k):
    """The kernels' temporaries (:func:`_scratch`)."""
    return 6 * n + 6 + 2 * m * m + 6 + 36 + 60 + 6 + 6 + 36 * k + 6 + 3 * k + n + m


@njit(cache=True, inline="always")
def _offsets(n, m, k):
    """The offsets of :data:`WORK_FIELDS` in the work array, and its size last (11 ints)."""
    mk = m * k
    o1 = n * n  # low_d
    o2 = o1 + n * m  # w
    o3 = o2 + m * m  # low_m
    o4 = o3 + m * mk  # b
    o5 = o4 + mk * mk  # low_s
    o6 = o5 + mk  # r_c
    o7 = o6 + n  # bias
    o8 = o7 + m  # load_bias
    o9 = o8 + 12 + m  # pose
    return (0, o1, o2, o3, o4, o5, o6, o7, o8, o9, o9 + _scratch_size(n, m, k))


def work_layout(n: int, m: int, k: int) -> np.ndarray:
    """Offsets (11,) of :data:`WORK_FIELDS` in the work array, and its size last."""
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
        work[at[9] : at[10]],
    )


@njit(cache=True, inline="always")
def _scratch(scratch, n, m, k):
    """The kernels' temporaries, as views of the work array's ``scratch``.

    ``jac6`` (6, n), ``drift6`` (6), ``gram`` (m, m), ``load_mass`` (m, m), ``grasp_twist0``
    (6), ``load_mass6`` (6, 6), ``regressor`` (6, 10), ``load_bias6`` (6), ``zero6`` (6),
    ``grasp6`` (6, 6k), ``twist6`` (6), ``offsets`` (k, 3), ``y`` (n), ``z`` (m).
    """
    o1 = 6 * n  # jac6
    o2 = o1 + 6  # drift6
    o3 = o2 + m * m  # gram
    o4 = o3 + m * m  # load_mass
    o5 = o4 + 6  # grasp_twist0
    o6 = o5 + 36  # load_mass6
    o7 = o6 + 60  # regressor
    o8 = o7 + 6  # load_bias6
    o9 = o8 + 6  # zero6
    o10 = o9 + 36 * k  # grasp6
    o11 = o10 + 6  # twist6
    o12 = o11 + 3 * k  # offsets
    o13 = o12 + n  # y
    return (
        scratch[:o1].reshape((6, n)),
        scratch[o1:o2],
        scratch[o2:o3].reshape((m, m)),
        scratch[o3:o4].reshape((m, m)),
        scratch[o4:o5],
        scratch[o5:o6].reshape((6, 6)),
        scratch[o6:o7].reshape((6, 10)),
        scratch[o7:o8],
        scratch[o8:o9],
        scratch[o9:o10].reshape((6, 6 * k)),
        scratch[o10:o11],
        scratch[o11:o12].reshape((k, 3)),
        scratch[o12:o13],
        scratch[o13 : o13 + m],
    )


@njit(cache=True, inline="always")
def _resolve_scratch(scratch, n, m, k):
    """The resolve's temporaries ``y`` (n) and ``z`` (m), the last of :func:`_scratch`."""
    end = _scratch_size(n, m, k)
    return scratch[end - n - m : end - m], scratch[end - m : end]


@njit(cache=True)
def chain_grasps(index, constants, joint_placements, grasps):
    """The grasp frames' world placements (k, 4, 4) into ``grasps``, from their joints'.

    ``joint_placements`` (njoints, 12): Pinocchio's ``data.oMi`` (see
    :class:`coopadapt.model.placements.JointKinematics`); each grasp frame's parent joint and
    placement in it are in ``index`` and ``constants``.
    """
    rows, _, starts, _, grasp_joints = _index(index)
    k = starts.size - 1
    grasp_in_joint = _constants(constants, k)[6]
    for i in range(k):
        frame_placement(joint_placements[grasp_joints[i]], grasp_in_joint[i], grasps[i])


@njit(cache=True)
def chain_closure(index, constants, qdot, joint_jacobians, joint_placements, grasp_to_load, grasps):
    """The grasps' largest pose error (m, rad) and velocity mismatch (m/s, rad/s) at a state.

    :func:`chain_grasps` (into ``grasps``) then
    :func:`~coopadapt.kernels.closed_chain.closure_check`; ``grasp_to_load`` (k, 4, 4): each
    grasp frame's target in the load frame.
    """
    rows, _, starts, supports, _ = _index(index)
    load_to_grasp0, grasp_points = _constants(constants, starts.size - 1)[2:4]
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

    ``index`` and ``constants``: the chain's packed fields (:func:`pack_index`,
    :func:`pack_constants`); ``mass_upper``: the block-diagonal D with each block's upper
    triangle filled (as Pinocchio's CRBA leaves it); ``bias``: C qdot + G;
    ``joint_jacobians``: Pinocchio's ``data.J``; ``joint_placements`` (njoints, 12),
    ``joint_velocities`` and ``joint_bias_accelerations`` (njoints, 6): ``data.oMi``,
    ``data.v`` and ``data.a_gf`` (:class:`coopadapt.model.placements.JointKinematics`). The
    grasp placements (:func:`chain_grasps`, written into ``grasps`` (k, 4, 4)) give the grasp
    Jacobians (:func:`~coopadapt.kernels.geometry.frame_jacobians`), and the grasp joints'
    motions each robot's drift ``Jdot_e qdot``
    (:func:`~coopadapt.kernels.geometry.frame_bias_acceleration`); the load's spatial
    inertia about
    its frame origin in its own axes gives ``M = X M_body X^T`` with ``X = diag(R, R)``; the
    load's bias ``N xdot + G_l = Y_o(R, xdot, xdot, 0) P_o`` (Eq. 18).

    Returns False if a robot's ``J_i J_i^T`` has an eigenvalue at or below the A4 bound
    (the controller's test) or a factorisation fails (a pivot below 1e-13 of its matrix's
    largest diagonal entry, as :func:`~coopadapt.kernels.linalg.cholesky_solve` decides; NaN
    fails it too).
    """
    n = bias.size
    rows, task_columns, starts, supports, grasp_joints = _index(index)
    m = rows.size
    k = starts.size - 1
    (singular_bound, gravity, load_to_grasp0, grasp_points, load_mass_body, load_parameters,
     grasp_in_joint) = _constants(constants, k)  # fmt: skip
    low_d, w_t, low_m, b, low_s, r_c, bias_out, load_bias, pose, scratch = _views(work, n, m, k)
    (jac6, drift6, gram_i, load_mass, grasp_twist0, load_mass6, regressor, load_bias6, zero6,
     full, twist6, offsets, _, _) = _scratch(scratch, n, m, k)  # fmt: skip
    chain_grasps(index, constants, joint_placements, grasps)
    frame_jacobians(joint_jacobians, supports, starts, grasps, jac6)
    a0, b0 = starts[0], starts[1]
    for r in range(6):  # J_e0 qdot_0
        s = 0.0
        for j in range(a0, b0):
            s += jac6[r, j] * qdot[j]
        grasp_twist0[r] = s
    position, rotation = pose[:3], pose[3:12].reshape((3, 3))  # written in place
    load_state_into(grasps[0], load_to_grasp0, grasp_points, grasp_twist0, position, rotation,
                    twist6, offsets)  # fmt: skip
    wx, wy, wz = twist6[3], twist6[4], twist6[5]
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
    # the load: M = X M_body X^T and its bias, task rows
    for r in range(6):
        for c in range(6):
            s = 0.0
            rr, cc = r // 3, c // 3  # X's block of the row and of the column
            for p in range(3):
                xp = rotation[r - 3 * rr, p]
                for t in range(3):
                    s += xp * load_mass_body[3 * rr + p, 3 * cc + t] * rotation[c - 3 * cc, t]
            load_mass6[r, c] = s
    zero6[:] = 0.0
    load_regressor6_into(rotation, twist6, twist6, zero6, gravity, regressor)
    for r in range(6):
        s = 0.0
        for t in range(10):
            s += regressor[r, t] * load_parameters[t]
        load_bias6[r] = s
    scale = 0.0
    for r in range(m):
        load_bias[r] = load_bias6[rows[r]]
        for c in range(m):
            load_mass[r, c] = load_mass6[rows[r], rows[c]]
        scale = max(scale, abs(load_mass[r, r]))
    if not cholesky_into(load_mass, low_m, 0.0, 1e-13 * scale):
        return False
    grasp_matrix6_into(offsets, full)  # G, (6, 6k); B = L_M^-1 G on the task rows and columns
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
    for j in range(m):
        pose[12 + j] = twist6[rows[j]]
    return True


@njit(cache=True)
def chain_resolve(index, work, tau, load_wrench6, out):
    """The solve under ``tau`` with the factors of :func:`chain_factor`, into ``out``.

    ``load_wrench6``: an external wrench on the load (6,), world axes, about its origin.
    ``out``: ``[qdd (n), xdd (m), F_e (m k)]``; returns False if qdd is not finite.
    """
    rows, _, starts, _, _ = _index(index)
    m = rows.size
    k = starts.size - 1
    n = tau.size
    mk = m * k
    low_d, w_t, low_m, b, low_s, r_c, bias, load_bias, _, scratch = _views(work, n, m, k)
    y, z = _resolve_scratch(scratch, n, m, k)  # L^-1 r_r (n), L_M^-1 r_o (m)
    for j in range(n):
        y[j] = tau[j] - bias[j]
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
):
    """:func:`chain_factor` then :func:`chain_resolve` in one call, the same numbers.

    Returns 0 when solved, 1 when the factorisation failed (``work`` then holds no factors),
    2 when qdd is not finite.
    """
    if not chain_factor(index, constants, qdot, mass_upper, bias, joint_jacobians,
                        joint_placements, joint_velocities, joint_bias_accelerations, grasps,
                        work):  # fmt: skip
        return 1
    if not chain_resolve(index, work, tau, load_wrench6, out):
        return 2
    return 0
