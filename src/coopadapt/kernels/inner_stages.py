"""An RK4 step of the closed chain as one compiled call, no Pinocchio or Python between stages.

A plant step (:func:`coopadapt.plant.integrate.rk4_step`) evaluates the closed-chain
accelerations at four states. The first, the step's start, shares its terms and factors
with the grasp check and the sensors; the other three are new states that nothing
else reads. :func:`rk4_inner_stages` evaluates those three in one call: at each, the terms a
Pinocchio pass would leave (:func:`coopadapt.kernels.rigid_body.pass_terms`), then the KKT
solve (:func:`coopadapt.kernels.kkt_factors.chain_solve`), and at the end RK4's update, the
same arithmetic as :func:`~coopadapt.kernels.integrate.rk4_point` and
:func:`~coopadapt.kernels.integrate.rk4_combine`. :func:`rk4_step_checked` is the whole
step: the first stage's solve at the start (its terms given, its factors shared when
already made), the three inner stages, then the end state's terms in the start's arrays,
its factors and the grasp check there (:func:`~coopadapt.kernels.kkt_factors.chain_closure`'s
numbers), which the next step, the sensors and the grasp projection's test read.
:func:`rk4_replay` runs such steps one after another under a torque sequence
(:meth:`coopadapt.plant.Plant.replay`), stopping where the grasp projection or a failed step
needs Python.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coopadapt.kernels.integrate import rk4_combine_into, rk4_point
from coopadapt.kernels.kkt_factors import (
    chain_factor,
    chain_factored_closure,
    chain_resolve,
    chain_solve,
    robots_regular,
)
from coopadapt.kernels.linalg import max_abs
from coopadapt.kernels.rigid_body import pass_terms

__all__ = ["rk4_inner_stages", "rk4_step_checked", "rk4_replay"]


@njit(cache=True)
def rk4_inner_stages(
    terms_index,
    terms_constants,
    gravity6,
    chain_index,
    chain_constants,
    q,
    qdot,
    h,
    tau,
    load_wrench6,
    points,
    rates,
    mass_upper,
    bias,
    joint_jacobians,
    joint_placements,
    joint_velocities,
    joint_bias_accelerations,
    grasps,
    chain_work,
    terms_work,
    end,
):
    """Stages 2-4 of an RK4 step of ``h`` seconds under ``tau`` held, then the update.

    ``rates[0]``: the first stage's row (qdd first), already solved; ``points`` (3, 2, n)
    and ``rates[1:]`` receive the inner stages' states and rows, ``end`` (2, n) the step's
    ``[q; qdot]``. The arrays from ``mass_upper`` to ``chain_work`` are the solve's own (as
    :func:`~coopadapt.kernels.kkt_factors.chain_solve` reads them), ``terms_work`` the
    recursions' scratch. Returns 0 when all three stages solved, else the failing stage's
    :func:`~coopadapt.kernels.kkt_factors.chain_solve` status (1: the factorisation failed,
    2: qdd not finite), with ``end`` unwritten.
    """
    n = q.size
    for stage in range(3):
        scale = h if stage == 2 else 0.5 * h
        rate_q = qdot if stage == 0 else points[stage - 1, 1]
        q_s, qdot_s = points[stage, 0], points[stage, 1]
        rk4_point(q, qdot, rate_q, rates[stage, :n], scale, q_s, qdot_s)
        pass_terms(terms_index, terms_constants, gravity6, q_s, qdot_s, mass_upper, bias,
                   joint_jacobians, joint_placements, joint_velocities,
                   joint_bias_accelerations, terms_work)  # fmt: skip
        status = chain_solve(chain_index, chain_constants, qdot_s, mass_upper, bias,
                             joint_jacobians, joint_placements, joint_velocities,
                             joint_bias_accelerations, grasps, chain_work, tau, load_wrench6,
                             rates[stage + 1], False)  # fmt: skip
        if status != 0:
            return status
    rk4_combine_into(q, qdot, points[0, 1], points[1, 1], points[2, 1], rates[0, :n],
                     rates[1, :n], rates[2, :n], rates[3, :n], h, end)  # fmt: skip
    return 0


@njit(cache=True)
def rk4_step_checked(
    terms_index,
    terms_constants,
    gravity6,
    chain_index,
    chain_constants,
    q,
    qdot,
    h,
    tau,
    load_wrench6,
    factored,
    grasp_to_load,
    state_mass_upper,
    state_bias,
    state_joint_jacobians,
    state_joint_placements,
    state_joint_velocities,
    state_joint_bias_accelerations,
    state_grasps,
    state_work,
    points,
    rates,
    mass_upper,
    bias,
    joint_jacobians,
    joint_placements,
    joint_velocities,
    joint_bias_accelerations,
    grasps,
    chain_work,
    terms_work,
    end,
    check,
    state_qdot,
):
    """A whole RK4 step of ``h`` seconds under ``tau`` held; the grasp check and factors at its end.

    The ``state_`` arrays hold the terms at (q, qdot) (as
    :func:`~coopadapt.kernels.rigid_body.pass_terms` leaves them) and ``state_work`` their
    factors where ``factored``; the first stage factors there if not (with the A4 test), and
    solves into ``rates[0]``. Then :func:`rk4_inner_stages` in its own arrays (``points`` to
    ``terms_work``, ``end``). Then the terms at the end state overwrite the ``state_``
    arrays, ``state_work`` receives the end state's factors, with the A4 test, which the
    next solve there (the sensors' sample, the next step's first stage) shares, and ``check``
    (2,) the grasp check there (:func:`~coopadapt.kernels.kkt_factors.chain_closure`'s
    numbers, from the factorisation's grasp placements and Jacobians:
    :func:`~coopadapt.kernels.kkt_factors.chain_factored_closure`): the largest grasp pose
    error (m, rad) and velocity mismatch (m/s, rad/s), with ``grasp_to_load`` (k, 4, 4);
    ``state_qdot`` (n,) the end state's qdot, which the ``state_`` terms are now of. The
    end's factors would otherwise be made by that next solve, in a library of its own: here
    they run in this call's code, warm in the cache.

    Returns 0 when done; 4 when done but the end state's factorisation failed or a robot is
    singular there (its terms and check stand, not its factors: the next solve there fails
    as it would have); 1 or 2 when the first stage's factorisation failed (or a robot is
    singular there) or its qdd was not finite, the ``state_`` arrays then unchanged but
    ``state_work``; the failing inner stage's status plus 10, or 3 where the stages solved
    but ``end`` is not finite, the ``state_`` arrays then unchanged and ``state_work``
    holding the start's factors; ``check`` and ``state_qdot`` are written only on 0 and 4.
    """
    if not factored:
        if not chain_factor(chain_index, chain_constants, qdot, state_mass_upper, state_bias,
                            state_joint_jacobians, state_joint_placements,
                            state_joint_velocities, state_joint_bias_accelerations,
                            state_grasps, state_work):  # fmt: skip
            return 1
        if not robots_regular(chain_index, chain_constants, state_work):
            return 1
    if not chain_resolve(chain_index, state_work, tau, load_wrench6, rates[0]):
        return 2
    status = rk4_inner_stages(terms_index, terms_constants, gravity6, chain_index,
                              chain_constants, q, qdot, h, tau, load_wrench6, points, rates,
                              mass_upper, bias, joint_jacobians, joint_placements,
                              joint_velocities, joint_bias_accelerations, grasps, chain_work,
                              terms_work, end)  # fmt: skip
    if status != 0:
        return 10 + status
    if not max_abs(end) < np.inf:  # NaN fails the comparison too
        return 3
    q_end, qdot_end = end[0], end[1]
    pass_terms(terms_index, terms_constants, gravity6, q_end, qdot_end, state_mass_upper,
               state_bias, state_joint_jacobians, state_joint_placements,
               state_joint_velocities, state_joint_bias_accelerations, terms_work)  # fmt: skip
    end_factored = chain_factor(chain_index, chain_constants, qdot_end, state_mass_upper,
                                state_bias, state_joint_jacobians, state_joint_placements,
                                state_joint_velocities, state_joint_bias_accelerations,
                                state_grasps, state_work)  # fmt: skip
    # the grasp check from the grasp placements and Jacobians the factorisation just made
    pose_error, mismatch = chain_factored_closure(
        chain_index, chain_constants, qdot_end, state_work, grasp_to_load, state_grasps
    )
    check[0] = pose_error
    check[1] = mismatch
    state_qdot[:] = qdot_end
    if not end_factored:
        return 4
    if not robots_regular(chain_index, chain_constants, state_work):
        return 4
    return 0


@njit(cache=True)
def rk4_replay(
    terms_index,
    terms_constants,
    gravity6,
    chain_index,
    chain_constants,
    torques,
    divisions,
    h,
    load_wrench6,
    tolerance,
    first,
    factored,
    grasp_to_load,
    state_mass_upper,
    state_bias,
    state_joint_jacobians,
    state_joint_placements,
    state_joint_velocities,
    state_joint_bias_accelerations,
    state_grasps,
    state_work,
    points,
    rates,
    mass_upper,
    bias,
    joint_jacobians,
    joint_placements,
    joint_velocities,
    joint_bias_accelerations,
    grasps,
    chain_work,
    terms_work,
    current,
    end,
    check,
    state_qdot,
    ends,
):
    """:func:`rk4_step_checked` over steps ``first``, ``first + 1``, ... of a torque sequence.

    Step s holds ``torques[s // divisions]`` (N, n) for ``h`` seconds: ``divisions`` steps a
    period. ``current`` (2, n): ``[q; qdot]`` at the start of step ``first``, whose terms the
    ``state_`` arrays hold (with their factors where ``factored``); each step's end becomes
    ``current``, and the end of period j's last step ``ends[j + 1]`` (N + 1, 2, n).
    ``points`` to ``terms_work``, ``end``, ``check`` and ``state_qdot``: as
    :func:`rk4_step_checked` takes them; ``grasp_to_load`` too.

    Returns ``(s, status)``: ``(N divisions, 0)`` when every step is done; ``(s, -1)`` when
    the step before s ended with a grasp pose error or velocity mismatch above ``tolerance``
    (or NaN), ``current`` then holding that end for the grasp projection; ``(s, status)``
    when step s failed with :func:`rk4_step_checked`'s status, ``current`` then still its
    start. Each step's end factors serve the next step's first stage.
    """
    total = torques.shape[0] * divisions
    s = first
    while s < total:
        j = s // divisions
        status = rk4_step_checked(terms_index, terms_constants, gravity6, chain_index,
                                  chain_constants, current[0], current[1], h, torques[j],
                                  load_wrench6, factored, grasp_to_load, state_mass_upper,
                                  state_bias, state_joint_jacobians, state_joint_placements,
                                  state_joint_velocities, state_joint_bias_accelerations,
                                  state_grasps, state_work, points, rates, mass_upper, bias,
                                  joint_jacobians, joint_placements, joint_velocities,
                                  joint_bias_accelerations, grasps, chain_work, terms_work, end,
                                  check, state_qdot)  # fmt: skip
        if status != 0 and status != 4:
            return s, status
        factored = status == 0  # the next step's start is this end
        current[:] = end
        s += 1
        if s % divisions == 0:
            ends[j + 1] = end
        if not (check[0] <= tolerance and check[1] <= tolerance):
            return s, -1
    return s, 0
