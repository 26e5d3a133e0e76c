"""Closed-chain forward and inverse dynamics of k robots welded to one load (a KKT solve).

Unknowns: the joint accelerations qdd (n), the load acceleration xdd (m) and the wrenches
F_e (m k) applied by the robots on the load at their grasp points (world axes):

    D qdd + J_e^T F_e               = tau - (C qdot + G)          robots, Eq. (3)
    M xdd            - G F_e        = -(N xdot + G_l)            load,   Eq. (7)
    J_e qdd - G^T xdd               = c - Jdot_e qdot            rigid grasps, Eq. (15) d/dt

with ``c_i = [w x (w x r_i); 0]`` (task rows): the acceleration of the grasp point from the
rotation of r_i. The matrix is symmetric; it is regular when every J_e has full row rank.
:func:`forward_dynamics` solves it with :func:`coopadapt.kernels.closed_chain.kkt_solve`
(the Schur complement of the wrenches), the solve the plant's KKT backend runs.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from coopadapt.errors import NonFiniteError, SingularJacobianError
from coopadapt.kernels.closed_chain import kkt_solve
from coopadapt.model.grasp import (
    grasp_matrix_from_offsets,
    grasp_matrix_pinv,
    internal_force_projector,
)
from coopadapt.model.load import RigidLoad
from coopadapt.model.system import SINGULAR_BOUND, SINGULAR_THRESHOLD, CooperativeSystem
from coopadapt.spatial import cross

__all__ = [
    "ClosedChainTerms",
    "ClosedChainAccelerations",
    "closed_chain_terms",
    "forward_dynamics",
    "inverse_dynamics",
]


class ClosedChainTerms(NamedTuple):
    """Everything the KKT system needs at one state."""

    mass_matrix: np.ndarray  # block-diagonal D, (n, n)
    bias: np.ndarray  # C qdot + G, (n,)
    jacobian: np.ndarray  # block-diagonal J_e, (m k, n)
    drift: np.ndarray  # Jdot_e qdot, (m k,)
    load_mass_matrix: np.ndarray  # M, (m, m)
    load_bias: np.ndarray  # N xdot + G_l, (m,)
    grasp_matrix: np.ndarray  # G, (m, m k)
    rotation_drift: np.ndarray  # c, (m k,)
    load_rotation: np.ndarray  # R, (3, 3)
    load_position: np.ndarray  # p, (3,)
    load_twist: np.ndarray  # xdot, task rows, (m,)
    joint_starts: np.ndarray  # robot i's joints start at joint_starts[i], (k + 1,)


class ClosedChainAccelerations(NamedTuple):
    """The solution of the KKT system."""

    qdd: np.ndarray  # (n,)
    load_acceleration: np.ndarray  # xdd, task rows, (m,)
    wrenches: np.ndarray  # F_e, stacked [f; eta] per grasp, world axes, (m k,)


def closed_chain_terms(
    system: CooperativeSystem, load: RigidLoad, datas, q: np.ndarray, qdot: np.ndarray
) -> ClosedChainTerms:
    """Evaluate D, C qdot + G, J_e, Jdot_e qdot, M, N xdot + G_l, G and c at (q, qdot)."""
    task = system.task
    m, n, k = task.dim, system.nv, system.n_robots
    d_all = np.zeros((n, n))
    j_all = np.zeros((m * k, n))
    bias = np.empty(n)
    drift = np.empty(m * k)
    for i, (robot, data, s) in enumerate(zip(system.robots, datas, system.slices, strict=True)):
        terms = robot.dynamics_terms(data, q[s], qdot[s])
        d_all[s, s] = terms.mass_matrix
        j_all[i * m : (i + 1) * m, s] = task.select(terms.jacobian)
        bias[s] = terms.bias
        drift[i * m : (i + 1) * m] = task.select(terms.drift)
        if i == 0:
            load_pose = terms.grasp_pose * system.transform_load_to_grasp0
            rotation = load_pose.rotation
            offsets = system.grasp_offsets(rotation)  # (k, 3)
            twist6 = system.load_twist_from_grasp(terms.jacobian @ qdot[s], offsets[0])
    w = twist6[3:]
    rotation_drift = np.zeros(6 * k)
    for i, r in enumerate(offsets):
        rotation_drift[6 * i : 6 * i + 3] = cross(w, cross(w, r))
    if not task.is_full:
        rotation_drift = rotation_drift[system.task_columns]
    return ClosedChainTerms(
        d_all,
        bias,
        j_all,
        drift,
        task.select_square(load.mass_matrix(rotation)),
        task.select(load.bias_wrench(rotation, twist6, system.gravity)),
        grasp_matrix_from_offsets(offsets, task, system.task_columns),
        rotation_drift,
        rotation,
        load_pose.translation.copy(),
        task.select(twist6),
        np.array([0] + [s.stop for s in system.slices], dtype=np.int64),
    )


def forward_dynamics(
    terms: ClosedChainTerms, tau: np.ndarray, load_wrench: np.ndarray | None = None
) -> ClosedChainAccelerations:
    """Solve the KKT system above for (qdd, xdd, F_e) under joint torques ``tau`` (N m, N).

    ``load_wrench`` (task rows, world axes, about the load frame origin) is an external
    wrench on the load, added to the right side of its equation.

    Raises
    ------
    NonFiniteError
        If the state or the torques hold non-finite numbers.
    SingularJacobianError
        If a robot's grasp Jacobian is singular (its smallest singular value below
        ``SINGULAR_THRESHOLD``, assumption A4) or the KKT matrix is.
    """
    m = terms.load_mass_matrix.shape[0]
    load_rhs = np.zeros(m) if load_wrench is None else np.asarray(load_wrench, dtype=float)
    args = (
        terms.mass_matrix,
        terms.bias,
        terms.jacobian,
        terms.drift,
        terms.load_mass_matrix,
        terms.load_bias,
        terms.grasp_matrix,
        terms.rotation_drift,
        np.asarray(tau, dtype=float),
        load_rhs,
    )
    if not all(np.isfinite(a).all() for a in args):
        raise NonFiniteError("the closed-chain dynamics met non-finite numbers")
    qdd, xdd, wrenches, ok = kkt_solve(terms.joint_starts, *args, SINGULAR_BOUND)
    if not ok:  # name the robot whose Jacobian block is closest to singular
        starts, m = terms.joint_starts, terms.load_mass_matrix.shape[0]
        blocks = list(zip(starts[:-1], starts[1:], strict=True))
        raise SingularJacobianError.worst_of(
            [f"robot {i}" for i in range(len(blocks))],
            [terms.jacobian[i * m : (i + 1) * m, a:b] for i, (a, b) in enumerate(blocks)],
            SINGULAR_THRESHOLD,
        )
    return ClosedChainAccelerations(qdd, xdd, wrenches)


def inverse_dynamics(
    terms: ClosedChainTerms,
    qdd: np.ndarray,
    load_acceleration: np.ndarray,
    internal_wrench: np.ndarray,
    grasp_weight: np.ndarray | None = None,
) -> np.ndarray:
    """Joint torques that produce a consistent (qdd, xdd) with the given internal wrench.

    ``F_e = G^+ (M xdd + N xdot + G_l) + (I - G^+ G) F_I``, ``tau = D qdd + C qdot + G + J_e^T
    F_e``; only the internal part of ``internal_wrench`` counts (Eq. 16). ``qdd`` and ``xdd``
    must satisfy the grasp acceleration constraint; the forward dynamics then returns them
    and ``F_e`` exactly.
    """
    g_pinv = grasp_matrix_pinv(terms.grasp_matrix, grasp_weight)
    load_wrench = terms.load_mass_matrix @ load_acceleration + terms.load_bias
    wrenches = g_pinv @ load_wrench + internal_force_projector(terms.grasp_matrix, g_pinv) @ (
        internal_wrench
    )
    return terms.mass_matrix @ qdd + terms.bias + terms.jacobian.T @ wrenches
