"""What Pinocchio's CRBA and nonlinear effects leave in their data, by compiled recursions.

The plant's closed-chain solve (:func:`coopadapt.kernels.kkt_factors.chain_solve`) reads, at
a state (q, qdot), what ``pin.crba(model, data, q, WORLD)`` and ``pin.nonLinearEffects(model,
data, q, qdot)`` leave: the joint-space inertia D (``data.M``, whole, as the Python call
leaves it), ``C qdot + G`` (``data.nle``), the joints' Jacobian columns in world axes
(``data.J``), their world placements (``data.oMi``), spatial velocities (``data.v``) and
bias accelerations (``data.a_gf``) in their own axes. :func:`pass_terms` computes them in
the same layouts with no call out of compiled code, so that
:func:`coopadapt.kernels.inner_stages.rk4_step_checked` runs a whole RK4 step as one call
(:class:`coopadapt.plant.kkt.KktChain` uses it for every state, Pinocchio's passes for
models it does not cover); ``tests/test_rigid_body.py`` checks it against Pinocchio's
passes, and the plant's oracle tests against MuJoCo as before. :func:`pass_kinematics` is its
forward recursion alone with the Jacobians' rates: what
``computeJointJacobiansTimeVariation`` leaves, which the adaptive controller reads.

The recursions, in world axes about the world origin (Featherstone's notation; ``[linear;
angular]``, as Pinocchio lays motions out). Joint j, of parent ``lambda(j)``, placed at
``M_j`` in its parent's frame and moving by ``X_j(q_j)`` (a rotation by theta about its unit
axis u for a revolute joint, ``t = u q`` for a prismatic one, both with ``t = h theta u``
for a helical one of pitch h):

    oMi_j = oMi_lambda(j) M_j X_j(q_j),    S_j = oMi_j . S_j^local,
    V_j = V_lambda(j) + S_j qdot_j,    A_j = A_lambda(j) + V_j x (S_j qdot_j),    A_0 = -g,
    f_j = I_j A_j + V_j x* I_j V_j,    (C qdot + G)_j = S_j^T sum_{i in subtree(j)} f_i,
    D_ij = S_i^T Ic_j S_j  (i an ancestor of j or j itself),  Ic_j = sum_{i in subtree(j)} I_i,

with ``S^local = [0; u]``, ``[u; 0]`` or ``[h u; u]``, each body's wrench computed in its own
axes from its ten parameters (Pinocchio's order) and the composite inertias ``Ic`` summed as
ten numbers each (mass, first moment, inertia about the world origin), plus the joints'
armature on D's diagonal, as CRBA adds it. ``data.v`` and ``data.a_gf`` are ``V_j`` and
``A_j`` in joint j's axes.

It covers the joints of :data:`coopadapt.kernels.newton_euler.RECURSIVE_JOINTS`;
:func:`terms_layout` is None for a model with any other, which keeps Pinocchio's passes.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numba import njit

from coopadapt.kernels.newton_euler import (
    RECURSIVE_JOINTS,
    _add_wrench,
    _cross_into,
    _inertia_times,
    _to_body,
    _wrench_to_world,
)

__all__ = ["terms_layout", "terms_work", "pass_terms", "pass_kinematics"]

_REVOLUTE, _PRISMATIC, _HELICAL = 0, 1, 2

# a row of terms_layout's constants: the axis u, the pitch h, M_j (rotation column-major, then
# translation), the body's ten parameters, the joint's armature
_AXIS, _PITCH, _PLACEMENT, _PARAMETERS, _ARMATURE = 0, 3, 4, 16, 26
_CONSTANTS_WIDTH = 27

# a row of the work array: V, A and the body's wrench (world axes), the subtree's composite
# inertia (ten numbers, world axes about the origin), S_j, then scratch for the body's axes
_V, _A, _F, _IC, _S, _BODY = 0, 6, 12, 18, 28, 34
_WORK_WIDTH = 46


def _local_subspaces(model: pin.Model) -> list[pin.Motion]:
    """Each joint's motion subspace in its own axes, ``S_j^local`` (joint 0's is zero).

    Read off Pinocchio's own Jacobian at the neutral configuration, so that every covered
    joint model gives its axis and pitch the same way.
    """
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    return [pin.Motion.Zero()] + [
        data.oMi[j].actInv(pin.Motion(data.J[:, int(model.idx_vs[j])]))
        for j in range(1, model.njoints)
    ]


def terms_layout(model: pin.Model) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """:func:`pass_terms`' fixed arguments for ``model``: ``(index, constants, gravity6)``, or None.

    ``index``: ``[njoints, parents, q index, v index, nq, kind]`` (each njoints; ``kind`` 0
    revolute, 1 prismatic, 2 helical); ``constants`` (njoints, 27): each joint's axis and
    pitch (from ``S_j^local`` as Pinocchio's Jacobian gives it), placement in its parent,
    body parameters and armature; ``gravity6``: the model's gravity ``[linear; angular]``.
    None where a joint is not one of
    :data:`~coopadapt.kernels.newton_euler.RECURSIVE_JOINTS` or its axis is not of unit
    length (Pinocchio keeps such an axis as given, and the recursions assume a unit one):
    the caller then keeps Pinocchio's passes.
    """
    count = model.njoints
    if model.nv != count - 1:
        return None
    kinds = [0]
    for j in range(1, count):
        name = model.joints[j].shortname()
        if name not in RECURSIVE_JOINTS:
            return None
        letter = name[len("JointModel")]  # R, P or H: RX, RUBX, PrismaticUnaligned, HX, ...
        kinds.append(_HELICAL if letter == "H" else _PRISMATIC if letter == "P" else _REVOLUTE)
    constants = np.zeros((count, _CONSTANTS_WIDTH))
    for j, local in enumerate(_local_subspaces(model)[1:], start=1):
        axis = local.linear if kinds[j] == _PRISMATIC else local.angular
        if abs(float(axis @ axis) - 1.0) > 1e-12:
            return None
        row = constants[j]
        row[_AXIS : _AXIS + 3] = axis
        if kinds[j] != _PRISMATIC:
            row[_PITCH] = float(local.linear @ axis)  # zero for a revolute joint
        placement = model.jointPlacements[j]
        row[_PLACEMENT : _PLACEMENT + 9] = placement.rotation.ravel(order="F")
        row[_PLACEMENT + 9 : _PLACEMENT + 12] = placement.translation
        row[_PARAMETERS : _PARAMETERS + 10] = model.inertias[j].toDynamicParameters()
        row[_ARMATURE] = model.armature[int(model.idx_vs[j])]
    parents = [int(model.parents[j]) for j in range(count)]
    q_index = [-1] + [int(model.idx_qs[j]) for j in range(1, count)]
    v_index = [-1] + [int(model.idx_vs[j]) for j in range(1, count)]
    nq = [0] + [int(model.nqs[j]) for j in range(1, count)]
    index = np.array([count, *parents, *q_index, *v_index, *nq, *kinds], dtype=np.int64)
    gravity6 = np.concatenate([model.gravity.linear, model.gravity.angular])
    return index, constants, gravity6


def terms_work(index: np.ndarray) -> np.ndarray:
    """The scratch of :func:`pass_terms` for the model of ``index``: (njoints, 46)."""
    return np.zeros((int(index[0]), _WORK_WIDTH))


@njit(cache=True, inline="always")
def _world_inertia(parameters, o, placement, out, at):
    """``out[at:at + 10]``: the body's ten parameters in world axes about the world origin.

    ``parameters[o:o + 10]``: mass m, first moment h_b and inertia ``Ibar_b`` about the
    joint's origin, in its axes; ``placement`` (12,): the joint's world rotation R
    (column-major) and position p. ``h = m p + R h_b``; with ``h' = R h_b``, ``I_O = R
    Ibar_b R^T + m (|p|^2 E - p p^T) + 2 (p . h') E - p h'^T - h' p^T``.
    """
    m = parameters[o]
    bx, by, bz = parameters[o + 1], parameters[o + 2], parameters[o + 3]
    sym = (parameters[o + 4], parameters[o + 5], parameters[o + 6], parameters[o + 7],
           parameters[o + 8], parameters[o + 9])  # fmt: skip  # xx, xy, yy, xz, yz, zz
    px, py, pz = placement[9], placement[10], placement[11]
    hx = placement[0] * bx + placement[3] * by + placement[6] * bz  # h' = R h_b
    hy = placement[1] * bx + placement[4] * by + placement[7] * bz
    hz = placement[2] * bx + placement[5] * by + placement[8] * bz
    out[at] = m
    out[at + 1] = m * px + hx
    out[at + 2] = m * py + hy
    out[at + 3] = m * pz + hz
    pp = px * px + py * py + pz * pz
    ph = px * hx + py * hy + pz * hz
    p = (px, py, pz)
    h = (hx, hy, hz)
    # Ibar_b as a full matrix, then R Ibar_b R^T entry by entry
    ib = ((sym[0], sym[1], sym[3]), (sym[1], sym[2], sym[4]), (sym[3], sym[4], sym[5]))
    t = at + 4
    for r, c in ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)):  # Pinocchio's order
        s = 0.0
        for a in range(3):
            ra = placement[r + 3 * a]  # R[r, a]
            for b in range(3):
                s += ra * ib[a][b] * placement[c + 3 * b]  # R[c, b]
        s += -m * p[r] * p[c] - p[r] * h[c] - h[r] * p[c]
        if r == c:
            s += m * pp + 2.0 * ph
        out[t] = s
        t += 1


@njit(cache=True, inline="always")
def _index_views(index):
    """:func:`terms_layout`'s index as ``(njoints, parents, q index, v index, nq, kind)``."""
    count = index[0]
    return (count, index[1 : 1 + count], index[1 + count : 1 + 2 * count],
            index[1 + 2 * count : 1 + 3 * count], index[1 + 3 * count : 1 + 4 * count],
            index[1 + 4 * count : 1 + 5 * count])  # fmt: skip


@njit(cache=True, inline="always")
def _place_joint(cst, kind, nq, q, iq, up, out, row, rj, rl):
    """Joint j's world placement into ``out`` (12,) and ``S_j`` (world axes) into ``row[_S:]``.

    ``cst``: the joint's row of :func:`terms_layout`'s constants; ``kind`` and ``nq``: its
    kind and number of configuration entries, from ``q[iq]``; ``up``: its parent's world
    placement (12,); ``rj`` and ``rl`` (9,): scratch. ``oMi_j = oMi_lambda(j) M_j X_j(q_j)``,
    ``S_j = oMi_j . S_j^local``.
    """
    ux, uy, uz = cst[_AXIS], cst[_AXIS + 1], cst[_AXIS + 2]
    # X_j(q_j): rotation rj and translation (tx, ty, tz)
    tx = ty = tz = 0.0
    if kind == _PRISMATIC:
        rj[:] = 0.0
        rj[0] = rj[4] = rj[8] = 1.0
        tx, ty, tz = ux * q[iq], uy * q[iq], uz * q[iq]
    else:
        if nq == 2:  # unbounded: (cos, sin) as Pinocchio keeps them
            ca, sa = q[iq], q[iq + 1]
            theta = np.arctan2(sa, ca)
        else:
            theta = q[iq]
            ca, sa = np.cos(theta), np.sin(theta)
        va = 1.0 - ca
        rj[0] = ca + va * ux * ux
        rj[1] = va * ux * uy + sa * uz
        rj[2] = va * ux * uz - sa * uy
        rj[3] = va * ux * uy - sa * uz
        rj[4] = ca + va * uy * uy
        rj[5] = va * uy * uz + sa * ux
        rj[6] = va * ux * uz + sa * uy
        rj[7] = va * uy * uz - sa * ux
        rj[8] = ca + va * uz * uz
        if kind == _HELICAL:
            d = cst[_PITCH] * theta
            tx, ty, tz = ux * d, uy * d, uz * d
    pl = cst[_PLACEMENT : _PLACEMENT + 12]
    for a in range(3):  # rl = R_M rj, column by column
        for r in range(3):
            rl[r + 3 * a] = (pl[r] * rj[3 * a] + pl[r + 3] * rj[3 * a + 1]
                             + pl[r + 6] * rj[3 * a + 2])  # fmt: skip
    lx = pl[9] + pl[0] * tx + pl[3] * ty + pl[6] * tz  # M_j's translation plus R_M t
    ly = pl[10] + pl[1] * tx + pl[4] * ty + pl[7] * tz
    lz = pl[11] + pl[2] * tx + pl[5] * ty + pl[8] * tz
    for a in range(3):  # oMi_j = oMi_parent (rl, l)
        for r in range(3):
            out[r + 3 * a] = up[r] * rl[3 * a] + up[r + 3] * rl[3 * a + 1] + \
                up[r + 6] * rl[3 * a + 2]  # fmt: skip
    for r in range(3):
        out[9 + r] = up[9 + r] + up[r] * lx + up[r + 3] * ly + up[r + 6] * lz
    # S_j in world axes about the origin: w = R s_w, v = R s_v + p x w
    if kind == _PRISMATIC:
        sv0, sv1, sv2, sw0, sw1, sw2 = ux, uy, uz, 0.0, 0.0, 0.0
    else:
        h = cst[_PITCH]
        sv0, sv1, sv2, sw0, sw1, sw2 = h * ux, h * uy, h * uz, ux, uy, uz
    wx = out[0] * sw0 + out[3] * sw1 + out[6] * sw2
    wy = out[1] * sw0 + out[4] * sw1 + out[7] * sw2
    wz = out[2] * sw0 + out[5] * sw1 + out[8] * sw2
    px, py, pz = out[9], out[10], out[11]
    row[_S] = out[0] * sv0 + out[3] * sv1 + out[6] * sv2 + py * wz - pz * wy
    row[_S + 1] = out[1] * sv0 + out[4] * sv1 + out[7] * sv2 + pz * wx - px * wz
    row[_S + 2] = out[2] * sv0 + out[5] * sv1 + out[8] * sv2 + px * wy - py * wx
    row[_S + 3], row[_S + 4], row[_S + 5] = wx, wy, wz


@njit(cache=True)
def pass_terms(
    index,
    constants,
    gravity6,
    q,
    qdot,
    mass_upper,
    bias,
    joint_jacobians,
    joint_placements,
    joint_velocities,
    joint_bias_accelerations,
    work,
):
    """Write what ``crba(WORLD)`` and ``nonLinearEffects`` would leave at (q, qdot).

    ``mass_upper`` (n, n): D (entries between joints of which neither is an ancestor of the
    other are left as they are: zero in a fresh array); ``bias`` (n,): ``C qdot + G``;
    ``joint_jacobians`` (6, n): ``data.J``; ``joint_placements`` (njoints, 12),
    ``joint_velocities`` and ``joint_bias_accelerations`` (njoints, 6): ``data.oMi``,
    ``data.v``, ``data.a_gf`` (:class:`coopadapt.model.placements.JointKinematics`'s
    layouts). ``index``, ``constants``, ``gravity6``: of :func:`terms_layout`; ``work``: of
    :func:`terms_work`. The recursions are in this module's docstring.
    """
    count, parents, q_index, v_index, nqs, kinds = _index_views(index)
    root = work[0]
    root[:] = 0.0
    for t in range(6):
        root[_A + t] = -gravity6[t]
    identity = joint_placements[0]
    identity[:] = 0.0
    identity[0] = identity[4] = identity[8] = 1.0
    joint_velocities[0, :] = 0.0
    for t in range(6):
        joint_bias_accelerations[0, t] = -gravity6[t]
    rj = np.empty(9)  # X_j's rotation, column-major
    rl = np.empty(9)  # M_j X_j's rotation
    for j in range(1, count):
        row, parent = work[j], work[parents[j]]
        cst = constants[j]
        c = v_index[j]
        _place_joint(cst, kinds[j], nqs[j], q, q_index[j], joint_placements[parents[j]],
                     joint_placements[j], row, rj, rl)  # fmt: skip
        out = joint_placements[j]
        u = qdot[c]
        for t in range(6):
            joint_jacobians[t, c] = row[_S + t]
            row[_V + t] = parent[_V + t] + row[_S + t] * u
        _cross_into(row, _V, _S, _A, u)  # V_j x S_j qdot_j
        for t in range(6):
            row[_A + t] += parent[_A + t]
        # the body's wrench in its axes, then to world axes about the origin
        _to_body(out, row, _V, row, _BODY)
        _to_body(out, row, _A, row, _BODY + 6)
        for t in range(6):
            joint_velocities[j, t] = row[_BODY + t]
            joint_bias_accelerations[j, t] = row[_BODY + 6 + t]
        wrench = row[_F : _F + 6]
        wrench[:] = 0.0
        _add_wrench(cst, _PARAMETERS, row, _BODY, _BODY + 6, 1.0, wrench)
        _wrench_to_world(out, wrench)
        _world_inertia(cst, _PARAMETERS, out, row, _IC)
    for j in range(count - 1, 0, -1):  # leaves first: subtree sums, then D's column j
        row = work[j]
        c = v_index[j]
        total = 0.0
        for t in range(6):
            total += row[_S + t] * row[_F + t]
        bias[c] = total
        force = _inertia_times(row, _IC, row, _S)  # Ic_j S_j
        i = j
        while i > 0:  # D[c_i, c] = S_i^T Ic_j S_j for i = j and its ancestors
            s = work[i]
            total = 0.0
            for t in range(6):
                total += s[_S + t] * force[t]
            mass_upper[v_index[i], c] = total
            mass_upper[c, v_index[i]] = total  # the mirror: D whole, as pin.crba returns it
            i = parents[i]
        mass_upper[c, c] += constants[j, _ARMATURE]
        p = parents[j]
        if p > 0:
            up = work[p]
            for t in range(6):
                up[_F + t] += row[_F + t]
            for t in range(10):
                up[_IC + t] += row[_IC + t]


@njit(cache=True)
def pass_kinematics(
    index, constants, q, qdot, joint_jacobians, joint_jacobian_rates, joint_placements, work
):
    """Write what ``computeJointJacobiansTimeVariation`` leaves at (q, qdot).

    ``joint_jacobians`` and ``joint_jacobian_rates`` (6, n): ``data.J`` and ``data.dJ``
    (WORLD: ``dJ_j = V_j x S_j``, with ``V_j`` the body's spatial velocity in world axes
    about the origin); ``joint_placements`` (njoints, 12): ``data.oMi``. The same forward
    recursion as :func:`pass_terms` (its placements and Jacobian columns are the same
    numbers), without the dynamics; ``index`` and ``constants`` of :func:`terms_layout`,
    ``work`` of :func:`terms_work`.
    """
    count, parents, q_index, v_index, nqs, kinds = _index_views(index)
    work[0, _V : _V + 6] = 0.0
    identity = joint_placements[0]
    identity[:] = 0.0
    identity[0] = identity[4] = identity[8] = 1.0
    rj = np.empty(9)  # X_j's rotation, column-major
    rl = np.empty(9)  # M_j X_j's rotation
    for j in range(1, count):
        row, parent = work[j], work[parents[j]]
        c = v_index[j]
        _place_joint(constants[j], kinds[j], nqs[j], q, q_index[j],
                     joint_placements[parents[j]], joint_placements[j], row, rj, rl)  # fmt: skip
        u = qdot[c]
        for t in range(6):
            joint_jacobians[t, c] = row[_S + t]
            row[_V + t] = parent[_V + t] + row[_S + t] * u
        _cross_into(row, _V, _S, _BODY, 1.0)  # V_j x S_j
        for t in range(6):
            joint_jacobian_rates[t, c] = row[_BODY + t]
