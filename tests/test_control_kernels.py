"""The controller's compiled kernels against the plain formulas they replace.

:func:`~coopadapt.kernels.control.torques_and_rates` multiplies the polarised regressor by
its diagonal blocks only, :func:`~.quadratic_cost.quadratic_costs_into` evaluates
every robot's quadratic cost in one call, and :func:`~coopadapt.kernels.control_layout.
control_constants` packs the controller's constants into two arrays: each is checked here
against NumPy's formula (tolerances from measured margins) and, where the claim is "the
same numbers bit for bit", with ``np.array_equal``.
"""

from __future__ import annotations

import numpy as np
import pytest

from coopadapt.control import AdaptiveController, ControllerState, ControlOutput, QuadraticCost
from coopadapt.control.adaptive import _regressor_blocks
from coopadapt.kernels.control import torques_and_rates
from coopadapt.kernels.control_layout import (
    control_constants,
    control_offsets,
    torque_constants,
    unpack_constants,
    unpack_torque_constants,
)
from coopadapt.kernels.quadratic_cost import quadratic_costs_into
from coopadapt.model.robot import polarised_regressor_terms
from coopadapt.plant import Plant, Sensors
from coopadapt.spatial import se3
from coopadapt.trajectory import Hold, Waypoints
from systems import SYSTEMS, box_load, two_pandas


def _block_diagonal(rng, rows, params):
    """A random (sum rows, sum params) matrix, zero outside the diagonal blocks."""
    out = np.zeros((sum(rows), sum(params)))
    r = c = 0
    for nr, nc in zip(rows, params, strict=True):
        out[r : r + nr, c : c + nc] = rng.normal(size=(nr, nc))
        r, c = r + nr, c + nc
    return out


@pytest.mark.parametrize("rows", [(7, 7), (3, 5, 1), (6,)], ids=["7+7", "3+5+1", "6"])
def test_torques_and_rates_match_the_plain_products(rows):
    rng = np.random.default_rng(11)
    params = tuple(10 * r for r in rows)
    plus, minus = _block_diagonal(rng, rows, params), _block_diagonal(rng, rows, params)
    n, p = plus.shape
    estimates, gains = rng.normal(size=p), rng.uniform(0.1, 1.0, size=p)
    k_r, s_r, jt = rng.uniform(1.0, 10.0, size=n), rng.normal(size=n), rng.normal(size=n)
    weight = 3.0
    row_starts = np.cumsum((0, *rows)).astype(np.int64)
    parameter_starts = np.cumsum((0, *params)).astype(np.int64)
    m, k = 6, len(rows)
    at = control_offsets(m, n, k, p)
    signals = rng.normal(size=at[-1])  # the fields the kernel does not read hold anything
    signals[at[9] : at[9] + n], signals[at[17] : at[17] + n] = s_r, jt
    blocks = torque_constants(m, k, k_r, gains, row_starts, parameter_starts)
    out = signals.copy()
    largest = torques_and_rates(plus, minus, estimates, weight, out, *blocks)
    y = plus - minus
    tau = y @ estimates - k_r * s_r + jt  # Eq. (43)
    rate = -(weight**2) * gains * (y.T @ s_r)  # Eq. (45)
    # measured: at most 4e-17 of the scale (1e-18 for the rates); one dropped term of the
    # products moves them by 3e-5 or more: 1e-13 catches any wrong term
    scale = np.abs(plus).max() * np.abs(estimates).sum()
    tau_at, rate_at = at[19], at[20]
    np.testing.assert_allclose(out[tau_at : tau_at + n], tau, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(
        out[rate_at : rate_at + p], rate, rtol=0, atol=1e-13 * weight**2 * n * scale
    )
    assert largest == np.abs(out[tau_at : rate_at + p]).max()
    # nothing but tau and rate_r is written
    assert np.array_equal(out[:tau_at], signals[:tau_at])
    assert np.array_equal(out[rate_at + p :], signals[rate_at + p :])
    # the blocks only give the full products' numbers bit for bit (zeros add nothing)
    whole = signals.copy()
    one_block = np.array([0, n], dtype=np.int64), np.array([0, p], dtype=np.int64)
    constants = torque_constants(m, k, k_r, gains, *one_block)
    torques_and_rates(plus, minus, estimates, weight, whole, *constants)
    assert np.array_equal(out, whole)
    # a NaN in the products is reported as an infinite largest entry
    estimates[0] = np.nan
    assert torques_and_rates(plus, minus, estimates, weight, whole, *blocks) == np.inf


@pytest.mark.parametrize("make", SYSTEMS)
def test_regressor_blocks_hold_every_nonzero_of_the_stacked_regressor(make):
    system, q, _ = make()
    stacked = system.stacked_model()
    starts = np.array([0] + [s.stop for s in system.slices], dtype=np.int64)
    n_params = sum(r.n_parameters for r in system.robots)
    row_starts, parameter_starts = _regressor_blocks(stacked.model, starts, n_params)
    expected = np.cumsum([0] + [r.n_parameters for r in system.robots])
    assert row_starts.tolist() == starts.tolist()
    assert parameter_starts.tolist() == expected.tolist()
    rng = np.random.default_rng(12)
    v, v_ref, a_ref = rng.normal(size=(3, q.size))
    plus, minus = polarised_regressor_terms(
        stacked.model, stacked.weightless, stacked.model.createData(), q,
        0.5 * (v + v_ref), 0.5 * (v - v_ref), a_ref,
    )  # fmt: skip
    for term in (plus, minus):
        off_blocks = term.copy()
        for i in range(len(system.robots)):
            off_blocks[starts[i] : starts[i + 1], expected[i] : expected[i + 1]] = 0.0
        assert not off_blocks.any()  # exactly zero, what the bit-for-bit claim needs


@pytest.mark.parametrize(
    "modes", [(2, 1), (0, 2), (1, 0)], ids=["rate+no-rate", "none+rate", "no-rate+none"]
)
def test_quadratic_costs_in_one_call_match_each_cost(modes):
    rng = np.random.default_rng(13)
    sizes = (7, 5)
    starts = np.cumsum((0, *sizes)).astype(np.int64)
    n = starts[-1]
    costs = []
    m_h, q_c = np.zeros((n, n)), np.zeros(n)
    for size, a in zip(sizes, starts[:-1], strict=True):
        b = rng.normal(size=(size, size))
        cost = QuadraticCost(rng.normal(size=size), b @ b.T + np.eye(size), weight=1.5)
        costs.append(cost)
        m_h[a : a + size, a : a + size] = cost.m_h
        q_c[a : a + size] = cost.q_c
    q, v = rng.normal(size=(2, n))
    gradient, hessian_v, values = np.full(n, 7.0), np.full(n, 7.0), np.full(2, 7.0)
    quadratic_costs_into(
        m_h, q_c, starts, np.array(modes, dtype=np.int64), q, v, gradient, hessian_v, values
    )
    for i, (cost, mode) in enumerate(zip(costs, modes, strict=True)):
        sl = slice(starts[i], starts[i + 1])
        if mode == 0:  # no cost: H = 0, the outputs untouched
            assert values[i] == 0.0
            assert np.all(gradient[sl] == 7.0) and np.all(hessian_v[sl] == 7.0)
            continue
        d = q[sl] - cost.q_c
        # the plain formula, Eq. (103); NumPy's products differ by round-off only (measured
        # up to 2e-15 relative), a wrong block or sign by order one: bound 1e-13
        assert values[i] == pytest.approx(0.5 * d @ cost.m_h @ d, rel=1e-13)
        np.testing.assert_allclose(gradient[sl], cost.m_h @ d, rtol=1e-13)
        rate = cost.m_h @ v[sl] if mode == 2 else np.zeros(sizes[i])
        np.testing.assert_allclose(hessian_v[sl], rate, rtol=1e-13, atol=1e-13)
        # and each cost's own call, bit for bit
        g, h = np.empty(sizes[i]), np.empty(sizes[i])
        value = cost.evaluate_into(q[sl], v[sl] if mode == 2 else None, g, h)
        assert value == values[i] and np.array_equal(g, gradient[sl])
        assert np.array_equal(h, hessian_v[sl])


def test_control_constants_unpack_to_their_inputs():
    rng = np.random.default_rng(14)
    m, k, n = 6, 3, 8
    rows, columns = np.arange(m), rng.permutation(m * k)
    starts, supports = np.array([0, 3, 5, 8]), rng.integers(0, 2, size=n).astype(bool)
    grasp_points, kh, gravity = rng.normal(size=(3, k)), rng.normal(size=k), rng.normal(size=3)
    k_o, rate_o, k_f, k_i = (rng.normal(size=s) for s in (m, 10, m * k, m * k))
    force, modes = rng.normal(size=(k, 6)), np.array([2, 0, 1])
    weights, centres = rng.normal(size=(n, n)), rng.normal(size=n)
    flags = (True, False, True)
    packed = control_constants(
        97, rows, columns, starts, supports, flags, 2.5, 1e-6, grasp_points, kh, gravity,
        k_o, rate_o, k_f, k_i, force, modes, weights, centres,
    )  # fmt: skip
    unpacked = unpack_constants(*packed)
    expected = (
        97, rows, columns, starts, supports, *flags, 2.5, 1e-6, grasp_points, kh, gravity,
        k_o, rate_o, k_f, k_i, force, modes, weights, centres,
    )  # fmt: skip
    assert len(unpacked) == len(expected)
    for got, want in zip(unpacked, expected, strict=True):
        assert np.shape(got) == np.shape(want)
        assert np.array_equal(np.asarray(got).astype(float), np.asarray(want).astype(float))


def test_torque_constants_unpack_to_their_inputs():
    rng = np.random.default_rng(16)
    k_r, gains = rng.normal(size=9), rng.normal(size=40)
    row_starts, parameter_starts = np.array([0, 4, 9]), np.array([0, 30, 40])
    unpacked = unpack_torque_constants(
        *torque_constants(6, 2, k_r, gains, row_starts, parameter_starts)
    )
    expected = (6, 2, 9, 40, row_starts, parameter_starts, k_r, gains)
    assert len(unpacked) == len(expected)
    for got, want in zip(unpacked, expected, strict=True):
        assert np.shape(got) == np.shape(want) and np.array_equal(got, want)


class _PlainQuadratic(QuadraticCost):
    """A quadratic cost the controller does not fold into its kernel (its own call)."""


def test_quadratic_costs_in_the_kernel_give_the_per_robot_calls_numbers():
    system, q, load_pose = two_pandas()
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    rng = np.random.default_rng(15)
    state = state._replace(qdot=0.1 * rng.normal(size=system.nv))
    meas = Sensors(plant).measure(state, np.zeros(system.nv))
    centre = q + 0.05 * rng.normal(size=q.size)
    outputs = []
    for kind in (QuadraticCost, _PlainQuadratic):
        costs = [kind(centre[s], weight=2.0) for s in system.slices]
        controller = AdaptiveController(system, Hold(load_pose), costs=costs)
        assert controller._costs_in_kernel == (kind is QuadraticCost)
        estimates = ControllerState(
            np.concatenate([r.parameters for r in system.robots]), box_load().parameters
        )
        outputs.append(controller.compute(meas, estimates))
    folded, separate = outputs
    assert np.any(folded.cost > 0.0) and np.any(folded.null_gradient > 0.0)
    for name in ("tau", "cost", "null_gradient", "reference_velocity", "robot_parameter_rate"):
        assert np.array_equal(getattr(folded, name), getattr(separate, name)), name


class _OwnPath:
    """A path of the caller's: ``sample`` only, its rotation a Fortran-ordered array."""

    def __init__(self, path):
        self._path = path

    def sample(self, t):
        desired = self._path.sample(t)
        return desired._replace(rotation=np.asfortranarray(desired.rotation))


def test_a_path_without_packed_samples_gives_the_same_numbers():
    # the controller packs a caller's sample itself (pack_desired); the built-in paths hand
    # it packed: every output the same bit for bit, the desired state included
    system, q, load_pose = two_pandas()
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    state = state._replace(qdot=0.1 * np.random.default_rng(17).normal(size=system.nv))
    meas = Sensors(plant).measure(state, np.zeros(system.nv))._replace(t=0.7)
    estimates = ControllerState(
        np.concatenate([r.parameters for r in system.robots]), box_load().parameters
    )
    path = Waypoints((0.0, 2.0), (load_pose, load_pose * se3((0.1, 0.0, 0.05), rpy=(0, 0, 0.3))))
    built_in = AdaptiveController(system, path).compute(meas, estimates)
    own = AdaptiveController(system, _OwnPath(path)).compute(meas, estimates)
    assert np.any(built_in.desired.twist != 0.0)  # mid-leg: a moving target
    for name in ControlOutput._fields:
        a, b = getattr(built_in, name), getattr(own, name)
        if name == "desired":
            assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
        elif a is None or np.isscalar(a):
            assert a == b, name
        else:
            assert np.array_equal(a, b), name
