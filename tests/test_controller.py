"""The paper's claims as tests on the simulated plant: Theorems 1-2, Corollary 1, Props 1-5."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from coopadapt import analysis
from coopadapt.analysis import independent
from coopadapt.control import (
    AdaptiveController,
    Gains,
    QuadraticCost,
    Weighting,
)
from coopadapt.model.system import CooperativeSystem, pose_error_world
from coopadapt.plant import Plant, Sensors
from coopadapt.spatial import se3
from coopadapt.trajectory import Circle, Hold, Waypoints
from systems import (
    box_load,
    rich_weighting,
    run_loop,
    run_rich,
    squeeze_wrenches,
    true_estimates,
    two_pandas,
    two_planar_arms,
    two_ppp_robots,
    wrong_estimates,
)

PLANAR_GAINS = Gains(
    gamma=3.0, k_r=10.0, k_o=50.0, adaptation_robot=0.02, adaptation_load=0.5, null_space_gain=3.0
)


def _step_target(pose):
    return pose * se3((0.05, 0.03, 0.0), rpy=(0.0, 0.0, 0.1))


RICH_GAINS = Gains(
    gamma=3.0, k_r=10.0, k_o=50.0, k_f=0.5, adaptation_robot=0.2, adaptation_load=2.0,
    null_space_gain=2.0,
)  # fmt: skip
RICH_WEIGHTING = rich_weighting()


def _rich_balance(system, q, pose, period, duration):
    """Theorem 1's mismatch ``max |V + int rho^T K rho - V(0)|`` (J) in rich conditions.

    A moving target (translation and rotation), the capped weighting on both sides of its
    cap (lambda != 0, then 0), a quadratic plus joint-limit cost with k_H = 2, a 10 N
    squeeze with K_f = 0.5, fast adaptation, wrong estimates. The dissipation is rebuilt
    from the recorded velocities, references, the weighting law and the gains
    (:mod:`coopadapt.analysis.independent`), V from the plant's truth.
    """
    log, controller = run_rich(system, q, pose, period=period, duration=duration, gains=RICH_GAINS)
    assert log.failure is None, log.failure
    t, rows = log.array("t"), list(system.task.rows)
    w, _ = independent.weighting_law(t, "capped", RICH_WEIGHTING.rate, RICH_WEIGHTING.w_max)
    s_r = log.array("qd") - log.array("v_r")
    s_o = log.array("xd")[:, rows] - log.array("v_o")
    dissipated = independent.cumulative_integral(
        t, independent.dissipation_rate(w, s_r, s_o, *controller.velocity_gains)
    )
    v = log.array("V")
    return float(np.max(np.abs(v + dissipated - v[0]))), v, dissipated


@pytest.mark.parametrize(
    ("name", "duration", "per_period"),
    [
        # measured mismatch / T: 0.894 J/s (planar, T = 2 ms), 1.03 J/s (Pandas); the bound
        # is 1.5 times that. The ratio at T and T/2 measured 2.05 on both.
        pytest.param("planar", 1.2, 1.35, id="planar"),
        pytest.param("pandas", 0.4, 1.55, id="pandas"),
    ],
)
def test_theorem1_balance_is_first_order_in_the_period_in_rich_conditions(
    name, duration, per_period
):
    """Theorem 1 holds to first order in T: the mismatch halves with the period.

    A bug in any term of the loop (lambda, w^2, grad H, the references, the regressors, the
    update laws, the plant) adds a mismatch that does not shrink with T: with the
    dissipated energy at 0.2 J, an error of 1e-3 of it breaks the ratio.
    """
    system, q, pose = two_planar_arms(4) if name == "planar" else two_pandas()
    coarse, v, dissipated = _rich_balance(system, q, pose, 2e-3, duration)
    fine, _, _ = _rich_balance(system, q, pose, 1e-3, duration)
    assert 1.8 < coarse / fine < 2.3, (coarse, fine)
    assert coarse < per_period * 2e-3, coarse
    # not a trivial balance: V moved and the estimates' term changed by much more
    assert dissipated[-1] > 50 * coarse
    assert abs(v[-1] - v[0]) > 50 * coarse


def test_corollary1_velocity_errors_decay_at_rate_lambda_with_exponential_weighting():
    system, q, pose = two_planar_arms(4)
    rate = 1.0
    log, controller = run_loop(
        system,
        q,
        pose,
        trajectory=Hold(_step_target(pose)),
        duration=3.0,
        period=1e-3,
        estimates=wrong_estimates(system),
        gains=PLANAR_GAINS,
        weighting=Weighting("exponential", rate),
    )
    assert log.failure is None
    gamma_r, gamma_o = controller.adaptation_weights
    truth_r = np.concatenate([r.parameters for r in system.robots])
    parameter_energy = 0.5 * (
        np.sum(gamma_r * (log.array("P_r_hat") - truth_r) ** 2, axis=1)
        + np.sum(gamma_o * (log.array("P_o_hat") - log.array("P_o_true")) ** 2, axis=1)
    )
    v = log.array("V")
    s_r = log.array("qd") - log.array("v_r")
    s_o = log.array("xd")[:, list(system.task.rows)] - log.array("v_o")
    claim = analysis.corollary1_rate(log.array("t"), v - parameter_energy, v, s_r, s_o, rate)
    assert claim.passed, claim.detail  # max kinetic part measured 0.010 V(0): V(0) is mostly P~
    # and ||s|| decays at least at lambda: fitted 1.6 lambda over the second half
    norms = np.sqrt(np.sum(s_r**2, axis=1) + np.sum(s_o**2, axis=1))
    t = log.array("t")
    assert analysis.decay_rate(t, norms, 1.5, 3.0) > 0.9 * rate


def test_with_exact_parameters_the_error_decays_at_rate_gamma():
    system, q, pose = two_planar_arms(4)
    gains = Gains(gamma=2.0, k_r=20.0, k_o=80.0, null_space_gain=0.0)
    log, _ = run_loop(
        system,
        q,
        pose,
        trajectory=Hold(_step_target(pose)),
        duration=2.5,
        period=1e-3,
        gains=gains,
        weighting=Weighting("constant"),
        variant="no_adaptation",
    )
    t, e = log.array("t"), np.linalg.norm(log.array("e"), axis=1)
    fitted = analysis.decay_rate(t, e, 1.0, 2.5)
    assert fitted == pytest.approx(2.0, rel=0.1)


def _constrained_minimiser(robot, target, cost, q_start):
    """q* of Eq. (27) by SLSQP: min H(q) subject to the grasp pose (task rows) = target."""
    data = robot.create_data()

    def constraint(qq):
        return robot.task.select(pose_error_world(target, robot.grasp_pose(data, qq)))

    res = minimize(
        cost.value,
        q_start,
        jac=cost.gradient,
        method="SLSQP",
        constraints=[{"type": "eq", "fun": constraint}],
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert res.success, res.message
    return res.x


def test_proposition5_posture_settles_at_the_constrained_minimiser_planar():
    """With exact parameters; with wrong ones the posture error is held by the null-space
    loop against the torque error in the self-motion directions until adaptation removes it
    (see the docs), which takes longer than this test runs."""
    system, q, pose = two_planar_arms(4)
    target = _step_target(pose)
    offsets = [np.array([0.3, -0.2, 0.1, 0.2]), np.array([-0.2, 0.3, -0.1, -0.2])]
    costs = [QuadraticCost(q[s] + d) for s, d in zip(system.slices, offsets, strict=True)]
    log, _ = run_loop(
        system,
        q,
        pose,
        trajectory=Hold(target),
        duration=5.0,
        period=2e-3,
        gains=PLANAR_GAINS,
        costs=costs,
        weighting=Weighting("constant"),
        variant="no_adaptation",
        record_lyapunov=False,
    )
    assert log.failure is None
    claim = analysis.proposition5_posture(log.array("null_grad"))
    assert claim.passed, claim.detail
    q_end = log.array("q")[-1]
    for robot, s, cost, grasp_target in zip(
        system.robots, system.slices, costs, system.grasp_targets(target), strict=True
    ):
        q_star = _constrained_minimiser(robot, grasp_target, cost, q_end[s])
        np.testing.assert_allclose(q_end[s], q_star, atol=1e-4)


def test_proposition5_ppp_robots_settle_at_the_closed_form_minimiser():
    system, q, pose = two_ppp_robots()
    target = pose * se3((0.1, -0.05, 0.0))
    q_c = [np.array([0.3, -0.2, 0.4]), np.array([-0.1, 0.2, 0.3])]
    costs = [QuadraticCost(c) for c in q_c]
    log, _ = run_loop(
        system,
        q,
        pose,
        trajectory=Hold(target),
        duration=4.0,
        period=2e-3,
        gains=Gains(gamma=3.0, k_r=30.0, k_o=60.0, null_space_gain=3.0),
        costs=costs,
        weighting=Weighting("constant"),
        variant="no_adaptation",
        record_lyapunov=False,
    )
    q_end = log.array("q")[-1]
    for robot, s, c, grasp_target in zip(
        system.robots, system.slices, q_c, system.grasp_targets(target), strict=True
    ):
        # K(q) = A q + b is linear: q* = q_c + A^T (A A^T)^-1 (x_d - b - A q_c)   (M_h = I)
        a = robot.grasp_jacobian(robot.create_data(), np.zeros(3))
        b = robot.grasp_pose(robot.create_data(), np.zeros(3)).translation[:2]
        q_star = c + a.T @ np.linalg.solve(a @ a.T, grasp_target.translation[:2] - b - a @ c)
        np.testing.assert_allclose(q_end[s], q_star, atol=1e-4)


def test_without_null_space_control_the_posture_does_not_settle_at_the_minimiser():
    system, q, pose = two_planar_arms(4)
    target = _step_target(pose)
    offsets = [np.array([0.3, -0.2, 0.1, 0.2]), np.array([-0.2, 0.3, -0.1, -0.2])]
    costs = [QuadraticCost(q[s] + d) for s, d in zip(system.slices, offsets, strict=True)]
    logs = {}
    for variant in ("no_adaptation", "no_null_space"):
        logs[variant], _ = run_loop(
            system,
            q,
            pose,
            trajectory=Hold(target),
            duration=2.0,
            period=2e-3,
            gains=PLANAR_GAINS,
            costs=costs,
            weighting=Weighting("constant"),
            variant=variant,
            record_lyapunov=False,
        )
    with_ns = logs["no_adaptation"].array("null_grad")[-1].max()
    without = logs["no_null_space"].array("null_grad")[-1].max()
    assert without > 100 * with_ns
    assert logs["no_null_space"].array("H")[-1].sum() > logs["no_adaptation"].array("H")[-1].sum()
    # both still track the load: the self-motion is invisible to the task
    for log in logs.values():
        assert np.linalg.norm(log.array("e")[-1]) < 1e-2


def _final_internal_force_error(system, q, pose, k_f, estimates, variant="adaptive"):
    gains = Gains(
        gamma=3.0,
        k_r=10.0,
        k_o=50.0,
        k_f=k_f,
        adaptation_robot=0.02,
        adaptation_load=0.5,
        null_space_gain=0.0,
    )
    log, _ = run_loop(
        system,
        q,
        pose,
        trajectory=Hold(_step_target(pose)),
        duration=2.0,
        period=1e-3,
        estimates=estimates,
        gains=gains,
        weighting=Weighting("constant"),
        internal_force=squeeze_wrenches(system, 10.0),
        variant=variant,
        record_lyapunov=False,
    )
    return log, analysis.theorem2_internal_force(*_plant_internal_forces(system, log))


def _plant_internal_forces(system, log):
    """F_I from the plant's own constraint wrenches and F_Id, both with an independent G."""
    k, rows = system.n_robots, list(system.task.rows)
    embedded = np.zeros((len(log), k, 6))
    embedded[:, :, rows] = log.array("F_e_true").reshape(len(log), k, len(rows))
    points = system.grasp_points.T
    pose = log.array("x")
    f_i = independent.internal_wrenches(embedded.reshape(len(log), 6 * k), pose, points, rows)
    f_id = independent.desired_internal_wrenches(squeeze_wrenches(system, 10.0), pose, points, rows)
    return f_i, f_id


@pytest.mark.parametrize("k_f", [0.0, 0.5])
def test_theorem2_internal_force_error_vanishes_with_exact_parameters(k_f):
    system, q, pose = two_planar_arms(4)
    log, claim = _final_internal_force_error(
        system, q, pose, k_f, true_estimates(system, box_load()), variant="no_adaptation"
    )
    assert log.failure is None
    assert claim.passed, claim.detail
    assert claim.figure < 1e-3  # N


def test_theorem2_residual_internal_force_error_falls_as_k_f_rises_with_wrong_parameters():
    """With wrong parameters e_f does not vanish (NOTES section 5); K_f shrinks the residual.

    The wrench is sampled under the torque of the previous period and the grasps are rigid,
    so the internal-force loop is ``e_f(k+1) = -K_f e_f(k) + d``: stable only for K_f < 1.
    K_f = 1 and 10, as the paper allows, oscillate or diverge at any sampling rate.
    """
    system, q, pose = two_planar_arms(4)
    residual = {}
    for k_f in (0.0, 0.5, 0.9):
        log, claim = _final_internal_force_error(system, q, pose, k_f, wrong_estimates(system))
        assert log.failure is None
        residual[k_f] = claim.figure
    assert residual[0.0] > residual[0.5] > residual[0.9]
    assert residual[0.9] < 0.7 * residual[0.0]
    assert residual[0.0] > 1e-3  # recorded, not hidden: the paper's e_f -> 0 fails here
    log, claim = _final_internal_force_error(system, q, pose, 10.0, wrong_estimates(system))
    assert log.failure is not None or claim.figure > 10 * residual[0.0]


def test_props_1_to_3_joints_velocities_and_torques_stay_bounded_over_60_s():
    system, q, pose = two_planar_arms(4)
    costs = [QuadraticCost(q[s]) for s in system.slices]
    trajectory = Circle(pose, radius=0.05, period=4.0, ramp=1.0)
    # softer velocity gains than PLANAR_GAINS: stable at a 5 ms control period
    gains = Gains(
        gamma=3.0,
        k_r=5.0,
        k_o=25.0,
        adaptation_robot=0.02,
        adaptation_load=0.5,
        null_space_gain=3.0,
    )
    log, _ = run_loop(
        system,
        q,
        pose,
        trajectory=trajectory,
        duration=60.0,
        period=5e-3,
        estimates=wrong_estimates(system),
        gains=gains,
        costs=costs,
        weighting=Weighting("capped", 0.5, 5.0),
        record_lyapunov=False,
    )
    assert log.failure is None
    t = log.array("t")
    first, second = (t > 15) & (t <= 37.5), t > 37.5
    for name in ("q", "qd", "tau"):
        x = np.abs(log.array(name))
        assert x[second].max() < 1.2 * x[first].max() + 1e-6, name
    e = np.linalg.norm(log.array("e"), axis=1)
    assert e[second].max() < 1.2 * e[first].max()  # no slow drift of the converged error
    assert e[second].max() < 1e-3


def test_controller_output_does_not_depend_on_the_true_parameters():
    """The controller uses kinematics and its estimates only: other inertias, same torque."""
    system, q, pose = two_pandas()
    heavier = [r.with_parameters(r.perturbed_parameters(0.5, seed=7)) for r in system.robots]
    other = CooperativeSystem(tuple(heavier), system.transform_grasp_to_load)
    plant = Plant(system, box_load())
    state = plant.initial_state(pose, q, np.array([0.05, 0.0, 0.02, 0.0, 0.1, 0.0]))
    meas = Sensors(plant).measure(state, np.zeros(system.nv))
    estimates = wrong_estimates(system)
    outs = [
        AdaptiveController(
            s,
            Waypoints((0.0, 1.0), (pose, _step_target(pose))),
            costs=[QuadraticCost(q[sl]) for sl in s.slices],
        ).compute(meas, estimates)
        for s in (system, other)
    ]
    np.testing.assert_allclose(outs[0].tau, outs[1].tau, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        outs[0].robot_parameter_rate, outs[1].robot_parameter_rate, rtol=1e-12, atol=1e-12
    )


@pytest.mark.parametrize("variant", ["no_adaptation", "computed_torque", "no_null_space"])
def test_baselines_run_through_the_same_loop(variant):
    system, q, pose = two_planar_arms(4)
    log, _ = run_loop(
        system,
        q,
        pose,
        trajectory=Hold(_step_target(pose)),
        duration=1.0,
        period=2e-3,
        estimates=wrong_estimates(system),
        gains=PLANAR_GAINS,
        costs=[QuadraticCost(q[s]) for s in system.slices],
        weighting=Weighting("constant"),
        variant=variant,
        record_lyapunov=False,
    )
    assert log.failure is None and len(log) == 501
    p_hat = log.array("P_o_hat")
    if variant != "no_null_space":
        np.testing.assert_array_equal(p_hat[0], p_hat[-1])  # estimates frozen
    else:
        assert not np.allclose(p_hat[0], p_hat[-1])
    assert np.linalg.norm(log.array("e")[-1]) < np.linalg.norm(log.array("e")[0])
