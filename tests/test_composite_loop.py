"""The composite law and the internal-force integral in the closed loop: the claims they make.

Theorem 1's extended balance ``V + int(rho^T K rho + 1/2 eps^T R eps) = V(0)`` to first
order in the period, the prediction exact to first order with the plant's true parameters,
the integral's sampled stability bound, and that with both off the paper's law is unchanged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from coopadapt.analysis import independent
from coopadapt.control import Composite, Gains, Weighting
from coopadapt.spatial import se3
from coopadapt.trajectory import Waypoints
from systems import (
    rich_weighting,
    run_loop,
    run_rich,
    squeeze_wrenches,
    two_pandas,
    two_planar_arms,
    wrong_estimates,
)

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
RICH_GAINS = Gains(
    gamma=3.0,
    k_r=10.0,
    k_o=50.0,
    k_f=0.5,
    adaptation_robot=0.2,
    adaptation_load=2.0,
    null_space_gain=2.0,
    k_i=40.0,
)
RICH_WEIGHTING = rich_weighting()
RICH_COMPOSITE = Composite(
    bandwidth=15.0, load_force_gain=0.3, load_moment_gain=30.0, robot_gain=3.0
)


def _rich_composite_balance(system, q, pose, period, duration):
    """The extended balance's mismatch (J) in rich conditions, and V and both integrals.

    As the paper's rich-condition test (tests/test_controller.py) with the composite law and
    an internal-force integral: the dissipation is rebuilt from the recorded velocities,
    references and prediction errors with the weighting law, the gains and R.
    """
    log, controller = run_rich(
        system, q, pose, period=period, duration=duration, gains=RICH_GAINS,
        composite=RICH_COMPOSITE,
    )  # fmt: skip
    assert log.failure is None, log.failure
    t, rows = log.array("t"), list(system.task.rows)
    w, _ = independent.weighting_law(t, "capped", RICH_WEIGHTING.rate, RICH_WEIGHTING.w_max)
    s_r = log.array("qd") - log.array("v_r")
    s_o = log.array("xd")[:, rows] - log.array("v_o")
    tracking = independent.cumulative_integral(
        t, independent.dissipation_rate(w, s_r, s_o, *controller.velocity_gains)
    )
    prediction = independent.cumulative_integral(
        t, independent.prediction_dissipation_rate(log.array("eps"), controller.prediction_weights)
    )
    v = log.array("V")
    # the loop's own V_balance (what a folder records) is the same sum: measured 2e-15 J apart
    np.testing.assert_allclose(log.array("V_balance"), v + tracking + prediction, atol=1e-9)
    return float(np.max(np.abs(v + tracking + prediction - v[0]))), v, tracking, prediction


@pytest.mark.parametrize(
    ("name", "duration", "period", "per_period"),
    [
        # measured: mismatch / T = 7.3 J/s (planar, T = 2 ms) and 9.0 J/s (Pandas, T = 1 ms);
        # the bound is 1.5 times that. The ratio at T and T/2 measured 2.03 and 2.15 (the
        # Pandas' 2.28 at 2 ms falls to 2.15, 2.08 at 1 and 0.5 ms: a second-order part).
        pytest.param("planar", 1.2, 2e-3, 11.0, id="planar"),
        pytest.param("pandas", 0.4, 1e-3, 13.5, id="pandas"),
    ],
)
def test_extended_balance_is_first_order_in_the_period(name, duration, period, per_period):
    """Theorem 1 for the composite law: V + int(rho^T K rho + 1/2 eps^T R eps) = V(0) + O(T).

    A wrong prediction term (its sign, its R, the filter's state, the information's step)
    leaves a mismatch of the order of the prediction's dissipation (0.56 J here), which does
    not shrink with T; so does a wrong 1/2 (the least-squares gain's growth).
    """
    system, q, pose = two_planar_arms(4) if name == "planar" else two_pandas()
    coarse, v, tracking, prediction = _rich_composite_balance(system, q, pose, period, duration)
    fine, *_ = _rich_composite_balance(system, q, pose, 0.5 * period, duration)
    assert 1.8 < coarse / fine < 2.3, (coarse, fine)
    assert coarse < per_period * period, coarse
    # not a trivial balance: the prediction term dissipated much more than the mismatch
    assert prediction[-1] > 25 * coarse, (prediction[-1], coarse)
    assert tracking[-1] > 2 * coarse and abs(v[-1] - v[0]) > 25 * coarse


def _prediction_error_with_true_parameters(system, q, pose, period, duration):
    """Largest |eps| per block (load rows, joints) of a run with the true parameters."""
    log, controller = run_rich(
        system, q, pose, period=period, duration=duration, gains=RICH_GAINS, wrong=False,
        costs=False, composite=RICH_COMPOSITE,
    )  # fmt: skip
    assert log.failure is None, log.failure
    eps, m = log.array("eps"), system.task.dim
    return np.abs(eps[:, :m]).max(), np.abs(eps[:, m:]).max(), log


@pytest.mark.parametrize(
    ("name", "load_bound", "robot_bound"),
    [
        # measured at T = 2 ms: 0.031 N and 0.0097 N m (planar, wrenches up to 15 N and torques
        # to 38 N m), 0.042 N and 0.020 N m (Pandas); ratios at T and T/2 2.00 to 2.04. The
        # bounds are 1.5 times the figures. Pairing the wrench with the new torque instead of
        # the held one measured 0.099 N m on the planar arms (ratio 2.02: only the size shows).
        pytest.param("planar", 0.047, 0.0145, id="planar"),
        pytest.param("pandas", 0.064, 0.030, id="pandas"),
    ],
)
def test_prediction_is_exact_to_first_order_with_the_true_parameters(name, load_bound, robot_bound):
    """With the true parameters eps = W P - y is the filters' sampling error only: O(T).

    It checks the prediction equations against the plant itself: the sensors' wrench (read
    under the torque held over the period before), the torque the controller held, the
    momentum-form regressors and the filters. A regressor's wrong term leaves an error that
    does not halve with T; the wrong torque, one ten times the size.
    """
    system, q, pose = two_planar_arms(4) if name == "planar" else two_pandas()
    load_c, robot_c, _ = _prediction_error_with_true_parameters(system, q, pose, 2e-3, 0.4)
    load_f, robot_f, _ = _prediction_error_with_true_parameters(system, q, pose, 1e-3, 0.4)
    assert 1.8 < load_c / load_f < 2.2, (load_c, load_f)
    assert 1.8 < robot_c / robot_f < 2.2, (robot_c, robot_f)
    assert load_c < load_bound and robot_c < robot_bound, (load_c, robot_c)


def _internal_force_errors(k_i, k_f, duration, period=2e-3):
    """||e_f|| over a run of the paper's law with wrong parameters and a 10 N squeeze."""
    system, q, pose = two_planar_arms(4)
    target = pose * se3((0.05, 0.03, 0.0), rpy=(0.0, 0.0, 0.1))
    gains = Gains(
        gamma=3.0,
        k_r=10.0,
        k_o=50.0,
        k_f=k_f,
        adaptation_robot=0.02,
        adaptation_load=0.5,
        null_space_gain=3.0,
        k_i=k_i,
    )
    log, _ = run_loop(
        system,
        q,
        pose,
        trajectory=Waypoints((0.0, 1.0), (pose, target)),
        duration=duration,
        period=period,
        estimates=wrong_estimates(system),
        gains=gains,
        weighting=Weighting("capped", 0.5, 10.0),
        internal_force=squeeze_wrenches(system, 10.0),
    )
    squeeze = np.linalg.norm(log.array("F_I_des")[-1]) if log.rows else float("nan")
    errors = np.linalg.norm(log.array("F_I_des") - log.array("F_I"), axis=1)
    return errors, squeeze, log


def test_the_integral_settles_the_squeeze_with_wrong_parameters():
    """Theorem 2 for the extended controller: with K_i the squeeze settles, parameters wrong.

    Two planar 4R arms, 10 N squeeze (14.1 N over both grasps), the target moving for 1 s,
    2 s: without the integral e_f ends at 0.85 N (6.0 % of the squeeze); with K_i = 50 1/s
    it stays below 0.064 N (0.45 %) over the second half and ends at 0.024 N, the lag of the
    integral behind a disturbance that drifts while the estimates adapt.
    """
    without, squeeze, _ = _internal_force_errors(0.0, 0.5, 2.0)
    with_integral, _, _ = _internal_force_errors(50.0, 0.5, 2.0)
    half = with_integral.size // 2
    assert with_integral[half:].max() < 1e-2 * squeeze, with_integral[half:].max()
    assert with_integral[-1] < 0.1 * without[-1], (with_integral[-1], without[-1])


@pytest.mark.parametrize(
    ("fraction", "stable"),
    [pytest.param(0.9, True, id="below-the-bound"), pytest.param(1.1, False, id="above")],
)
def test_the_integral_gain_bound_is_the_sampled_loops(fraction, stable, caplog):
    """K_i T < 1 + K_f (control/internal_force.py), 10 % either side of it, with K_f = 0.5.

    Measured over 0.4 s: at 0.9 of the bound e_f falls from 15 N to 5.7e-3 N; at 1.1 the
    run diverges at t = 0.33 s (the roots of s^2 - 0.5 s + 1.15 have modulus 1.07).
    """
    period, k_f = 2e-3, 0.5
    errors, _, log = _internal_force_errors(fraction * (1.0 + k_f) / period, k_f, 0.4, period)
    warned = "beyond the sampled-loop limit" in caplog.text
    if stable:
        assert log.failure is None and errors[-1] < 0.1 and not warned, (log.failure, errors[-1])
    else:
        assert log.failure is not None and "diverged" in log.failure and warned


# Sums of |x| over the first 0.5 s (251 samples) of scenarios/default.toml, measured on main
# before the composite law and the integral existed (commit 2f53678), where every dataset
# was also bit-for-bit identical (SHA-256 of the arrays). The relative tolerance, 1e-13,
# allows for a CPU-dependent BLAS kernel; a change of the law moves them by 1e-6 and more.
PAPERS_LAW_SUMS = {
    "tau": 27725.136410770152,
    "P_r_hat": 10705.26593114826,
    "P_o_hat": 284.09524191343814,
    "V": 4609.988576803884,
    "V_balance": 4655.601873599839,
    "F_e": 13186.861404557305,
    "q": 2623.8575833380764,
}


def test_with_the_new_options_off_the_papers_law_is_unchanged():
    from coopadapt.scenario.build import build
    from coopadapt.scenario.loading import load_scenario

    scenario = load_scenario(SCENARIOS / "default.toml")
    simulation = scenario.simulation.model_copy(update={"duration": 0.5})
    log = build(scenario.model_copy(update={"simulation": simulation})).run()
    assert log.failure is None and len(log) == 251
    assert "eps" not in log.rows[0] and "V_parameters" not in log.rows[0]
    sums = {name: float(np.abs(log.array(name)).sum()) for name in PAPERS_LAW_SUMS}
    assert sums == pytest.approx(PAPERS_LAW_SUMS, rel=1e-13, abs=0.0)
