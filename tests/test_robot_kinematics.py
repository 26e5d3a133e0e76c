"""Grasp-frame kinematics: J_e, dJ_e/dt and Jdot_e qdot against finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import coopadapt as ca
from conftest import builtin_robot, random_state
from coopadapt.spatial import se3

STEP = 1e-6


def _pose_difference(robot, before: pin.SE3, after: pin.SE3) -> np.ndarray:
    """World-aligned [dp; dtheta] from one grasp pose to another, restricted to the task."""
    dp = after.translation - before.translation
    dtheta = pin.log3(after.rotation @ before.rotation.T)
    return robot.task.select(np.r_[dp, dtheta])


def _fd_jacobian(robot, q):
    data = robot.create_data()
    cols = []
    for e in np.eye(robot.nv):
        plus = robot.grasp_pose(data, pin.integrate(robot.model, q, STEP * e))
        minus = robot.grasp_pose(data, pin.integrate(robot.model, q, -STEP * e))
        cols.append(_pose_difference(robot, minus, plus) / (2 * STEP))
    return np.array(cols).T


@pytest.mark.parametrize("seed", [0, 1])
def test_grasp_jacobian_matches_finite_differences_on_the_manifold(robot, seed):
    q = random_state(robot, seed)[0]
    j = robot.grasp_jacobian(robot.create_data(), q)
    assert j.shape == (robot.task.dim, robot.nv)
    np.testing.assert_allclose(j, _fd_jacobian(robot, q), atol=1e-7)


@pytest.mark.parametrize("seed", [0, 1])
def test_grasp_jacobian_rate_matches_finite_differences(robot, seed):
    q, v, _, _ = random_state(robot, seed)
    data = robot.create_data()
    j_plus = robot.grasp_jacobian(data, pin.integrate(robot.model, q, STEP * v))
    j_minus = robot.grasp_jacobian(data, pin.integrate(robot.model, q, -STEP * v))
    expected = (j_plus - j_minus) / (2 * STEP)
    np.testing.assert_allclose(robot.grasp_jacobian_dot(data, q, v), expected, atol=1e-6)


@pytest.mark.parametrize("seed", [0, 1])
def test_grasp_drift_is_jacobian_rate_times_velocity(robot, seed):
    """Jdot_e qdot = d/dt (J_e qdot) at zero qdd: the classical acceleration, by FD."""
    q, v, _, _ = random_state(robot, seed)
    data = robot.create_data()
    vel_plus = robot.grasp_jacobian(data, pin.integrate(robot.model, q, STEP * v)) @ v
    vel_minus = robot.grasp_jacobian(data, pin.integrate(robot.model, q, -STEP * v)) @ v
    expected = (vel_plus - vel_minus) / (2 * STEP)
    np.testing.assert_allclose(robot.grasp_drift(data, q, v), expected, atol=1e-6)
    np.testing.assert_allclose(
        robot.grasp_drift(data, q, v), robot.grasp_jacobian_dot(data, q, v) @ v, atol=1e-10
    )


def test_base_placement_moves_the_grasp_frame_rigidly():
    base = se3((0.3, -0.55, 0.1), rpy=(0.0, 0.0, np.pi / 2))
    plain = builtin_robot("panda")
    moved = ca.load_robot("panda", base=base)
    q = plain.neutral()
    expected = base * plain.grasp_pose(plain.create_data(), q)
    assert moved.grasp_pose(moved.create_data(), q).isApprox(expected, 1e-12)
    # gravity stays along world -z: its torque changes with the base yaw only through geometry
    np.testing.assert_allclose(moved.gravity, [0.0, 0.0, -9.81])


def test_grasp_offset_is_applied_in_the_grasp_frame():
    offset = se3((0.0, 0.0, 0.05))
    plain = builtin_robot("xarm7")
    shifted = ca.load_robot("xarm7", grasp_offset=offset)
    q = plain.neutral()
    expected = plain.grasp_pose(plain.create_data(), q) * offset
    assert shifted.grasp_pose(shifted.create_data(), q).isApprox(expected, 1e-12)
