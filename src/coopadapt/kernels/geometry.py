"""Compiled spatial helpers shared by the kernels: the load regressor and the grasp matrix.

Both are the single implementations of their formulas: :func:`coopadapt.model.load.
load_regressor` and :func:`coopadapt.model.grasp.grasp_matrix_from_offsets` call them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "cross3",
    "matvec3",
    "inertia_action",
    "load_regressor6",
    "load_regressor6_into",
    "load_bias6_into",
    "grasp_matrix6",
    "grasp_matrix6_into",
    "restrict_rows",
    "frame_jacobians",
    "frame_jacobian_rates",
    "frame_bias_acceleration",
    "frame_placement",
    "gather_placements",
]


@njit(cache=True)
def cross3(a, b):
    """``a x b`` for 3-vectors."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=True)
def matvec3(a, x):
    """``A x`` for a 3x3 A of any layout."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * x[0] + a[i, 1] * x[1] + a[i, 2] * x[2]
    return out


@njit(cache=True)
def load_regressor6(rotation, twist, velocity_ref, acceleration_ref, gravity):
    """Y_o of Eq. (18), (6, 10), as a new array (:func:`load_regressor6_into`)."""
    y = np.empty((6, 10))
    load_regressor6_into(rotation, twist, velocity_ref, acceleration_ref, gravity, y)
    return y


@njit(cache=True)
def load_regressor6_into(rotation, twist, velocity_ref, acceleration_ref, gravity, y):
    """Y_o of Eq. (18) into ``y`` (6, 10): ``Y_o P_o = M a_o + N v_o + G_l`` (6-D, world axes).

    With h = R (m c) and I_p = R I_o R^T (``S(a) S(b) = b a^T - (a . b) I``):

    * mass column: ``a_lin - g`` on the force rows;
    * h columns: force ``[S(a_ang) + vr_ang w^T - (w . vr_ang) I] h``, moment
      ``[S(g - a_lin) + v vr_ang^T - vr_lin w^T + (w . vr_lin - vr_ang . v) I] h``;
    * inertia columns: ``I_p a_ang + S(w) I_p vr_ang``, with I_p's six parameters in
      Pinocchio's order ``[xx, xy, yy, xz, yz, zz]`` about the load frame axes.
    """
    vx, vy, vz, wx, wy, wz = twist[0], twist[1], twist[2], twist[3], twist[4], twist[5]
    rx, ry, rz = velocity_ref[0], velocity_ref[1], velocity_ref[2]
    ux, uy, uz = velocity_ref[3], velocity_ref[4], velocity_ref[5]
    ax, ay, az = acceleration_ref[0], acceleration_ref[1], acceleration_ref[2]
    bx, by, bz = acceleration_ref[3], acceleration_ref[4], acceleration_ref[5]
    wu = wx * ux + wy * uy + wz * uz
    dm = wx * rx + wy * ry + wz * rz - (ux * vx + uy * vy + uz * vz)
    px, py, pz = gravity[0] - ax, gravity[1] - ay, gravity[2] - az
    h_rows = np.empty((6, 3))  # acting on h = R (m c)
    h_rows[0, 0], h_rows[0, 1], h_rows[0, 2] = ux * wx - wu, -bz + ux * wy, by + ux * wz
    h_rows[1, 0], h_rows[1, 1], h_rows[1, 2] = bz + uy * wx, uy * wy - wu, -bx + uy * wz
    h_rows[2, 0], h_rows[2, 1], h_rows[2, 2] = -by + uz * wx, bx + uz * wy, uz * wz - wu
    h_rows[3, 0] = vx * ux - rx * wx + dm
    h_rows[3, 1] = -pz + vx * uy - rx * wy
    h_rows[3, 2] = py + vx * uz - rx * wz
    h_rows[4, 0] = pz + vy * ux - ry * wx
    h_rows[4, 1] = vy * uy - ry * wy + dm
    h_rows[4, 2] = -px + vy * uz - ry * wz
    h_rows[5, 0] = -py + vz * ux - rz * wx
    h_rows[5, 1] = px + vz * uy - rz * wy
    h_rows[5, 2] = vz * uz - rz * wz + dm
    y[:] = 0.0
    y[0, 0], y[1, 0], y[2, 0] = -px, -py, -pz
    for i in range(6):
        for j in range(3):
            y[i, 1 + j] = (
                h_rows[i, 0] * rotation[0, j]
                + h_rows[i, 1] * rotation[1, j]
                + (h_rows[i, 2] * rotation[2, j])
            )
    # body-axes a_ang and vr_ang: R^T b, R^T u
    b = np.empty(3)
    c = np.empty(3)
    for j in range(3):
        b[j] = bx * rotation[0, j] + by * rotation[1, j] + bz * rotation[2, j]
        c[j] = ux * rotation[0, j] + uy * rotation[1, j] + uz * rotation[2, j]
    # L(x) I-parameters -> I x, in the order [xx, xy, yy, xz, yz, zz]
    lb = inertia_action(b)
    lc = inertia_action(c)
    # moment rows: R L(R^T b) + S(w) R L(R^T u)
    sw_r = np.empty((3, 3))
    for j in range(3):
        sw_r[0, j] = wy * rotation[2, j] - wz * rotation[1, j]
        sw_r[1, j] = wz * rotation[0, j] - wx * rotation[2, j]
        sw_r[2, j] = wx * rotation[1, j] - wy * rotation[0, j]
    for i in range(3):
        for j in range(6):
            acc = 0.0
            for r in range(3):
                acc += rotation[i, r] * lb[r, j] + sw_r[i, r] * lc[r, j]
            y[3 + i, 4 + j] = acc


@njit(cache=True)
def load_bias6_into(rotation, twist, gravity, parameters, out):
    """The load's bias ``N xdot + G_l = Y_o(R, xdot, xdot, 0) P_o`` (Eq. 18) into ``out`` (6,).

    :func:`load_regressor6_into`'s columns summed in closed form at ``velocity_ref = twist``
    and zero acceleration: with ``h = R h_b`` (``h_b = m c``, ``parameters[1:4]``) and
    ``I_p = R I_o R^T`` (``parameters[4:]``, Pinocchio's order about the load frame origin),

        force = w (w . h) - |w|^2 h - m g,    moment = g x h + w x (I_p w),

    world axes, about the load frame origin (the twist's angular part w; its linear part
    drops out). Some 60 products against the regressor's 200 and its 60-entry matvec.
    """
    wx, wy, wz = twist[3], twist[4], twist[5]
    gx, gy, gz = gravity[0], gravity[1], gravity[2]
    m, bx, by, bz = parameters[0], parameters[1], parameters[2], parameters[3]
    hx = rotation[0, 0] * bx + rotation[0, 1] * by + rotation[0, 2] * bz  # h = R h_b
    hy = rotation[1, 0] * bx + rotation[1, 1] * by + rotation[1, 2] * bz
    hz = rotation[2, 0] * bx + rotation[2, 1] * by + rotation[2, 2] * bz
    wh = wx * hx + wy * hy + wz * hz
    ww = wx * wx + wy * wy + wz * wz
    out[0] = wx * wh - ww * hx - m * gx
    out[1] = wy * wh - ww * hy - m * gy
    out[2] = wz * wh - ww * hz - m * gz
    # I_p w = R I_o (R^T w)
    cx = rotation[0, 0] * wx + rotation[1, 0] * wy + rotation[2, 0] * wz
    cy = rotation[0, 1] * wx + rotation[1, 1] * wy + rotation[2, 1] * wz
    cz = rotation[0, 2] * wx + rotation[1, 2] * wy + rotation[2, 2] * wz
    ixx, ixy, iyy = parameters[4], parameters[5], parameters[6]
    ixz, iyz, izz = parameters[7], parameters[8], parameters[9]
    ex = ixx * cx + ixy * cy + ixz * cz
    ey = ixy * cx + iyy * cy + iyz * cz
    ez = ixz * cx + iyz * cy + izz * cz
    ux = rotation[0, 0] * ex + rotation[0, 1] * ey + rotation[0, 2] * ez
    uy = rotation[1, 0] * ex + rotation[1, 1] * ey + rotation[1, 2] * ez
    uz = rotation[2, 0] * ex + rotation[2, 1] * ey + rotation[2, 2] * ez
    out[3] = gy * hz - gz * hy + wy * uz - wz * uy
    out[4] = gz * hx - gx * hz + wz * ux - wx * uz
    out[5] = gx * hy - gy * hx + wx * uy - wy * ux


@njit(cache=True)
def inertia_action(x):
    """L(x), (3, 6): ``L(x) [xx, xy, yy, xz, yz, zz] = I x`` for a symmetric I."""
    out = np.zeros((3, 6))
    out[0, 0], out[0, 1], out[0, 3] = x[0], x[1], x[2]
    out[1, 1], out[1, 2], out[1, 4] = x[0], x[1], x[2]
    out[2, 3], out[2, 4], out[2, 5] = x[0], x[1], x[2]
    return out


@njit(cache=True)
def grasp_matrix6(offsets):
    """G of Eq. (8) in 6-D, (6, 6k), as a new array (:func:`grasp_matrix6_into`)."""
    full = np.empty((6, 6 * offsets.shape[0]))
    grasp_matrix6_into(offsets, full)
    return full


@njit(cache=True)
def grasp_matrix6_into(offsets, full):
    """G = [T_1 ... T_k] of Eq. (8) in 6-D into ``full`` (6, 6k), from the (k, 3) offsets r_i.

    ``T_i = [[I, 0], [S(r_i), I]]``, r_i in m, world axes.
    """
    k = offsets.shape[0]
    full[:] = 0.0
    for i in range(k):
        c = 6 * i
        rx, ry, rz = offsets[i, 0], offsets[i, 1], offsets[i, 2]
        for j in range(6):
            full[j, c + j] = 1.0
        full[3, c + 1], full[3, c + 2] = -rz, ry
        full[4, c + 0], full[4, c + 2] = rz, -rx
        full[5, c + 0], full[5, c + 1] = -ry, rx


@njit(cache=True)
def restrict_rows(matrix, rows):
    """The rows ``rows`` of a matrix, as a new C-contiguous array."""
    out = np.empty((rows.size, matrix.shape[1]))
    for i in range(rows.size):
        for j in range(matrix.shape[1]):
            out[i, j] = matrix[rows[i], j]
    return out


@njit(cache=True)
def frame_jacobians(joint_jacobians, supports, starts, grasps, out):
    """Write the world-aligned grasp Jacobians of every robot into ``out`` (6, n).

    ``joint_jacobians`` is Pinocchio's ``data.J`` (6, n): each joint's motion in world axes
    at the world origin; moving its linear rows to grasp point p_i (the translation of
    ``grasps[i]``, (k, 4, 4)) gives ``J[:3] + J[3:] x p_i``, kept on the joints that support
    robot i's grasp frame (``supports``, (n,) bool) and zero elsewhere; what
    ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` gives, without a call per robot.
    """
    k = starts.size - 1
    for i in range(k):
        px, py, pz = grasps[i, 0, 3], grasps[i, 1, 3], grasps[i, 2, 3]
        for c in range(starts[i], starts[i + 1]):
            if not supports[c]:
                for r in range(6):
                    out[r, c] = 0.0
                continue
            wx, wy, wz = joint_jacobians[3, c], joint_jacobians[4, c], joint_jacobians[5, c]
            out[0, c] = joint_jacobians[0, c] + wy * pz - wz * py
            out[1, c] = joint_jacobians[1, c] + wz * px - wx * pz
            out[2, c] = joint_jacobians[2, c] + wx * py - wy * px
            out[3, c], out[4, c], out[5, c] = wx, wy, wz


@njit(cache=True)
def frame_jacobian_rates(
    joint_jacobians, joint_jacobian_rates, supports, starts, grasps, qdot, jac_out, rate_out
):
    """:func:`frame_jacobians` and their time derivatives along ``qdot``, into the outputs.

    With ``data.dJ`` the rate of ``data.J``, the linear rows of the world-aligned Jacobian
    at the moving point p_i have the rate ``dJ[:3] + dJ[3:] x p_i + J[3:] x pdot_i``, with
    ``pdot_i`` the point's velocity; what ``getFrameJacobianTimeVariation(...,
    LOCAL_WORLD_ALIGNED)`` gives.
    """
    frame_jacobians(joint_jacobians, supports, starts, grasps, jac_out)
    k = starts.size - 1
    for i in range(k):
        a, b = starts[i], starts[i + 1]
        px, py, pz = grasps[i, 0, 3], grasps[i, 1, 3], grasps[i, 2, 3]
        vx = vy = vz = 0.0  # the grasp point's velocity
        for c in range(a, b):
            vx += jac_out[0, c] * qdot[c]
            vy += jac_out[1, c] * qdot[c]
            vz += jac_out[2, c] * qdot[c]
        for c in range(a, b):
            if not supports[c]:
                for r in range(6):
                    rate_out[r, c] = 0.0
                continue
            dwx = joint_jacobian_rates[3, c]
            dwy = joint_jacobian_rates[4, c]
            dwz = joint_jacobian_rates[5, c]
            wx, wy, wz = joint_jacobians[3, c], joint_jacobians[4, c], joint_jacobians[5, c]
            rate_out[0, c] = joint_jacobian_rates[0, c] + dwy * pz - dwz * py + wy * vz - wz * vy
            rate_out[1, c] = joint_jacobian_rates[1, c] + dwz * px - dwx * pz + wz * vx - wx * vz
            rate_out[2, c] = joint_jacobian_rates[2, c] + dwx * py - dwy * px + wx * vy - wy * vx
            rate_out[3, c], rate_out[4, c], rate_out[5, c] = dwx, dwy, dwz


@njit(cache=True, inline="always")
def frame_bias_acceleration(velocity, bias, joint_placement, point, gravity, out):
    """A frame's ``Jdot qdot`` in world axes at its origin (world-aligned), into ``out`` (6,).

    From its parent joint's spatial velocity ``velocity`` and bias acceleration ``bias``
    (6,: linear, angular; joint axes), as Pinocchio's nonlinear effects' pass leaves them
    (``data.v``, ``data.a_gf``: the latter less gravity, so ``R^T g`` is added back);
    ``joint_placement`` (12,): the joint's world placement as Pinocchio stores it (rotation
    R, column-major, then translation); ``point`` (3,): the frame's origin p in the joint's
    axes; ``gravity`` (3,), world. In the joint's axes the point moves at ``v + w x p`` and
    its spatial acceleration is ``a + R^T g + alpha x p``, so ``out`` holds its classical
    acceleration ``R (a + R^T g + alpha x p + w x (v + w x p))`` and the angular
    acceleration ``R alpha`` at zero joint acceleration: what
    ``getFrameJacobianTimeVariation(..., LOCAL_WORLD_ALIGNED) qdot`` gives.
    """
    rot = joint_placement  # R[r, c] = rot[r + 3 c]
    px, py, pz = point[0], point[1], point[2]
    # gravity in the joint's axes: R^T g
    gx = rot[0] * gravity[0] + rot[1] * gravity[1] + rot[2] * gravity[2]
    gy = rot[3] * gravity[0] + rot[4] * gravity[1] + rot[5] * gravity[2]
    gz = rot[6] * gravity[0] + rot[7] * gravity[1] + rot[8] * gravity[2]
    wx, wy, wz = velocity[3], velocity[4], velocity[5]
    bx, by, bz = bias[3], bias[4], bias[5]  # the angular acceleration
    vx = velocity[0] + wy * pz - wz * py
    vy = velocity[1] + wz * px - wx * pz
    vz = velocity[2] + wx * py - wy * px
    ax = bias[0] + gx + by * pz - bz * py
    ay = bias[1] + gy + bz * px - bx * pz
    az = bias[2] + gz + bx * py - by * px
    cx = ax + wy * vz - wz * vy  # the classical acceleration a + w x v
    cy = ay + wz * vx - wx * vz
    cz = az + wx * vy - wy * vx
    for r in range(3):
        out[r] = rot[r] * cx + rot[r + 3] * cy + rot[r + 6] * cz
        out[3 + r] = rot[r] * bx + rot[r + 3] * by + rot[r + 6] * bz


@njit(cache=True, inline="always")
def frame_placement(joint_placement, frame_in_joint, out):
    """A frame's 4x4 world placement ``X_joint X_frame_in_joint`` into ``out`` (4, 4).

    ``joint_placement`` (12,): the joint's, as Pinocchio stores it (rotation, column-major,
    then translation); ``frame_in_joint`` (12,): the frame's in the joint, rotation row-major
    then translation.
    """
    for r in range(3):
        for c in range(3):
            out[r, c] = (
                joint_placement[r] * frame_in_joint[c]
                + joint_placement[r + 3] * frame_in_joint[3 + c]
                + joint_placement[r + 6] * frame_in_joint[6 + c]
            )
        out[r, 3] = (
            joint_placement[r] * frame_in_joint[9]
            + joint_placement[r + 3] * frame_in_joint[10]
            + joint_placement[r + 6] * frame_in_joint[11]
            + joint_placement[9 + r]
        )
        out[3, r] = 0.0
    out[3, 3] = 1.0


@njit(cache=True)
def gather_placements(frames, ids, out):
    """Write frame ``ids[i]``'s 4x4 world placement into ``out[i]`` (k, 4, 4).

    ``frames`` (nframes, 12): each frame's rotation, column-major, then its translation, as
    Pinocchio stores ``data.oMf`` (see :mod:`coopadapt.model.placements`).
    """
    for i in range(ids.size):
        f = ids[i]
        for r in range(3):
            for c in range(3):
                out[i, r, c] = frames[f, r + 3 * c]
            out[i, r, 3] = frames[f, 9 + r]
            out[i, 3, r] = 0.0
        out[i, 3, 3] = 1.0
