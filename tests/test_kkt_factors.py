"""The factored closed-chain solve (kernels/kkt_factors.py) against the KKT system it solves.

The reference is the whole KKT matrix of :mod:`coopadapt.plant.dynamics`, assembled in NumPy
from the terms that :func:`coopadapt.plant.dynamics.closed_chain_terms` builds on its own
(Pinocchio's frame Jacobians and accelerations, the load's Newton-Euler terms) and solved by
``numpy.linalg.solve``: neither the Schur complement nor the Cholesky factors of the kernel.
"""

from __future__ import annotations

import numpy as np
import pytest

from coopadapt.bench.systems import pandas_around_load
from coopadapt.errors import SingularJacobianError
from coopadapt.kernels.kkt_layout import (
    WORK_FIELDS,
    constant_views,
    index_views,
    pack_constants,
    pack_index,
    pose_row,
    work_shape,
    work_views,
)
from coopadapt.plant.plant import Plant, PlantState
from systems import box_load, two_pandas, two_planar_arms, two_ppp_robots

SYSTEMS = {
    "two-pandas": two_pandas,
    "three-pandas": lambda: pandas_around_load(3),  # the spatial load path over k = 3 grasps
    "two-planar-3r": two_planar_arms,
    "two-ppp": two_ppp_robots,
}
# measured: at most 1.4e-14 of the largest entry over 10 seeds per system (a dense LU
# against the Schur complement with Cholesky factors); a wrong sign of any term moves it O(1)
RTOL = 1e-12


def _dense_kkt(terms, tau, load_wrench):
    """``[qdd, xdd, F_e]`` from the whole KKT matrix, ``numpy.linalg.solve``."""
    d, jac, m_load, g = (
        terms.mass_matrix,
        terms.jacobian,
        terms.load_mass_matrix,
        terms.grasp_matrix,
    )
    n, m, mk = d.shape[0], m_load.shape[0], jac.shape[0]
    kkt = np.zeros((n + m + mk, n + m + mk))
    kkt[:n, :n] = d  # D qdd + J^T F = tau - h
    kkt[:n, n + m :] = jac.T
    kkt[n : n + m, n : n + m] = m_load  # M xdd - G F = w - b_o
    kkt[n : n + m, n + m :] = -g
    kkt[n + m :, :n] = jac  # J qdd - G^T xdd = c - Jdot qdot
    kkt[n + m :, n : n + m] = -g.T
    rhs = np.concatenate(
        [tau - terms.bias, load_wrench - terms.load_bias, terms.rotation_drift - terms.drift]
    )
    return np.linalg.solve(kkt, rhs)


def _random_state(plant, q0, pose, rng):
    state = plant.initial_state(pose, q0, 0.3 * rng.standard_normal(plant.system.task.dim))
    tau = plant.holding_torques(state, np.zeros(plant.system.task.dim * plant.system.n_robots))
    return state, tau + rng.standard_normal(tau.size)


@pytest.mark.parametrize("fresh", [False, True], ids=["two-calls", "one-call"])
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_factored_solve_equals_the_dense_kkt_solve(name, seed, fresh):
    """Both paths: the factors then the substitutions, and ``chain_solve`` (RK4's stages)."""
    system, q0, pose = SYSTEMS[name]()
    plant = Plant(system, box_load())
    rng = np.random.default_rng(seed)
    state, tau = _random_state(plant, q0, pose, rng)
    wrench6 = rng.standard_normal(6)
    ours = plant._chain.solve(state.q, state.qdot, tau, wrench6, fresh=fresh)
    expected = _dense_kkt(plant.terms(state), tau, system.task.select(wrench6))
    got = np.concatenate(ours)
    np.testing.assert_allclose(got, expected, rtol=0, atol=RTOL * np.abs(expected).max())


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_a_second_torque_at_one_state_reuses_the_factors_bit_for_bit(name):
    """The sensors' solve and RK4's first stage share a factorisation: same numbers as fresh."""
    system, q0, pose = SYSTEMS[name]()
    rng = np.random.default_rng(3)
    shared, fresh = Plant(system, box_load()), Plant(system, box_load())
    state, tau = _random_state(shared, q0, pose, rng)
    other = tau + rng.standard_normal(tau.size)
    shared._chain.solve(state.q, state.qdot, tau)  # factors the state
    again = shared._chain.solve(state.q, state.qdot, other)
    alone = fresh._chain.solve(state.q, state.qdot, other)
    for a, b in zip(again, alone, strict=True):
        assert np.array_equal(a, b)
    moved = PlantState(state.t, state.q + 1e-3, state.qdot)  # a new state is factored anew
    np.testing.assert_array_equal(
        shared.accelerations(moved, other).qdd, fresh.accelerations(moved, other).qdd
    )


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_the_one_call_solve_equals_the_two_calls_bit_for_bit(name):
    """``chain_solve`` (a fresh state) is ``chain_factor`` then ``chain_resolve``: same bits."""
    system, q0, pose = SYSTEMS[name]()
    rng = np.random.default_rng(5)
    one, two = Plant(system, box_load()), Plant(system, box_load())
    state, tau = _random_state(one, q0, pose, rng)
    wrench6 = rng.standard_normal(6)
    fresh = one._chain.solve(state.q, state.qdot, tau, wrench6, fresh=True)
    calls = two._chain.solve(state.q, state.qdot, tau, wrench6, fresh=False)
    for a, b in zip(fresh, calls, strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_a_steps_end_factors_give_a_fresh_solve_there_bit_for_bit(name):
    """The compiled step factors its end state; the sensors' solve there shares those factors.

    A factorisation at the wrong velocity (the step's start, say) or a stale one would move
    the wrenches by O(1) of their size.
    """
    system, q0, pose = SYSTEMS[name]()
    rng = np.random.default_rng(7)
    stepped, fresh = Plant(system, box_load()), Plant(system, box_load())
    state, tau = _random_state(stepped, q0, pose, rng)
    end = stepped.step(state, tau, 2e-3)
    assert stepped._chain._factored  # the end's factors, made by the step (no projection)
    shared = stepped._chain.solve(end.q, end.qdot, tau)
    alone = fresh._chain.solve(end.q.copy(), end.qdot.copy(), tau)
    for a, b in zip(shared, alone, strict=True):
        assert np.array_equal(a, b)


def test_a_step_whose_end_fails_the_a4_test_leaves_no_factors_there():
    """Status 4: the step stands, its end's factors are not used, the next solve refactors."""
    system, q0, pose = two_planar_arms()
    plant = Plant(system, box_load())
    state, tau = _random_state(plant, q0, pose, np.random.default_rng(11))
    chain = plant._chain
    chain.solve(state.q, state.qdot, tau)  # the start factored, with the A4 test, as usual
    bound = chain._constants[0, 0]
    chain._constants[0, 0] = 1e6  # every robot now below the A4 bound, at the end's test
    try:
        end = plant.step(state, tau, 2e-3)  # the start's factors are shared: no test there
        assert np.isfinite(end.q).all()
        assert not chain._factored
        with pytest.raises(SingularJacobianError):
            chain.solve(end.q, end.qdot, tau)
    finally:
        chain._constants[0, 0] = bound


# (n, m, k): the default's two Pandas, planar arms, three spatial robots, a wide task
LAYOUTS = [(14, 6, 2), (6, 3, 2), (21, 6, 3), (4, 2, 2), (28, 6, 4)]


@pytest.mark.parametrize("n, m, k", LAYOUTS, ids=[f"n{n}-m{m}-k{k}" for n, m, k in LAYOUTS])
def test_the_work_arrays_blocks_have_their_shapes_fit_and_never_overlap(n, m, k):
    """Each block of the work array written with its own number keeps it: no two overlap."""
    mk = m * k
    shapes = [(n, n), (n, m), (m, m), (m, mk), (mk, mk), (mk,), (n,), (m,), (12 + m,),
              (6, n), (6,), (m, m), (m, m), (6,), (6, 6), (6,), (6, 6 * k), (6,), (k, 3),
              (3, 3), (n,), (m,)]  # fmt: skip
    work = np.full(work_shape(n, m, k), -1.0)
    views = work_views(work, n, m, k)
    assert [v.shape for v in views] == shapes
    for i, view in enumerate(views):
        view[...] = i
    for i, view in enumerate(views):
        assert (view == i).all()
    assert (work >= 0).sum() == sum(v.size for v in views)  # all written, none twice
    pose = work[pose_row(n, m, k), : 12 + m]
    assert (pose == WORK_FIELDS.index("pose")).all()


def test_the_packed_index_and_constants_read_back_as_given():
    rng = np.random.default_rng(0)
    n, m, k = 14, 6, 3
    fields = (np.arange(m), np.arange(m * k) % 6, np.array([0, 5, 9, 14]),
              rng.integers(0, 2, n), np.array([3, 7, 12]))  # fmt: skip
    for got, given in zip(index_views(pack_index(*fields)), fields, strict=True):
        np.testing.assert_array_equal(got, given)
    constants = (0.25, rng.standard_normal(3), rng.standard_normal((4, 4)),
                 rng.standard_normal((3, k)), rng.standard_normal((6, 6)),
                 rng.standard_normal(10), rng.standard_normal((k, 12)),
                 rng.standard_normal((6, 6)))  # fmt: skip
    for got, given in zip(constant_views(pack_constants(*constants), k), constants, strict=True):
        np.testing.assert_array_equal(got, given)
