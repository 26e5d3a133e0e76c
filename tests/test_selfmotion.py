"""Self-motion tools: the manifold traced stays on the pose; the zero dynamics find q*."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from conftest import builtin_robot
from coopadapt.control import QuadraticCost
from coopadapt.control.selfmotion import null_space_basis, trace_self_motion, zero_dynamics
from coopadapt.model.system import pose_error_world

Q_START = {
    "panda": np.array([0.0, -0.4, 0.0, -2.2, 0.0, 1.8, 0.785]),
    "planar": np.array([1.2, -0.9, -0.6, -0.3]),
}


@pytest.mark.parametrize("name", ["panda", "planar"])
def test_traced_self_motion_keeps_the_grasp_pose_and_moves_the_joints(name):
    robot = builtin_robot(name)
    q0 = Q_START[name]
    points = trace_self_motion(robot, q0, step=0.02, n_steps=50)
    data = robot.create_data()
    target = robot.grasp_pose(data, q0)
    errors = [
        np.abs(robot.task.select(pose_error_world(target, robot.grasp_pose(data, p)))).max()
        for p in points
    ]
    assert max(errors) < 1e-10
    arc = np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))
    assert arc == pytest.approx(1.0, rel=0.05)  # 50 steps of 0.02 rad


def test_null_space_basis_is_orthonormal_and_annihilated_by_the_jacobian():
    robot = builtin_robot("panda")
    jac = robot.grasp_jacobian(robot.create_data(), Q_START["panda"])
    basis = null_space_basis(jac)
    assert basis.shape == (7, 1)
    np.testing.assert_allclose(jac @ basis, 0.0, atol=1e-12)
    np.testing.assert_allclose(basis.T @ basis, np.eye(1), atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "planar"])
def test_zero_dynamics_settle_at_the_constrained_minimiser(name):
    """Eq. (104) descends H on the self-motion manifold to q* of Eq. (27) (SLSQP)."""
    robot = builtin_robot(name)
    q0 = Q_START[name]
    cost = QuadraticCost(q0 + np.linspace(-0.3, 0.3, robot.nv))
    _, path = zero_dynamics(robot, q0, cost, null_space_gain=2.0, duration=12.0, dt=0.02)
    data = robot.create_data()
    target = robot.grasp_pose(data, q0)
    res = minimize(
        cost.value,
        q0,
        jac=cost.gradient,
        method="SLSQP",
        constraints=[
            {
                "type": "eq",
                "fun": lambda q: robot.task.select(
                    pose_error_world(target, robot.grasp_pose(data, q))
                ),
            }
        ],
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert res.success
    np.testing.assert_allclose(path[-1], res.x, atol=1e-4)
    values = [cost.value(p) for p in path]
    assert np.all(np.diff(values) <= 1e-12)  # H never increases along the zero dynamics
