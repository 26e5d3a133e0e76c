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
