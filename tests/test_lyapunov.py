"""The weighting's rate and the Lyapunov function V against independent computations.

lambda must be d/dt log w (Eqs. 36, 41-42) for every weighting, including around the cap;
V of Eq. (53) (the compiled kernel and the loop's ``lyapunov_terms``) must equal the plain
formula with the true D from Pinocchio's ``crba`` and the load's M from a free-flyer model.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopadapt.control import AdaptiveController, Gains, Weighting
from coopadapt.kernels.lyapunov import lyapunov_value
from coopadapt.plant import Plant, Sensors
from coopadapt.sim import lyapunov_terms
from coopadapt.spatial import se3
from coopadapt.trajectory import Waypoints
from systems import box_load, two_pandas, two_planar_arms, wrong_estimates

LAWS = {
    "exponential": Weighting("exponential", 0.8),
    "capped": Weighting("capped", 1.2, 3.0),  # caps at t = ln 3 / 1.2 = 0.9155 s
    "constant": Weighting("constant"),
}


@pytest.mark.parametrize("kind", list(LAWS))
@pytest.mark.parametrize("t", [0.0 + 1e-3, 0.4, 0.9155 - 2e-4, 0.9155 + 2e-4, 2.0])
def test_lambda_is_the_time_derivative_of_log_w(kind, t):
    law = LAWS[kind]
    h = 1e-5
    w, lam = law(t)
    slope = (math.log(law(t + h)[0]) - math.log(law(t - h)[0])) / (2 * h)
    # exact for exp(rate t) (log is linear): measured 1e-11 absolute; 1e-8 allowed
    assert lam == pytest.approx(slope, abs=1e-8)
    assert w > 0.0


@pytest.mark.parametrize("kind", list(LAWS))
def test_weighting_follows_its_documented_law(kind):
    law = LAWS[kind]
    for t in (0.0, 0.5, 1.0, 3.0):
        expected = {
            "exponential": math.exp(0.8 * t),
            "capped": min(math.exp(1.2 * t), 3.0),
            "constant": 1.0,
        }[kind]
        assert law(t)[0] == pytest.approx(expected, rel=1e-14)


def _load_mass_matrix(load, rotation):
    """M(R) = X M_b X^T with M_b from Pinocchio's free-flyer crba (independent of load.py)."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "load")
    model.appendBodyToJoint(
        joint, pin.Inertia.FromDynamicParameters(load.parameters), pin.SE3.Identity()
    )
    data = model.createData()
    mass_b = pin.crba(model, data, pin.neutral(model)).copy()
    mass_b = np.triu(mass_b) + np.triu(mass_b, 1).T
    xm = np.kron(np.eye(2), rotation)
    return xm @ mass_b @ xm.T


def _robot_mass_matrix(system, q):
    blocks = []
    for robot, s in zip(system.robots, system.slices, strict=True):
        mass = pin.crba(robot.model, robot.model.createData(), q[s]).copy()
        blocks.append(np.triu(mass) + np.triu(mass, 1).T)
    n = system.nv
    out = np.zeros((n, n))
    for s, block in zip(system.slices, blocks, strict=True):
        out[s, s] = block
    return out


def _expected_v(system, load, q, w, s_r, s_o6, rotation, p_err_r, gam_r, p_err_o, gam_o):
    rho_r, rho_o = w * s_r, w * s_o6
    return (
        0.5 * rho_r @ _robot_mass_matrix(system, q) @ rho_r
        + 0.5 * rho_o @ _load_mass_matrix(load, rotation) @ rho_o
        + 0.5 * np.sum(gam_r * p_err_r**2)
        + 0.5 * np.sum(gam_o * p_err_o**2)
    )


@pytest.mark.parametrize("name", ["planar", "pandas"])
@settings(max_examples=5, derandomize=True, deadline=None)
@given(seed=st.integers(0, 2**16))
def test_lyapunov_kernel_matches_the_plain_formula(name, seed):
    system, q0, pose = two_planar_arms(4) if name == "planar" else two_pandas()
    rng = np.random.default_rng(seed)
    load = box_load()
    n, rows = system.nv, list(system.task.rows)
    m = len(rows)
    q = q0 + 0.2 * rng.standard_normal(n)
    qdot, v_r, twist, v_o = (rng.standard_normal(size) for size in (n, n, m, m))
    s_r, s_o = qdot - v_r, twist - v_o
    rotation = pose.rotation @ se3(rpy=(0, 0, rng.normal())).rotation
    if system.task.is_full:
        rotation = se3(rpy=tuple(rng.normal(size=3))).rotation
    p = sum(r.n_parameters for r in system.robots)
    est_r, true_r, est_o, true_o = (rng.standard_normal(size) for size in (p, p, 10, 10))
    p_err_r, p_err_o = est_r - true_r, est_o - true_o
    gam_r, gam_o = rng.uniform(0, 50, p), rng.uniform(0, 5, 10)
    k_r, k_o = rng.uniform(1, 20, n), rng.uniform(10, 60, m)
    w = float(rng.uniform(0.5, 3.0))
    mass_upper = np.triu(_robot_mass_matrix(system, q))  # only the upper triangle is read
    value, dissipation = lyapunov_value(
        w, qdot, v_r, twist, v_o, mass_upper, rotation, load.body_mass_matrix, np.array(rows),
        est_r, true_r, gam_r, est_o, true_o, gam_o, k_r, k_o,
    )  # fmt: skip
    s_o6 = np.zeros(6)
    s_o6[rows] = s_o
    expected = _expected_v(system, load, q, w, s_r, s_o6, rotation, p_err_r, gam_r, p_err_o, gam_o)
    # measured 2.7e-16 relative (10 samples); 1e-12 allowed
    assert value == pytest.approx(expected, rel=1e-12)
    assert dissipation == pytest.approx(
        w**2 * (np.sum(k_r * s_r**2) + np.sum(k_o * s_o**2)), rel=1e-12
    )


@pytest.mark.parametrize("name", ["planar", "pandas"])
def test_lyapunov_terms_of_the_loop_use_the_plants_truth(name):
    """sim.lyapunov_terms: true D, M, P and true velocities less the references."""
    system, q, pose = two_planar_arms(4) if name == "planar" else two_pandas()
    load = box_load()
    plant = Plant(system, load)
    m = system.task.dim
    state = plant.initial_state(pose, q, np.linspace(0.05, -0.04, m))
    state = state._replace(t=0.7, qdot=state.qdot + 0.1 * np.cos(np.arange(system.nv)))
    law = Weighting("exponential", 0.6)
    gains = Gains(adaptation_robot=0.07, adaptation_load=0.8, k_r=12.0, k_o=40.0)
    target = pose * se3((0.05, 0.0, 0.0))
    controller = AdaptiveController(system, Waypoints((0.0, 1.5), (pose, target)), gains, law)
    estimates = wrong_estimates(system)
    meas = Sensors(plant).measure(state, np.zeros(system.nv))
    out = controller.compute(meas, estimates)
    value, rate = lyapunov_terms(plant, controller, state, out, estimates)
    w = math.exp(0.6 * 0.7)
    s_r = state.qdot - out.reference_velocity
    twist = plant.load_twist(state)
    s_o6 = np.zeros(6)
    s_o6[list(system.task.rows)] = twist - out.load_reference_velocity
    truth_r = np.concatenate([r.parameters for r in system.robots])
    expected = _expected_v(
        system, load, state.q, w, s_r, s_o6, plant.load_rotation(state),
        estimates.robot_parameters - truth_r, np.full(truth_r.size, 1 / 0.07),
        estimates.load_parameters - load.parameters, np.full(10, 1 / 0.8),
    )  # fmt: skip
    assert value == pytest.approx(expected, rel=1e-12)  # measured 1e-16
    assert rate == pytest.approx(w**2 * (12.0 * s_r @ s_r + 40.0 * s_o6 @ s_o6), rel=1e-12)
