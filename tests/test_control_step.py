"""The controller's sample in one compiled call against its path through Pinocchio's pass.

:func:`coopadapt.kernels.control_step.control_step` takes the kinematics from the compiled
recursion (:func:`coopadapt.kernels.rigid_body.pass_kinematics`, tested against
``computeJointJacobiansTimeVariation`` in ``tests/test_rigid_body.py``) and the grasp
placements from the joints'; the controller built with that recursion refused takes
Pinocchio's pass and frame placements, then the same kernels in separate calls. Every output
agrees to round-off: at most 1.3e-15 of a field's largest entry over the cases here
(measured), against a tolerance of 1e-12 of it; a Jacobian rate's sign flipped moves the
reference acceleration by a share of order one. The estimates' Euler step
(:func:`coopadapt.kernels.integrate.euler_steps`) is NumPy's arithmetic, bit for bit, and a
rate of the wrong size is refused before it.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from coopadapt.control import AdaptiveController, ControllerState
from coopadapt.control.composite import CompositeController
from coopadapt.errors import ShapeError
from coopadapt.kernels.integrate import euler_steps
from coopadapt.plant import Plant, Sensors
from coopadapt.sim import advance_estimates
from coopadapt.trajectory import Hold
from systems import SYSTEMS, box_load, two_pandas

RELATIVE = 1e-12  # of a field's largest entry; measured 1.3e-15 at most

#: the outputs compared, each an array
FIELDS = ("tau", "robot_parameter_rate", "load_parameter_rate", "error", "error_rate",
          "joint_velocity_error", "load_velocity_error", "null_gradient", "internal_force",
          "reference_velocity", "reference_acceleration", "reference_velocity_rate",
          "load_reference_velocity", "load_reference_velocity_rate")  # fmt: skip


def _pair(monkeypatch, system, trajectory):
    """The controller with its sample in one call, and one through Pinocchio's pass."""
    compiled = AdaptiveController(system, trajectory)
    with monkeypatch.context() as patch:
        patch.setattr("coopadapt.control.adaptive.terms_layout", lambda model: None)
        through_pinocchio = AdaptiveController(system, trajectory)
    assert compiled._step_args is not None and through_pinocchio._step_args is None
    return compiled, through_pinocchio


def _sample(system, q, load_pose, seed):
    """A measurement at a moving state of the closed chain, and estimates off the truth."""
    rng = np.random.default_rng(seed)
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    hold = plant.holding_torques(state, np.zeros(system.task.dim * system.n_robots))
    for _ in range(20):  # a state with velocity, on the constraint
        state = plant.step(state, hold + rng.normal(scale=3.0, size=hold.size), 2e-3)
    meas = Sensors(plant).measure(state, hold)
    robots = np.concatenate([r.parameters for r in system.robots])
    load = box_load().parameters
    estimates = ControllerState(robots * rng.uniform(0.5, 1.5, robots.size),
                                load * rng.uniform(0.5, 1.5, load.size))  # fmt: skip
    return meas._replace(t=0.3), estimates


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("make", SYSTEMS)
def test_the_sample_in_one_call_equals_the_sample_through_pinocchios_pass(monkeypatch, make, seed):
    system, q, load_pose = make()
    compiled, through_pinocchio = _pair(monkeypatch, system, Hold(load_pose))
    meas, estimates = _sample(system, q, load_pose, seed)
    got, want = compiled.compute(meas, estimates), through_pinocchio.compute(meas, estimates)
    for name in FIELDS:
        a, b = getattr(got, name), getattr(want, name)
        scale = np.abs(b).max()
        if scale == 0.0:  # e.g. the null-space gradient without costs: zero in both
            np.testing.assert_array_equal(a, b, err_msg=name)
        else:
            np.testing.assert_allclose(a, b, rtol=0, atol=RELATIVE * scale, err_msg=name)
    assert np.abs(got.reference_acceleration).max() > 0.0  # the Jacobians' rates entered
    # the grasp placements the sample left, as the error path reads them
    np.testing.assert_allclose(compiled._grasps, through_pinocchio._grasps, rtol=0, atol=1e-14)


def test_a_singular_grasp_jacobian_raises_what_the_path_through_pinocchio_raises(monkeypatch):
    """Two Pandas stretched straight up: the same error, word for word, from both paths."""
    system, q, load_pose = two_pandas()
    compiled, through_pinocchio = _pair(monkeypatch, system, Hold(load_pose))
    meas, estimates = _sample(system, q, load_pose, 0)
    singular = np.zeros_like(meas.q)  # every Panda joint at zero: the arm is singular
    meas = meas._replace(q=singular)
    errors = []
    for controller in (compiled, through_pinocchio):
        with pytest.raises(Exception) as err:
            controller.compute(meas, estimates)
        errors.append((type(err.value), str(err.value)))
    assert errors[0] == errors[1]
    assert errors[0][0].__name__ == "SingularJacobianError"


def test_the_composite_law_keeps_pinocchios_pass():
    """Its prediction terms read Pinocchio's joint placements after the sample."""
    system, _, load_pose = two_pandas()
    controller = CompositeController(system, Hold(load_pose), control_period=2e-3)
    assert controller._step_args is None


def test_the_estimates_euler_step_is_numpys_arithmetic_bit_for_bit():
    rng = np.random.default_rng(3)
    robot, robot_rate = rng.normal(size=(2, 140)) * 10.0 ** rng.uniform(-8, 3, size=(2, 140))
    load, load_rate = rng.normal(size=(2, 10))
    got = euler_steps(robot, robot_rate, load, load_rate, 2e-3)
    np.testing.assert_array_equal(got[0], robot + 2e-3 * robot_rate)
    np.testing.assert_array_equal(got[1], load + 2e-3 * load_rate)
    controller = SimpleNamespace(project=lambda state: state)
    estimates = ControllerState(robot, load)
    out = SimpleNamespace(robot_parameter_rate=robot_rate[:-1], load_parameter_rate=load_rate,
                          next_internal=None)  # fmt: skip
    with pytest.raises(ShapeError, match="robot parameter rate"):  # refused before the kernel
        advance_estimates(controller, estimates, out, 2e-3)
