"""Copies and pickles of the plant and the controllers compute what the originals compute.

Both keep views into their Pinocchio data (``data.J``, ``data.M``, the joints' placements)
that each pass refreshes in place; a copy of such a view is a frozen array, which made a
copied controller's torques those of the Jacobians at the copy (1.6-1.9 N m off 0.2 s
later, two Pandas) and a copied plant's step wrong by 7.5e-6 rad; the constraintDynamics
backend could not be copied at all (Pinocchio's constraint models do not pickle). They now
rebuild on copy.
Each case copies after a first use, moves the original to another state, and compares
there: exact equality, since both run the same code on the same numbers.
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from coopadapt.control import AdaptiveController, ControllerState
from coopadapt.control.composite import Composite, CompositeController
from coopadapt.plant import Plant, Sensors
from coopadapt.trajectory import Hold
from systems import box_load, two_pandas

COPIES = [
    pytest.param(copy.deepcopy, id="deepcopy"),
    pytest.param(lambda x: pickle.loads(pickle.dumps(x)), id="pickle"),
]


def _states(plant, q, pose):
    """A start state and one 0.1 s later under a torque away from holding."""
    start = plant.initial_state(pose, q)
    tau = plant.holding_torques(start, np.zeros(6 * plant.system.n_robots))
    moved = plant.advance(start, 1.2 * tau, 0.1)
    return start, moved, tau


@pytest.mark.parametrize("copier", COPIES)
@pytest.mark.parametrize("backend", ["kkt", "pinocchio"])
def test_a_copied_plant_steps_as_the_original(backend, copier):
    system, q, pose = two_pandas()
    plant = Plant(system, box_load(), step=2e-3, backend=backend)
    start, moved, tau = _states(plant, q, pose)
    plant.step(start, tau, 2e-3)
    twin = copier(plant)
    want, got = plant.step(moved, tau, 2e-3), twin.step(moved, tau, 2e-3)
    np.testing.assert_array_equal(got.q, want.q)
    np.testing.assert_array_equal(got.qdot, want.qdot)


@pytest.mark.parametrize("copier", COPIES)
@pytest.mark.parametrize("composite", [False, True], ids=["paper", "composite"])
def test_a_copied_controller_computes_as_the_original(composite, copier):
    system, q, pose = two_pandas()
    plant = Plant(system, box_load(), step=2e-3)
    start, moved, tau = _states(plant, q, pose)
    sensors = Sensors(plant)
    if composite:
        controller = CompositeController(system, Hold(pose), control_period=2e-3,
                                         composite=Composite())  # fmt: skip
    else:
        controller = AdaptiveController(system, Hold(pose))
    robots = np.concatenate([r.parameters for r in system.robots])
    estimates = ControllerState(1.2 * robots, box_load().parameters)
    first = controller.compute(sensors.measure(start, tau), estimates)
    estimates = estimates._replace(internal=first.next_internal)  # the composite's filters
    twin = copier(controller)
    meas = sensors.measure(moved, tau)
    want, got = controller.compute(meas, estimates), twin.compute(meas, estimates)
    _assert_same(got, want)


def _assert_same(got, want):
    """Equal arrays and numbers, through tuples (the outputs, the composite's filters)."""
    if isinstance(want, tuple):
        assert isinstance(got, tuple) and len(got) == len(want)
        for a, b in zip(got, want, strict=True):
            _assert_same(a, b)
    elif isinstance(want, np.ndarray):
        np.testing.assert_array_equal(got, want)
    else:
        assert got == want or (got != got and want != want)  # NaN equals NaN here
