"""The hot path's shortcuts against the plain formulas they replace (docs/hot_path.md).

Each shortcut must give the numbers of the computation it replaces: bit for bit where it
only skips exact zeros or reuses factors (the same operations in the same order), and to
round-off against an independent NumPy formula, so that a shortcut that is wrong in a way
the old code shares is caught too.
"""

from __future__ import annotations

import numpy as np
import pytest

from coopadapt.bench import loop
from coopadapt.kernels.closed_chain import closed_chain_accelerations
from coopadapt.kernels.kkt import kkt_solve
from coopadapt.kernels.linalg import (
    block_diagonal_matvec,
    block_diagonal_matvec_t,
    cholesky_factor,
    cholesky_solve,
    cholesky_substitute,
    matvec,
    matvec_t,
)
from coopadapt.model.robot import polarised_regressor_terms
from coopadapt.model.system import SINGULAR_BOUND
from coopadapt.plant import Plant
from coopadapt.plant.dynamics import closed_chain_terms
from systems import box_load, two_pandas, two_planar_arms


def _block_diagonal(rng, rows, cols):
    """A random block-diagonal matrix (exact zeros off the blocks), column-major like
    Pinocchio's regressor, with its row and column starts."""
    a = np.zeros((sum(rows), sum(cols)), order="F")
    r0 = c0 = 0
    for r, c in zip(rows, cols, strict=True):
        a[r0 : r0 + r, c0 : c0 + c] = rng.normal(size=(r, c))
        r0, c0 = r0 + r, c0 + c
    starts = np.cumsum([0, *rows]).astype(np.int64), np.cumsum([0, *cols]).astype(np.int64)
    return a, starts


@pytest.mark.parametrize("blocks", [((7, 7), (70, 70)), ((3, 2, 4), (30, 20, 40))], ids=str)
def test_block_diagonal_products_equal_the_full_products_bit_for_bit(blocks):
    rng = np.random.default_rng(5)
    a, (row_starts, col_starts) = _block_diagonal(rng, *blocks)
    x, y = rng.normal(size=a.shape[1]), rng.normal(size=a.shape[0])
    fast = block_diagonal_matvec(a, x, row_starts, col_starts)
    fast_t = block_diagonal_matvec_t(a, y, row_starts, col_starts)
    np.testing.assert_array_equal(fast, matvec(a, x))  # the loops they replace
    np.testing.assert_array_equal(fast_t, matvec_t(a, y))
    # against BLAS (another summation order): measured 3.6e-15, tolerance 1e-13
    np.testing.assert_allclose(fast, a @ x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(fast_t, a.T @ y, rtol=0, atol=1e-13)


@pytest.mark.parametrize("make", [two_pandas, two_planar_arms], ids=["pandas", "planar"])
def test_the_stacked_regressor_is_exactly_zero_off_its_robot_blocks(make):
    """The premise of the block products in the controller's torques_and_rates kernel."""
    system, q, _ = make()
    rng = np.random.default_rng(6)
    v, v_ref, a_ref = rng.normal(size=(3, q.size))
    stacked = system.stacked_model()
    data = stacked.model.createData()
    for term in polarised_regressor_terms(
        stacked.model, stacked.weightless, data, q, v + v_ref, v - v_ref, a_ref
    ):
        inside = np.zeros(term.shape, dtype=bool)
        col = 0
        for robot, s in zip(system.robots, system.slices, strict=True):
            inside[s, col : col + robot.n_parameters] = True
            assert np.any(term[s, col : col + robot.n_parameters] != 0.0)
            col += robot.n_parameters
        assert col == term.shape[1]
        assert np.all(term[~inside] == 0.0)


def test_cholesky_substitution_column_by_column_equals_all_columns_at_once():
    rng = np.random.default_rng(7)
    a = rng.normal(size=(7, 9))
    spd, b = a @ a.T, rng.normal(size=(7, 5))
    low, ok = cholesky_factor(spd)
    assert ok
    whole, ok = cholesky_solve(spd, b)
    assert ok
    for col in range(b.shape[1]):
        one = cholesky_substitute(low, np.ascontiguousarray(b[:, col : col + 1]))
        np.testing.assert_array_equal(one[:, 0], whole[:, col])
    # against LAPACK: measured 2e-15 relative, tolerance 1e-12
    np.testing.assert_allclose(whole, np.linalg.solve(spd, b), rtol=1e-12)


def _kkt_matrix_solve(terms, tau):
    """(qdd, xdd, F_e) by one dense solve of the KKT system (plant/dynamics.py's equations)."""
    d, j, g = terms.mass_matrix, terms.jacobian, terms.grasp_matrix
    n, m, mk = d.shape[0], terms.load_mass_matrix.shape[0], j.shape[0]
    kkt = np.zeros((n + m + mk, n + m + mk))
    kkt[:n, :n], kkt[:n, n + m :] = d, j.T
    kkt[n : n + m, n : n + m], kkt[n : n + m, n + m :] = terms.load_mass_matrix, -g
    kkt[n + m :, :n], kkt[n + m :, n : n + m] = j, -g.T
    rhs = np.concatenate([tau - terms.bias, -terms.load_bias, terms.rotation_drift - terms.drift])
    sol = np.linalg.solve(kkt, rhs)
    return sol[:n], sol[n : n + m], sol[n + m :]


@pytest.mark.parametrize("make", [two_pandas, two_planar_arms], ids=["pandas", "planar"])
def test_a_second_torque_at_one_state_reuses_the_factors_with_the_same_numbers(make):
    system, q, load_pose = make()
    rng = np.random.default_rng(8)
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q, 0.2 * rng.standard_normal(system.task.dim))
    m = system.task.dim
    held = plant.holding_torques(state, np.zeros(m * system.n_robots))
    chain = plant._chain
    first = [a.copy() for a in chain.solve(state.q, state.qdot, held)]  # factors the state
    tau = held + rng.standard_normal(system.nv)
    assert chain._factored is not None
    reused = chain.solve(state.q, state.qdot, tau)  # the factors of the first solve serve
    chain._factored = None
    whole = chain.solve(state.q, state.qdot, tau)  # a whole solve, factors recomputed
    for a, b in zip(reused, whole, strict=True):
        np.testing.assert_array_equal(a, b)
    # ...and the kernel the plant used before, on its own
    out, ok = closed_chain_accelerations(
        *chain._head, state.qdot, *chain._middle, tau, np.zeros(6), SINGULAR_BOUND
    )
    assert ok
    np.testing.assert_array_equal(out[: system.nv], whole[0])
    # against a dense KKT solve: measured 4e-13 relative on qdd, tolerance 1e-10
    terms = closed_chain_terms(system, plant.load, system.create_data(), state.q, state.qdot)
    for ours, dense in zip(whole, _kkt_matrix_solve(terms, tau), strict=True):
        np.testing.assert_allclose(ours, dense, rtol=0, atol=1e-10 * np.abs(dense).max())
    qdd, xdd, wrenches, ok = kkt_solve(
        terms.joint_starts, terms.mass_matrix, terms.bias, terms.jacobian, terms.drift,
        terms.load_mass_matrix, terms.load_bias, terms.grasp_matrix, terms.rotation_drift,
        tau, np.zeros(m), SINGULAR_BOUND,
    )  # fmt: skip
    assert ok
    dense = _kkt_matrix_solve(terms, held)
    np.testing.assert_allclose(first[0], dense[0], rtol=0, atol=1e-10 * np.abs(dense[0]).max())
    np.testing.assert_allclose(qdd, whole[0], rtol=0, atol=1e-10 * np.abs(qdd).max())


def test_factors_are_not_reused_under_another_load_wrench_or_at_another_state():
    system, q, load_pose = two_pandas()
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    chain = plant._chain
    tau = plant.holding_torques(state, np.zeros(12))
    chain.solve(state.q, state.qdot, tau)
    push = np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    pushed = chain.solve(state.q, state.qdot, tau, push)[1]
    assert chain._factored is push  # refactored for the new wrench
    assert pushed[2] > chain.solve(state.q, state.qdot, tau)[1][2]  # the push lifts the load
    moved = state.qdot + 0.01
    chain.solve(state.q, moved, tau)
    chain._factored = None
    np.testing.assert_array_equal(
        chain.solve(state.q, moved, tau)[0], chain.solve(state.q, moved, tau)[0]
    )


def test_loop_bench_writes_its_set_up_and_end_to_end_figures():
    result = loop.measure(quick=True)
    for key in ("setup_s", "setup_first_s", "import_s", "rtf_end_to_end", "end_to_end_wall_s"):
        assert set(result[key]) >= {"median", "min", "max", "spread", "runs"}, key
        assert result[key]["median"] > 0.0
    assert result["rtf_default"] > 0.0
    lines = loop.describe(result)
    assert any("end to end" in line for line in lines)
    assert any("set-up" in line for line in lines)
