"""Robot dynamics: the regressor identity (P4), P1, P2, and the Christoffel form of C."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from conftest import builtin_robot, random_state


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_regressor_times_parameters_equals_inverse_dynamics(robot, seed):
    data = robot.create_data()
    q, v, v_ref, a_ref = random_state(robot, seed)
    y = robot.regressor(data, q, v, v_ref, a_ref)
    expected = (
        robot.mass_matrix(data, q) @ a_ref
        + robot.coriolis_matrix(data, q, v) @ v_ref
        + robot.gravity_torque(data, q)
    )
    assert y.shape == (robot.nv, robot.n_parameters)
    assert np.linalg.norm(y @ robot.parameters - expected) <= 1e-10 * np.linalg.norm(expected)


def test_regressor_with_reference_equal_to_velocity_is_rnea(robot):
    data = robot.create_data()
    q, v, _, a = random_state(robot, 5)
    y = robot.regressor(data, q, v, v, a)
    tau = pin.rnea(robot.model, robot.create_data(), q, v, a)
    assert np.allclose(y @ robot.parameters, tau, rtol=1e-10, atol=1e-10)


def _mass_matrix_gradient(robot, q, step=1e-6):
    """dD/dq_k by central differences, shape (n, n, n) with the derivative index last."""
    data = robot.create_data()
    grad = np.zeros((robot.nv, robot.nv, robot.nv))
    for k in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[k] = step
        plus = robot.mass_matrix(data, pin.integrate(robot.model, q, dq))
        minus = robot.mass_matrix(data, pin.integrate(robot.model, q, -dq))
        grad[:, :, k] = (plus - minus) / (2 * step)
    return grad


def test_coriolis_matrix_is_the_christoffel_form(robot):
    """C_ij = sum_k Gamma_ijk qdot_k, Gamma from finite differences of D (independent of pin)."""
    data = robot.create_data()
    q, v, _, _ = random_state(robot, 3)
    d_grad = _mass_matrix_gradient(robot, q)
    christoffel = 0.5 * (d_grad + d_grad.transpose(0, 2, 1) - d_grad.transpose(2, 1, 0))
    expected = np.einsum("ijk,k->ij", christoffel, v)
    got = robot.coriolis_matrix(data, q, v)
    assert np.abs(got - expected).max() <= 1e-6 * max(1.0, np.abs(expected).max())


def test_mass_matrix_rate_minus_twice_coriolis_is_skew(robot):
    """P2: Ddot - 2C skew, with Ddot a finite difference of D along qdot."""
    data = robot.create_data()
    q, v, _, _ = random_state(robot, 4)
    h = 1e-6
    d_dot = (
        robot.mass_matrix(data, pin.integrate(robot.model, q, h * v))
        - robot.mass_matrix(data, pin.integrate(robot.model, q, -h * v))
    ) / (2 * h)
    n = d_dot - 2 * robot.coriolis_matrix(data, q, v)
    scale = max(1.0, np.abs(d_dot).max())
    assert np.abs(n + n.T).max() <= 1e-6 * scale
    assert abs(v @ n @ v) <= 1e-6 * scale * (v @ v)


@pytest.mark.parametrize("seed", [0, 1])
def test_mass_matrix_is_symmetric_positive_definite(robot, seed):
    """P1."""
    d = robot.mass_matrix(robot.create_data(), random_state(robot, seed)[0])
    assert np.array_equal(d, d.T)
    assert np.linalg.eigvalsh(d).min() > 0.0


def test_gravity_torque_is_gradient_of_potential_energy(robot):
    data = robot.create_data()
    q = random_state(robot, 7)[0]
    h = 1e-6
    grad = np.array(
        [
            (robot.potential_energy(data, q + h * e) - robot.potential_energy(data, q - h * e))
            / (2 * h)
            for e in np.eye(robot.nv)
        ]
    )
    assert np.allclose(robot.gravity_torque(data, q), grad, atol=1e-6)


def test_perturbed_parameters_are_physical_and_within_the_asked_error():
    robot = builtin_robot("panda")
    wrong = robot.perturbed_parameters(0.3, seed=11)
    true = robot.parameters
    masses_true, masses_wrong = true[::10], wrong[::10]
    assert np.all(np.abs(masses_wrong / masses_true - 1.0) <= 0.3 + 1e-12)
    assert not np.allclose(wrong, true)
    other = robot.with_parameters(wrong)
    np.testing.assert_allclose(other.parameters, wrong, rtol=1e-12, atol=1e-12)
    d = other.mass_matrix(other.create_data(), robot.neutral())
    assert np.linalg.eigvalsh(d).min() > 0.0
    # the estimate changes the dynamics, never the kinematics
    data, data_other = robot.create_data(), other.create_data()
    q = robot.neutral()
    assert robot.grasp_pose(data, q).isApprox(other.grasp_pose(data_other, q), 1e-14)
