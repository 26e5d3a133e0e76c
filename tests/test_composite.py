"""The composite law's arithmetic against independent computations (tests/composite_oracle.py).

The prediction regressors against Pinocchio's D, C and g and a free-flyer load; the filter
against the exact zero-order-hold solution of its ODE (SciPy); the whole controller output
at general samples (started filters, information matrices, an internal-force integral)
against the oracle; the compiled step against its plain formula.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import cont2discrete

from composite_oracle import composite_terms, load_terms, robot_terms
from coopadapt.control import (
    Composite,
    CompositeController,
    ControllerState,
    Gains,
    InternalState,
    Weighting,
)
from coopadapt.control.composite import PredictionState
from coopadapt.kernels.composite import composite_step, load_prediction_terms
from coopadapt.plant.sensors import Measurement
from coopadapt.spatial import se3
from coopadapt.trajectory import Waypoints
from oracle import Oracle, weighting
from systems import two_pandas, two_planar_arms


@functools.cache
def _system(name):
    return two_planar_arms(4) if name == "planar" else two_pandas()


def _relative(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-12))


def _spd(rng, size, scale):
    a = rng.standard_normal((size, size))
    return scale * (a @ a.T / size + np.eye(size))


def _setup(name, seed):
    """A composite controller with random gains, a started state and a general sample."""
    system, q0, pose = _system(name)
    rng = np.random.default_rng(seed)
    n, m, k = system.nv, system.task.dim, system.n_robots
    p = sum(r.n_parameters for r in system.robots)
    gains = Gains(
        gamma=2.5,
        k_r=rng.uniform(5.0, 15.0, n),
        k_o=rng.uniform(20.0, 60.0, m),
        k_f=rng.uniform(0.2, 0.8, m * k),
        adaptation_robot=rng.uniform(0.01, 0.1, p),
        adaptation_load=rng.uniform(0.2, 1.0, 10),
        null_space_gain=1.0,
        k_i=rng.uniform(10.0, 80.0, m * k),
    )
    turn = (0.3, -0.2, 0.5) if system.task.is_full else (0.0, 0.0, 0.5)
    target = pose * se3((0.06, -0.04, 0.05 if system.task.is_full else 0.0), rpy=turn)
    trajectory = Waypoints((0.0, 2.0), (pose, target))
    law = Weighting("capped", 0.9, 2.0)
    squeeze = rng.uniform(-10.0, 10.0, m * k)
    settings_ = Composite(
        bandwidth=rng.uniform(5.0, 30.0),
        load_force_gain=rng.uniform(0.5, 2),
        load_moment_gain=rng.uniform(50, 200),
        robot_gain=rng.uniform(1, 20),
    )
    period = 2e-3
    controller = CompositeController(
        system,
        trajectory,
        gains,
        law,
        internal_force=squeeze,
        control_period=period,
        composite=settings_,
    )
    oracle = Oracle(
        system,
        trajectory,
        gains,
        lambda t: weighting(law.kind, law.rate, law.w_max, t),
        (None,) * k,
        squeeze,
    )
    blocks = [(r.nv, r.n_parameters) for r in system.robots]
    prediction = PredictionState(
        rng.standard_normal((m, 11)),
        tuple(rng.standard_normal((ni, pi + 1)) for ni, pi in blocks),
        _spd(rng, 10, 5.0),
        tuple(_spd(rng, pi, 30.0) for _, pi in blocks),
        None,
        None,
        rng.standard_normal(n),
    )
    prediction = prediction._replace(
        load_covariance=np.linalg.inv(prediction.load_information),
        robot_covariance=tuple(np.linalg.inv(a) for a in prediction.robot_information),
    )
    state = ControllerState(
        np.concatenate(
            [r.perturbed_parameters(0.4, seed=seed + i) for i, r in enumerate(system.robots)]
        ),
        np.array([1.3, 0.02, -0.01, 0.03, 0.02, 0.001, 0.03, -0.002, 0.001, 0.025]),
        InternalState(rng.standard_normal(m * k), prediction),
    )
    q = q0 + 0.15 * rng.standard_normal(n)
    if system.task.is_full:
        dp, rv = 0.02 * rng.standard_normal(3), 0.1 * rng.standard_normal(3)
    else:
        dp, rv = np.r_[0.02 * rng.standard_normal(2), 0.0], np.r_[0.0, 0.0, 0.1 * rng.normal()]
    meas = Measurement(
        rng.uniform(0.3, 1.7),
        q,
        rng.standard_normal(n),
        pose.translation + dp,
        pose.rotation @ se3(rpy=tuple(rv)).rotation,
        0.3 * rng.standard_normal(m),
        5.0 * rng.standard_normal(m * k),
    )
    return controller, oracle, state, meas


# Worst relative mismatch measured over 12 samples (6 each on two planar 4R arms and two
# Pandas), and the tolerance, about 50 times above it: the oracle's exact differences and
# Richardson-differenced M(R) agree with the kernels to 1e-13. A dropped term, a flipped
# sign, the filter's old state or the information of the wrong sample moves them by 1e-3
# and more.
TOLERANCE = {
    "tau": 5e-12,  # measured 7.1e-14 (with the internal-force integral)
    "load_parameter_rate": 1e-12,  # 1.5e-14
    "robot_parameter_rate": 1e-11,  # 2.2e-13
    "prediction_error": 3e-13,  # 5.3e-15
    "load_filter": 1e-13,  # 2.0e-15
    "robot_filters": 3e-12,  # 6.4e-14
    "information": 2e-12,  # 3.1e-14
    "covariance": 1e-12,  # 1.8e-14 (the Woodbury update against numpy.linalg.inv)
    "force_integral": 5e-15,  # 7.7e-17
}


@pytest.mark.parametrize("name", ["planar", "pandas"])
@settings(max_examples=6, derandomize=True, deadline=None)
@given(seed=st.integers(0, 2**16))
def test_composite_law_matches_the_independent_oracle_at_general_samples(name, seed):
    controller, oracle, state, meas = _setup(name, seed)
    out = controller.compute(meas, state)
    paper = oracle(meas, state, state.internal.force_integral)
    expected = composite_terms(controller, meas, state, paper)
    nxt = out.next_internal.prediction
    worst = {
        "tau": _relative(out.tau, paper["tau"]),
        "load_parameter_rate": _relative(out.load_parameter_rate, expected["load_parameter_rate"]),
        "robot_parameter_rate": _relative(
            out.robot_parameter_rate, expected["robot_parameter_rate"]
        ),
        "prediction_error": _relative(out.prediction_error, expected["prediction_error"]),
        "load_filter": _relative(nxt.load_filter, expected["load"]["filter"]),
        "robot_filters": max(
            _relative(a, b["filter"])
            for a, b in zip(nxt.robot_filters, expected["robots"], strict=True)
        ),
        "information": max(
            _relative(a, b["information"])
            for a, b in zip(
                (nxt.load_information, *nxt.robot_information),
                (expected["load"], *expected["robots"]),
                strict=True,
            )
        ),
        "covariance": max(
            _relative(a, b["covariance"])
            for a, b in zip(
                (nxt.load_covariance, *nxt.robot_covariance),
                (expected["load"], *expected["robots"]),
                strict=True,
            )
        ),
    }
    m = controller.system.task.dim
    rot = meas.load_rotation
    error = paper["internal_force_desired"] - paper["internal_force"]
    load_axes = np.concatenate(
        [
            (np.kron(np.eye(2), rot).T @ oracle.embed(error[i * m : (i + 1) * m]))[oracle.rows]
            for i in range(controller.system.n_robots)
        ]
    )
    z_next = state.internal.force_integral + controller.control_period * load_axes
    worst["force_integral"] = _relative(out.next_internal.force_integral, z_next)
    np.testing.assert_array_equal(nxt.torque, out.tau)
    failed = {key: v for key, v in worst.items() if v > TOLERANCE[key]}
    assert not failed, (failed, worst)


def test_the_filter_is_the_exact_solution_of_its_ode_for_the_input_held_at_its_sample():
    """zeta' = l (z - zeta) with z over (t_{k-1}, t_k] held at z(t_k), integrated by SciPy
    (RK45, rtol 1e-11): the compiled step agrees to 1e-11 (measured 2.6e-13) over 50 periods,
    started at ``[-l Y_p(0) | 0]`` as the law requires."""
    from scipy.integrate import solve_ivp

    rng = np.random.default_rng(3)
    bandwidth, period, steps = 12.0, 2e-3, 50
    decay = np.exp(-bandwidth * period)
    samples = rng.standard_normal((steps + 1, 1, 3))  # z_k (rows 1, p 2, + the measurement)
    scaled = 0.7 * np.ones((1, 2))
    state, _, _, _, _, _ = composite_step(
        np.empty((0, 0)),
        samples[0],
        scaled,
        decay,
        np.eye(2),
        np.eye(2),
        np.ones(1),
        period,
        np.zeros(2),
        np.zeros(2),
        True,
    )
    exact = state.ravel().copy()
    for k in range(1, steps + 1):
        state, *_ = composite_step(
            state,
            samples[k],
            scaled,
            decay,
            np.eye(2),
            np.eye(2),
            np.ones(1),
            period,
            np.zeros(2),
            np.zeros(2),
            False,
        )
        held = samples[k].ravel()
        exact = solve_ivp(
            lambda t, x, z=held: bandwidth * (z - x), (0.0, period), exact, rtol=1e-11, atol=1e-13
        ).y[:, -1]
        assert np.allclose(state.ravel(), exact, rtol=1e-11, atol=1e-12), k
    np.testing.assert_allclose(
        cont2discrete(
            tuple(np.array([[x]]) for x in (-bandwidth, bandwidth, 1.0, 0.0)), period, "zoh"
        )[0],
        [[decay]],
        rtol=1e-14,
    )


@pytest.mark.parametrize("start", [True, False], ids=["first-sample", "started"])
def test_composite_step_is_its_plain_formula(start):
    """The compiled step against NumPy: W, eps, Gamma(k + 1), its inverse (Woodbury) and the
    rate. Measured worst relative 5.1e-16; the tolerance 1e-13."""
    rng = np.random.default_rng(7)
    rows, p, period, decay = 7, 70, 2e-3, 0.98
    z = rng.standard_normal((rows, p + 1))
    scaled = rng.standard_normal((rows, p))
    old = rng.standard_normal((rows, p + 1))
    info = _spd(rng, p, 20.0)
    weights, tracking, p_hat = (
        rng.uniform(0, 10, rows),
        rng.standard_normal(p),
        rng.standard_normal(p),
    )
    new, gain, cov, eps, rate, ok = composite_step(
        old, z, scaled, decay, info, np.linalg.inv(info), weights, period, tracking, p_hat, start
    )
    expect = np.c_[-scaled, np.zeros(rows)] if start else decay * old + (1 - decay) * z
    w = scaled + expect[:, :p]
    eps_expect = w @ p_hat - expect[:, p]
    gain_expect = info + period * w.T @ np.diag(weights) @ w
    rate_expect = -np.linalg.solve(gain_expect, tracking + w.T @ (weights * eps_expect))
    assert ok
    for got, want in (
        (new, expect),
        (eps, eps_expect),
        (gain, gain_expect),
        (cov, np.linalg.inv(gain_expect)),
        (rate, rate_expect),
    ):
        assert _relative(got, want) < 1e-13, _relative(got, want)
    if start:
        assert np.all(eps == 0.0)


@pytest.mark.parametrize("name", ["planar", "pandas"])
def test_the_prediction_regressors_are_pinocchios_momentum_and_rest(name):
    """The kernels' ``l Y_p`` and ``Y_q - l Y_p`` against the oracle's exact differences of
    Pinocchio's ``D qdot``, ``g - C^T qdot`` and the free-flyer's ``M xdot``, ``N xdot + G_l
    - Mdot xdot``. Measured worst relative 4.7e-14 (robots), 9.4e-15 (the load); the
    tolerance 1e-12. A wrong term moves them by 1e-3 and more."""
    controller, _, state, meas = _setup(name, 11)
    system = controller.system
    rows = list(system.task.rows)
    bandwidth = controller.composite.bandwidth
    twist6 = np.zeros(6)
    twist6[rows] = meas.load_twist
    z, scaled = load_prediction_terms(
        np.asarray(rows),
        np.asarray(system.task_columns),
        meas.load_rotation,
        twist6,
        system.gravity,
        system.grasp_points,
        meas.wrenches,
        bandwidth,
    )
    y_p, y_q = load_terms(system.gravity, meas.load_rotation, twist6)
    assert _relative(scaled, bandwidth * y_p[rows]) < 1e-12
    assert _relative(z[:, :10], y_q[rows] - bandwidth * y_p[rows]) < 1e-12
    from coopadapt.kernels.composite import robot_prediction_terms

    model = system.stacked_model().model
    data = model.createData()
    pin.computeJointJacobiansTimeVariation(model, data, meas.q, meas.qdot)
    for (sl, _, joints, supports), robot in zip(
        controller._robot_groups, system.robots, strict=True
    ):
        placements = np.array([data.oMi[j].homogeneous[:3] for j in joints])
        z, scaled = robot_prediction_terms(
            placements,
            data.J[:, sl],
            data.dJ[:, sl],
            meas.qdot[sl],
            supports,
            system.gravity,
            bandwidth,
            np.zeros(robot.nv),
        )
        y_p, y_q = robot_terms(robot, meas.q[sl], meas.qdot[sl])
        assert _relative(scaled, bandwidth * y_p) < 1e-12
        assert _relative(z[:, :-1], y_q - bandwidth * y_p) < 1e-12
