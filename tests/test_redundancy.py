"""Redundancy costs: analytic gradients and Hessian-vector products against differences."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import builtin_robot
from coopadapt.control import CostSum, JointLimitCost, ManipulabilityCost, QuadraticCost

H = 1e-6


def _costs():
    panda = builtin_robot("panda")
    planar = builtin_robot("planar")
    rng = np.random.default_rng(0)
    a = rng.standard_normal((7, 7))
    return [
        pytest.param(
            panda, QuadraticCost(panda.neutral(), a @ a.T + np.eye(7), weight=2.0), id="quadratic"
        ),
        pytest.param(
            panda, JointLimitCost(panda.lower_limits, panda.upper_limits), id="joint-limits"
        ),
        pytest.param(panda, ManipulabilityCost(panda), id="manipulability-panda"),
        pytest.param(planar, ManipulabilityCost(planar), id="manipulability-planar"),
        pytest.param(
            panda, CostSum((QuadraticCost(panda.neutral()), ManipulabilityCost(panda))), id="sum"
        ),
    ]


def _inner_state(robot, seed):
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower_limits, robot.upper_limits
    q = lo + (hi - lo) * rng.uniform(0.2, 0.8, robot.nv)
    return q, rng.standard_normal(robot.nv)


@pytest.mark.parametrize(("robot", "cost"), _costs())
@pytest.mark.parametrize("seed", [0, 1])
def test_gradient_matches_finite_differences_of_the_value(robot, cost, seed):
    q, _ = _inner_state(robot, seed)
    fd = np.array(
        [(cost.value(q + H * e) - cost.value(q - H * e)) / (2 * H) for e in np.eye(robot.nv)]
    )
    np.testing.assert_allclose(cost.gradient(q), fd, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize(("robot", "cost"), _costs())
def test_hessian_times_vector_matches_finite_differences_of_the_gradient(robot, cost):
    q, v = _inner_state(robot, 3)
    fd = (cost.gradient(q + H * v) - cost.gradient(q - H * v)) / (2 * H)
    np.testing.assert_allclose(cost.hessian_times(q, v), fd, rtol=1e-4, atol=1e-5)


def test_manipulability_cost_grows_towards_a_singularity():
    planar = builtin_robot("planar")
    cost = ManipulabilityCost(planar)
    bent = np.array([0.3, 0.8, 0.8, 0.8])
    nearly_straight = np.array([0.3, 0.05, 0.05, 0.05])
    assert cost.value(nearly_straight) > cost.value(bent) + 1.0


def test_joint_limit_cost_is_smallest_at_mid_range():
    panda = builtin_robot("panda")
    cost = JointLimitCost(panda.lower_limits, panda.upper_limits)
    mid = 0.5 * (panda.lower_limits + panda.upper_limits)
    assert cost.value(mid) == pytest.approx(0.5 * panda.nv)
    np.testing.assert_allclose(cost.gradient(mid), 0.0, atol=1e-12)
    near = mid.copy()
    near[0] = panda.upper_limits[0] - 1e-3
    assert cost.value(near) > 100.0


@pytest.mark.parametrize("name", ["panda", "xarm7", "baxter_left", "planar"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_manipulability_kernel_matches_the_plain_formula_it_replaces(name, seed):
    # The compiled kernel against the pure-Python formula it replaced (tests/
    # manipulability_plain.py: NumPy brackets, pinv, slogdet). Measured over these 12 states
    # (the largest difference over the largest entry): 1.0e-14 on the value, 5.3e-14 on the
    # gradient, 2.3e-11 on Hess H v. 1e-8 leaves a factor 400; the smallest term of Hess H v,
    # the P_J Jdot^T (J J^T)^-1 part of d(J^+)/dt, is 1.0e-2 of it at its smallest here, so
    # dropping or mis-signing any term fails by a factor 1e6.
    from manipulability_plain import PlainManipulability

    robot = builtin_robot(name)
    cost, plain = ManipulabilityCost(robot, weight=1.7), PlainManipulability(robot, weight=1.7)
    q, v = _inner_state(robot, seed)
    gradient, hessian_v = np.empty(robot.nv), np.empty(robot.nv)
    value = cost.evaluate_into(q, v, gradient, hessian_v)
    expected = plain.hessian_times(q, v)
    assert value == pytest.approx(plain.value(q), rel=1e-8)
    gradient_plain = plain.gradient(q)
    assert np.abs(gradient - gradient_plain).max() <= 1e-8 * np.abs(gradient_plain).max()
    assert np.abs(hessian_v - expected).max() <= 1e-8 * np.abs(expected).max()
    np.testing.assert_allclose(cost.hessian_times(q, v), hessian_v, rtol=0, atol=0)
    no_rate = np.full(robot.nv, np.nan)
    cost.evaluate_into(q, None, gradient, no_rate)
    np.testing.assert_array_equal(no_rate, 0.0)
