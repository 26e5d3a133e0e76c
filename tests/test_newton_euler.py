"""The regressor's products by recursion against Pinocchio's polarised regressor.

:func:`coopadapt.kernels.newton_euler.polarised_products` gives ``Y_r x`` and ``Y_r^T s``
without forming ``Y_r``; here Pinocchio's two regressor passes (independent code) form it,
and the products agree to round-off: the largest difference seen was 1.3e-15 of the largest
entry (the branching tree; 7e-16 for two Pandas), against a tolerance of 1e-12 of it. A
sign or a frame wrong in any term moves the products by a share of order one.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coopadapt.control import AdaptiveController, ControllerState
from coopadapt.kernels.newton_euler import polarised_products, recursion_index, recursion_work
from coopadapt.model.placements import JointKinematics
from coopadapt.plant import Plant, Sensors
from coopadapt.trajectory import Hold
from systems import SYSTEMS, box_load, branching_tree, two_pandas

RELATIVE = 1e-12  # of the largest entry; measured 1.3e-15 at most


def _products_against_pinocchio(model, q, seed):
    rng = np.random.default_rng(seed)
    n = model.nv
    qdot, half_sum, half_difference, acceleration, s = rng.normal(size=(5, n))
    parameters = np.concatenate(
        [model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)]
    ) * rng.uniform(0.5, 1.5, size=10 * (model.njoints - 1))
    weightless = pin.Model(model)
    weightless.gravity = pin.Motion.Zero()
    data = model.createData()
    expected = pin.computeJointTorqueRegressor(
        model, data, q, half_sum, acceleration
    ) - pin.computeJointTorqueRegressor(weightless, data, q, half_difference, np.zeros(n))
    pin.computeJointJacobiansTimeVariation(model, data, q, qdot)  # what the controller runs
    joints = JointKinematics(model, data)
    joints.refresh()
    index = recursion_index(model, parameters.size)
    assert index is not None
    gravity6 = np.concatenate([model.gravity.linear, model.gravity.angular])
    y_p, y_s = np.full(n, np.nan), np.full(parameters.size, np.nan)  # written whole
    polarised_products(index, gravity6, data.J, joints.placements, half_sum, half_difference,
                       acceleration, s, parameters, recursion_work(index), y_p, y_s)  # fmt: skip
    for got, want in ((y_p, expected @ parameters), (y_s, expected.T @ s)):
        np.testing.assert_allclose(got, want, rtol=0, atol=RELATIVE * np.abs(want).max())


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("make", SYSTEMS)
def test_recursive_products_equal_pinocchios_polarised_regressor(make, seed):
    system, q, _ = make()
    q = q + 0.3 * np.random.default_rng(seed).normal(size=q.size)
    _products_against_pinocchio(system.stacked_model().model, q, seed)


@pytest.mark.parametrize("seed", [3, 4])
def test_recursive_products_cover_every_listed_joint_kind_on_a_branching_tree(seed):
    model = branching_tree()
    bound = np.ones(model.nq)
    _products_against_pinocchio(model, pin.randomConfiguration(model, -bound, bound), seed)


def test_recursion_refuses_joints_it_does_not_cover_and_other_parameter_counts():
    model = branching_tree()
    assert recursion_index(model, 10 * (model.njoints - 1)) is not None
    assert recursion_index(model, 10 * (model.njoints - 1) - 10) is None
    for other in (pin.JointModelSpherical(), pin.JointModelComposite(pin.JointModelRX())):
        extended = pin.Model(model)  # a ball joint (three velocities), a one-velocity composite
        joint = extended.addJoint(0, other, pin.SE3.Identity(), "other")
        extended.appendBodyToJoint(joint, pin.Inertia.Random(), pin.SE3.Identity())
        assert recursion_index(extended, 10 * (extended.njoints - 1)) is None


def _through_pinocchio(monkeypatch, system, load_pose) -> AdaptiveController:
    """A controller whose kinematics come from Pinocchio's pass (the compiled ones refused)."""
    with monkeypatch.context() as patch:
        patch.setattr("coopadapt.control.adaptive.terms_layout", lambda model: None)
        controller = AdaptiveController(system, Hold(load_pose))
    assert controller._step_args is None
    return controller


@pytest.mark.parametrize("make", SYSTEMS)
def test_controller_torques_and_rates_equal_those_from_pinocchios_regressor(monkeypatch, make):
    """The controller's default path (the recursion) against its regressor path."""
    system, q, load_pose = make()
    rng = np.random.default_rng(5)
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    state = state._replace(qdot=state.qdot + 0.1 * rng.normal(size=q.size))
    meas = Sensors(plant).measure(state, np.zeros(system.nv))
    robots = np.concatenate([r.parameters for r in system.robots])
    estimates = ControllerState(robots * rng.uniform(0.5, 1.5, robots.size), box_load().parameters)
    by_recursion = AdaptiveController(system, Hold(load_pose))
    assert not by_recursion.regressor_passes
    by_regressor = _through_pinocchio(monkeypatch, system, load_pose)
    object.__setattr__(by_regressor, "_recursion_args", None)  # the fallback's path
    assert by_regressor.regressor_passes
    got, want = by_recursion.compute(meas, estimates), by_regressor.compute(meas, estimates)
    for a, b in ((got.tau, want.tau), (got.robot_parameter_rate, want.robot_parameter_rate)):
        assert np.abs(b).max() > 0.0
        np.testing.assert_allclose(a, b, rtol=0, atol=RELATIVE * np.abs(b).max())


def test_controller_with_copied_joint_placements_computes_as_with_views(monkeypatch):
    """Where Pinocchio's data cannot be viewed in place, the refreshed copies give the same.

    Both controllers take their kinematics from Pinocchio's pass, which the copies follow.
    """
    system, q, load_pose = two_pandas()
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    meas = Sensors(plant).measure(state, np.zeros(system.nv))
    estimates = ControllerState(np.concatenate([r.parameters for r in system.robots]),
                                box_load().parameters)  # fmt: skip
    with_views = _through_pinocchio(monkeypatch, system, load_pose)
    monkeypatch.setattr("coopadapt.model.placements._vector_view", lambda *args: None)
    with_copies = _through_pinocchio(monkeypatch, system, load_pose)
    assert with_copies._refresh_joints is not None and with_views._refresh_joints is None
    got, want = with_copies.compute(meas, estimates), with_views.compute(meas, estimates)
    np.testing.assert_array_equal(got.tau, want.tau)
    np.testing.assert_array_equal(got.robot_parameter_rate, want.robot_parameter_rate)
