"""The polarised robot regressor's two products by one Newton-Euler recursion, never forming it.

The controller needs ``Y_r Phat_r`` (Eq. 43) and ``Y_r^T s_r`` (Eq. 45) of the polarised
regressor ``Y_r = Y(q, u_+, a_r) - Y_0(q, u_-, 0)``, ``u_+- = (qdot +- v_r) / 2``
(:func:`coopadapt.model.robot.polarised_regressor_terms`, two Pinocchio passes that build
an (n, 10 n) matrix). Both products follow from the bodies' motions alone. With ``S_j`` the
world-frame motion subspace of joint j (a column of Pinocchio's ``data.J``, ``[linear;
angular]`` about the world origin) and ``lambda(j)`` its parent, the forward pass gives each
body's spatial velocity and acceleration in world axes (Featherstone's recursion; ``S_j`` is
constant in body j's axes, so its rate is ``v_j x S_j``):

    v_j = v_lambda(j) + S_j u_j,   a_j = a_lambda(j) + S_j udot_j + v_j x (S_j u_j),

from ``a_0 = -g`` (with gravity: ``Y``) or ``a_0 = 0`` (without: ``Y_0``). Body j's wrench
under its ten parameters ``pi_j`` (Pinocchio's order: m, m c, the inertia about the joint
frame's origin) is ``f_j = Phi_j pi_j = I_j a_j + v_j x* I_j v_j``, linear in ``pi_j``, and
the torque is ``tau_i = S_i^T sum_{j in subtree(i)} f_j``: that is ``Y Phat``. By virtual
power, ``s^T Y pi = sum_j w_j^T f_j`` with ``w_j`` body j's velocity under the joint
velocities s, so body j's block of ``Y^T s`` is ``c(w_j, a_j) - c(v_j x w_j, v_j)``, where
``c(x, y)`` (10,) is the coefficient vector of the bilinear form ``x^T I(pi) y = c(x, y) .
pi`` (using ``w^T (v x* h) = -(v x w)^T h``). The polarised products are the with-gravity
terms at ``(u_+, a_r)`` less the weightless ones at ``(u_-, 0)``.

One joint, one velocity: the recursion covers joints of one degree of freedom whose motion
subspace is constant in their own axes (revolute, prismatic and helical, aligned or not,
bounded or not: :data:`RECURSIVE_JOINTS`); a model with any other joint (spherical,
planar, free-flyer, composite, mimic) keeps Pinocchio's regressor.
Both products are compared with Pinocchio's regressor in ``tests/test_newton_euler.py``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numba import njit

__all__ = [
    "RECURSIVE_JOINTS",
    "recursion_index",
    "recursion_work",
    "polarised_products",
]

#: Pinocchio's joint models that the recursion covers (one velocity, a motion subspace fixed
#: in the joint's own axes)
RECURSIVE_JOINTS = frozenset(
    f"JointModel{name}"
    for name in (
        "RX", "RY", "RZ", "RevoluteUnaligned", "RUBX", "RUBY", "RUBZ",
        "RevoluteUnboundedUnaligned", "PX", "PY", "PZ", "PrismaticUnaligned",
        "HX", "HY", "HZ", "HelicalUnaligned",
    )
)  # fmt: skip

_MOTIONS = 5  # per joint, world axes: v_+, a_+, v_-, a_-, w (each [linear; angular])
_WORK_WIDTH = 6 * _MOTIONS + 6  # and the subtree's wrench


def recursion_index(model: pin.Model, n_parameters: int) -> np.ndarray | None:
    """``[njoints, parents (njoints), velocity index (njoints)]`` for the recursion, or None.

    None where a joint is not one of :data:`RECURSIVE_JOINTS` or the parameters are not ten
    per joint (``n_parameters != 10 (njoints - 1)``): the caller then uses Pinocchio's
    regressor. The parameters are assumed in the joints' order, joint j's ten at
    ``10 (j - 1)``, as Pinocchio's regressor lays out its columns.
    """
    count = model.njoints
    if n_parameters != 10 * (count - 1) or model.nv != count - 1:
        return None
    for j in range(1, count):
        if model.joints[j].shortname() not in RECURSIVE_JOINTS:
            return None
    parents = [int(model.parents[j]) for j in range(count)]
    velocities = [-1] + [int(model.idx_vs[j]) for j in range(1, count)]
    return np.array([count, *parents, *velocities], dtype=np.int64)


def recursion_work(index: np.ndarray) -> np.ndarray:
    """The scratch of :func:`polarised_products` for the model of ``index``: (njoints, 36)."""
    return np.zeros((int(index[0]), _WORK_WIDTH))


@njit(cache=True, inline="always")
def _cross_into(motion, a, b, out, c):
    """``motion[out] = motion[a] x motion[b] * c`` in place, spatial motions ``[v; w]`` (6,)."""
    av0, av1, av2, aw0, aw1, aw2 = motion[a], motion[a + 1], motion[a + 2], motion[a + 3], \
        motion[a + 4], motion[a + 5]  # fmt: skip
    bv0, bv1, bv2, bw0, bw1, bw2 = motion[b], motion[b + 1], motion[b + 2], motion[b + 3], \
        motion[b + 4], motion[b + 5]  # fmt: skip
    motion[out] = c * (aw1 * bv2 - aw2 * bv1 + av1 * bw2 - av2 * bw1)
    motion[out + 1] = c * (aw2 * bv0 - aw0 * bv2 + av2 * bw0 - av0 * bw2)
    motion[out + 2] = c * (aw0 * bv1 - aw1 * bv0 + av0 * bw1 - av1 * bw0)
    motion[out + 3] = c * (aw1 * bw2 - aw2 * bw1)
    motion[out + 4] = c * (aw2 * bw0 - aw0 * bw2)
    motion[out + 5] = c * (aw0 * bw1 - aw1 * bw0)


@njit(cache=True, inline="always")
def _to_body(placement, world, at, body, to):
    """``body[to:to + 6]``: the world-axes motion ``world[at:at + 6]`` in the joint's axes.

    ``placement`` (12,): the joint's rotation R (column-major) and position p;
    ``w_b = R^T w``, ``v_b = R^T (v - p x w)``.
    """
    px, py, pz = placement[9], placement[10], placement[11]
    wx, wy, wz = world[at + 3], world[at + 4], world[at + 5]
    vx = world[at] - (py * wz - pz * wy)
    vy = world[at + 1] - (pz * wx - px * wz)
    vz = world[at + 2] - (px * wy - py * wx)
    for c in range(3):  # column c of R
        r0, r1, r2 = placement[3 * c], placement[3 * c + 1], placement[3 * c + 2]
        body[to + c] = r0 * vx + r1 * vy + r2 * vz
        body[to + 3 + c] = r0 * wx + r1 * wy + r2 * wz


@njit(cache=True, inline="always")
def _wrench_to_world(placement, wrench):
    """``wrench`` (6,), in the joint's axes about its origin, to world axes about the origin.

    ``placement`` (12,): the joint's rotation R (column-major) and position p;
    ``f = R f_b``, ``n = R n_b + p x f``.
    """
    f0, f1, f2, n0, n1, n2 = wrench[0], wrench[1], wrench[2], wrench[3], wrench[4], wrench[5]
    px, py, pz = placement[9], placement[10], placement[11]
    for t in range(3):  # row t of R
        r0, r1, r2 = placement[t], placement[3 + t], placement[6 + t]
        wrench[t] = r0 * f0 + r1 * f1 + r2 * f2
        wrench[3 + t] = r0 * n0 + r1 * n1 + r2 * n2
    fx, fy, fz = wrench[0], wrench[1], wrench[2]
    wrench[3] += py * fz - pz * fy
    wrench[4] += pz * fx - px * fz
    wrench[5] += px * fy - py * fx


@njit(cache=True, inline="always")
def _inertia_times(pi, o, body, y):
    """``I(pi[o:o + 10]) body[y:y + 6]`` in the joint's axes, as six numbers.

    ``I y = [m y_v - h x y_w; h x y_v + Ibar y_w]`` with ``h = m c`` and ``Ibar`` the inertia
    about the frame's origin.
    """
    m, hx, hy, hz = pi[o], pi[o + 1], pi[o + 2], pi[o + 3]
    ixx, ixy, iyy, ixz, iyz, izz = pi[o + 4], pi[o + 5], pi[o + 6], pi[o + 7], pi[o + 8], \
        pi[o + 9]  # fmt: skip
    y0, y1, y2, y3, y4, y5 = body[y], body[y + 1], body[y + 2], body[y + 3], body[y + 4], \
        body[y + 5]  # fmt: skip
    return (
        m * y0 - (hy * y5 - hz * y4),
        m * y1 - (hz * y3 - hx * y5),
        m * y2 - (hx * y4 - hy * y3),
        hy * y2 - hz * y1 + ixx * y3 + ixy * y4 + ixz * y5,
        hz * y0 - hx * y2 + ixy * y3 + iyy * y4 + iyz * y5,
        hx * y1 - hy * y0 + ixz * y3 + iyz * y4 + izz * y5,
    )


@njit(cache=True, inline="always")
def _add_wrench(pi, o, body, v, a, sign, wrench):
    """``wrench += sign (I a + v x* I v)`` in the joint's axes, I = I(pi[o:o + 10]).

    ``v x* f = [w x f_l; w x f_n + v_l x f_l]`` for ``v = [v_l; w]``.
    """
    f0, f1, f2, n0, n1, n2 = _inertia_times(pi, o, body, a)
    g0, g1, g2, k0, k1, k2 = _inertia_times(pi, o, body, v)
    v0, v1, v2, v3, v4, v5 = body[v], body[v + 1], body[v + 2], body[v + 3], body[v + 4], \
        body[v + 5]  # fmt: skip
    wrench[0] += sign * (f0 + v4 * g2 - v5 * g1)
    wrench[1] += sign * (f1 + v5 * g0 - v3 * g2)
    wrench[2] += sign * (f2 + v3 * g1 - v4 * g0)
    wrench[3] += sign * (n0 + v4 * k2 - v5 * k1 + v1 * g2 - v2 * g1)
    wrench[4] += sign * (n1 + v5 * k0 - v3 * k2 + v2 * g0 - v0 * g2)
    wrench[5] += sign * (n2 + v3 * k1 - v4 * k0 + v0 * g1 - v1 * g0)


@njit(cache=True, inline="always")
def _add_coefficients(body, x, y, sign, out, o):
    """``out[o:o + 10] += sign c(x, y)``: ``x^T I(pi) y = c(x, y) . pi`` in the joint's axes."""
    x0, x1, x2, x3, x4, x5 = body[x], body[x + 1], body[x + 2], body[x + 3], body[x + 4], \
        body[x + 5]  # fmt: skip
    y0, y1, y2, y3, y4, y5 = body[y], body[y + 1], body[y + 2], body[y + 3], body[y + 4], \
        body[y + 5]  # fmt: skip
    out[o] += sign * (x0 * y0 + x1 * y1 + x2 * y2)
    out[o + 1] += sign * (x1 * y5 - x2 * y4 + y1 * x5 - y2 * x4)  # x_v x y_w + y_v x x_w
    out[o + 2] += sign * (x2 * y3 - x0 * y5 + y2 * x3 - y0 * x5)
    out[o + 3] += sign * (x0 * y4 - x1 * y3 + y0 * x4 - y1 * x3)
    out[o + 4] += sign * (x3 * y3)
    out[o + 5] += sign * (x3 * y4 + x4 * y3)
    out[o + 6] += sign * (x4 * y4)
    out[o + 7] += sign * (x3 * y5 + x5 * y3)
    out[o + 8] += sign * (x4 * y5 + x5 * y4)
    out[o + 9] += sign * (x5 * y5)


@njit(cache=True)
def polarised_products(
    index,
    gravity6,
    joint_jacobians,
    joint_placements,
    half_sum,
    half_difference,
    acceleration,
    s,
    parameters,
    work,
    y_p,
    y_s,
):
    """``y_p = Y_r parameters`` (n,) and ``y_s = Y_r^T s`` (p,), written whole.

    ``Y_r = Y(q, half_sum, acceleration) - Y_0(q, half_difference, 0)``; ``index``: of
    :func:`recursion_index`; ``gravity6``: the model's gravity ``[linear; angular]``;
    ``joint_jacobians``: Pinocchio's ``data.J`` (6, n, world axes) and ``joint_placements``
    (njoints, 12): ``data.oMi``, both at q (a Jacobians' pass); ``work``: of
    :func:`recursion_work`. The recursion is in this module's docstring.
    """
    count = index[0]
    parents = index[1 : 1 + count]
    velocities = index[1 + count : 1 + 2 * count]
    vp, ap, vm, am, w, wrench_at = 0, 6, 12, 18, 24, 30  # offsets in a work row
    root = work[0]
    root[:] = 0.0
    for t in range(6):
        root[ap + t] = -gravity6[t]
    body = np.empty(36)  # the row's five motions in the joint's axes, then v x w
    for j in range(1, count):
        row = work[j]
        parent = work[parents[j]]
        c = velocities[j]
        u_p, u_m, u_s, u_a = half_sum[c], half_difference[c], s[c], acceleration[c]
        for t in range(6):
            col = joint_jacobians[t, c]
            row[vp + t] = parent[vp + t] + col * u_p
            row[vm + t] = parent[vm + t] + col * u_m
            row[w + t] = parent[w + t] + col * u_s
            row[wrench_at + t] = col  # S_j, for the cross products below
        _cross_into(row, vp, wrench_at, ap, u_p)  # v_j x S_j u_j
        _cross_into(row, vm, wrench_at, am, u_m)
        for t in range(6):
            row[ap + t] += parent[ap + t] + joint_jacobians[t, c] * u_a
            row[am + t] += parent[am + t]
        placement = joint_placements[j]
        for r in range(_MOTIONS):
            _to_body(placement, row, 6 * r, body, 6 * r)
        o = 10 * (j - 1)
        for t in range(10):
            y_s[o + t] = 0.0
        wrench = row[wrench_at:]
        wrench[:] = 0.0
        for sign, v, a in ((1.0, vp, ap), (-1.0, vm, am)):
            _add_wrench(parameters, o, body, v, a, sign, wrench)
            _cross_into(body, v, w, 30, 1.0)  # v x w, in the joint's axes
            _add_coefficients(body, w, a, sign, y_s, o)
            _add_coefficients(body, 30, v, -sign, y_s, o)
        _wrench_to_world(placement, wrench)
    for j in range(count - 1, 0, -1):  # the subtrees' wrenches, leaves first
        wrench = work[j, wrench_at:]
        c = velocities[j]
        total = 0.0
        for t in range(6):
            total += joint_jacobians[t, c] * wrench[t]
        y_p[c] = total
        if parents[j] > 0:
            parent = work[parents[j], wrench_at:]
            for t in range(6):
                parent[t] += wrench[t]
