"""Reference signals: analytic rates against finite differences along a simulated run."""

from __future__ import annotations

import numpy as np
import pytest

from coopadapt.control import (
    AdaptiveController,
    CostSum,
    Gains,
    ManipulabilityCost,
    QuadraticCost,
    Weighting,
)
from coopadapt.control.reference import load_reference
from coopadapt.model.task import SPATIAL
from coopadapt.plant import Plant, Sensors
from coopadapt.sim import run_closed_loop
from coopadapt.spatial import se3
from coopadapt.trajectory import Hold, Waypoints
from systems import box_load, two_pandas, two_planar_arms, wrong_estimates

H = 1e-5  # s


def _case(name):
    system, q, pose = two_planar_arms(4) if name == "planar" else two_pandas()
    costs = [
        CostSum((QuadraticCost(q[s] + 0.2), ManipulabilityCost(r, weight=0.1)))
        for r, s in zip(system.robots, system.slices, strict=True)
    ]
    target = pose * se3((0.05, 0.03, 0.02), rpy=(0.0, 0.1, 0.2))
    controller = AdaptiveController(
        system,
        Waypoints((0.0, 1.0), (pose, target)),
        Gains(gamma=3.0, null_space_gain=2.0),
        Weighting("constant"),
        costs=costs,
    )
    plant = Plant(system, box_load(), step=1e-3)
    return system, plant, controller, plant.initial_state(pose, q)


@pytest.mark.parametrize("name", ["planar", "pandas"])
def test_reference_velocity_rates_match_finite_differences_along_a_run(name):
    """vdot_r and vdot_o (from q, qdot only) equal d/dt of v_r and v_o along the plant motion."""
    system, plant, controller, state = _case(name)
    estimates = wrong_estimates(system)
    log = run_closed_loop(plant, controller, state, estimates, 0.3, 1e-3, record_lyapunov=False)
    assert log.failure is None
    state = log.final_state
    tau = log.array("tau")[-1]
    sensors = Sensors(plant)
    outs = []
    for _ in range(3):  # second-order one-sided difference along the true motion
        outs.append(controller.compute(sensors.measure(state, tau), estimates))
        state = plant.advance(state, tau, H)
    for value, rate in (
        ("reference_velocity", "reference_velocity_rate"),
        ("load_reference_velocity", "load_reference_velocity_rate"),
    ):
        f0, f1, f2 = (getattr(o, value) for o in outs)
        fd = (-3.0 * f0 + 4.0 * f1 - f2) / (2.0 * H)
        analytic = getattr(outs[0], rate)
        scale = max(1e-3, np.abs(analytic).max())
        assert np.abs(fd - analytic).max() < 1e-5 * scale + 1e-7, value


def test_closed_loop_on_the_reference_gives_edot_equal_minus_gamma_e():
    """With xdot = v_o exactly, the SO(3) log error obeys edot = -gamma e (docs, Eq. 34)."""
    rng = np.random.default_rng(0)
    desired = Waypoints((0.0, 2.0), (se3((0, 0, 0)), se3((0.2, 0.1, 0.3), rpy=(0.5, -0.3, 0.8))))
    sample = desired.sample(0.7)
    rotation = sample.rotation @ se3(rpy=0.4 * rng.standard_normal(3)).rotation
    position = sample.position + 0.05 * rng.standard_normal(3)
    gamma = 2.5
    ref = load_reference(SPATIAL, position, rotation, np.zeros(6), sample, gamma)
    # move with the reference velocity: recompute the error rate with xdot = v_o
    on_ref = load_reference(SPATIAL, position, rotation, ref.velocity, sample, gamma)
    np.testing.assert_allclose(on_ref.error_rate, -gamma * on_ref.error, atol=1e-12)


def test_reference_matches_the_paper_when_the_error_is_zero():
    """With R = R_d: v_o = xdot_d - gamma e (Eq. 34) exactly."""
    desired = Hold(se3((0.1, 0.2, 0.3), rpy=(0.1, 0.2, 0.3))).sample(0.0)
    position = desired.position + np.array([0.01, -0.02, 0.03])
    ref = load_reference(SPATIAL, position, desired.rotation, np.zeros(6), desired, 2.0)
    np.testing.assert_allclose(ref.velocity, -2.0 * np.r_[0.01, -0.02, 0.03, 0, 0, 0], atol=1e-15)
