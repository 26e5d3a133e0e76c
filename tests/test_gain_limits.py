"""The sampled-loop gain limits: predicted before a run, against real runs on either side.

What could fail: the closed chain's inertia seen by the velocity loop (a wrong H or B moves
the predicted limit away from where the real loop diverges), the adaptation loop's coupling,
the delay bound, the warning and the divergence diagnosis. The measured thresholds (by
bisection, docs/experiments/gain_limits_table.py) are within 2 % of the predictions; the
runs here sit 10 % (velocity loop) and 25 % (adaptation loop) either side of them.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
import pytest

from coopadapt.analysis.gain_limits import adaptation_growth, delay_bound, gain_limits
from coopadapt.scenario import build, load_scenario
from coopadapt.scenario.loading import read_toml
from coopadapt.scenario.schema import ScenarioError
from coopadapt.sweep.spec import set_key

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _scenario(name: str, **keys) -> dict:
    path = SCENARIOS / f"{name}.toml"
    data = read_toml(path, lambda message: ScenarioError("(file)", message))
    for robot in data["robots"]:
        if robot["model"].endswith(".urdf") and not robot["model"].startswith("erd:"):
            robot["model"] = str(path.parent / robot["model"])
    for key, value in keys.items():
        set_key(data, key.replace("__", "."), value)
    return data


def _limit(built, key: str):
    return next(limit for limit in gain_limits(built) if limit.key == key)


@pytest.mark.parametrize(("name", "predicted"), [("planar_4r", 13.72), ("default", 28.45)])
def test_the_velocity_loop_limit_of_k_r_predicts_where_runs_diverge(name, predicted):
    built = build(load_scenario(_scenario(name)))
    limit = _limit(built, "controller.k_r").limit
    assert limit == pytest.approx(predicted, rel=1e-3)  # the figures of docs/gains.md
    outcomes = {}
    for factor in (0.9, 1.1):
        run = build(load_scenario(_scenario(name, controller__k_r=factor * limit,
                                            simulation__duration=0.5)))  # fmt: skip
        outcomes[factor] = run.run(record_lyapunov=False).failure
    assert outcomes[0.9] is None
    # measured: 1.1 x the limit diverges at 0.12 s (planar) and 0.17 s (Pandas); the
    # diagnosis names the gain, the limit and the control rate that fixes it
    assert outcomes[1.1] is not None
    assert "controller.k_r" in outcomes[1.1] and "simulation.control_rate" in outcomes[1.1]


def test_the_velocity_loop_limit_of_k_o_on_the_pandas():
    built = build(load_scenario(_scenario("default")))
    limit = _limit(built, "controller.k_o").limit
    assert limit == pytest.approx(108.4, rel=1e-3)  # measured threshold 107.4 to 108.6
    for factor, diverges in ((0.9, False), (1.1, True)):
        run = build(load_scenario(_scenario("default", controller__k_o=factor * limit,
                                            simulation__duration=0.5)))  # fmt: skip
        assert (run.run(record_lyapunov=False).failure is not None) is diverges


def _growth(kappa_factor: float) -> float:
    """Peak |s_r| after the first 10 ms over the step's own (analysis.adaptation_growth)."""
    return adaptation_growth(load_scenario(SCENARIOS / "planar_4r.toml"), kappa_factor)


def test_the_adaptation_loop_limit_predicts_the_onset_of_growth():
    # the coupled (nu, P~) map predicts w^2 Gamma^-1 = 2089 x the scenario's rates; exact
    # parameters at a held pose (a 1 mm step), rates at 0.8 and 1.25 of that. Past the onset
    # the real loop grows some 200-fold and is then caught by its nonlinearity and settles
    # again, so growth, not divergence, is measured: peak ratios 0.83 and 4.5e2 (1.1: 2.0e2).
    assert _growth(0.8) < 1.5
    assert _growth(1.25) > 20.0


def test_the_delay_bound_is_the_root_locus_of_the_delayed_loop():
    for delay in (0, 1, 2, 3):
        bound = delay_bound(delay)
        for a, inside in ((0.99 * bound, True), (1.01 * bound, False)):
            poly = np.zeros(delay + 2)  # z^(d+1) - z^d + a
            poly[0], poly[1], poly[-1] = 1.0, -1.0, a
            if delay == 0:
                poly = np.array([1.0, a - 1.0])
            assert bool(np.abs(np.roots(poly)).max() < 1.0) is inside
    assert delay_bound(0) == 2.0 and delay_bound(1) == pytest.approx(1.0)


def test_planar_4r_with_k_r_15_warns_once_with_the_fix(caplog):
    with caplog.at_level(logging.WARNING, logger="coopadapt.analysis.gain_limits"):
        built = build(load_scenario(_scenario("planar_4r", controller__k_r=15.0)))
    lines = [r.getMessage() for r in caplog.records if r.name.endswith("gain_limits")]
    assert lines == list(built.crossed_limits) and len(lines) == 1
    assert lines[0] == (
        "controller.k_r = 15 crosses its sampled-loop limit 13.7 at 500 Hz (the closed "
        "chain's velocity loop, T lambda_max(H^-1 B) < 2): raise simulation.control_rate to "
        "at least 650 Hz or lower controller.k_r below 13.7"
    )
    # the fix it names works: 650 Hz runs (a finer plant step alone would not)
    fixed = _scenario("planar_4r", controller__k_r=15.0, simulation__control_rate=650.0,
                      simulation__duration=0.4)  # fmt: skip
    assert build(load_scenario(fixed)).run(record_lyapunov=False).failure is None


def test_exponential_weighting_and_k_f_limits_are_named():
    built = build(load_scenario(_scenario("planar_4r", controller__k_f=1.2, controller__weighting={
        "kind": "exponential", "rate": 1.0})))  # fmt: skip
    crossed = " | ".join(built.crossed_limits)
    assert "controller.k_f = 1.2" in crossed and "below 1" in crossed
    # predicted onset 3.82 s; the sampled loop diverges at 4.13 s (docs/gains.md)
    assert "at t = 3.82 s" in crossed and 'kind = "capped" with w_max below 45.7' in crossed


SHIPPED = sorted(p.stem for p in SCENARIOS.glob("*.toml")) + sorted(
    f"faults/{p.stem}" for p in (SCENARIOS / "faults").glob("*.toml")
)


@pytest.mark.parametrize("name", SHIPPED)
def test_no_shipped_scenario_crosses_a_limit(name):
    built = build(load_scenario(_scenario(name)))
    assert built.crossed_limits == ()
    worst = max(limit.ratio for limit in gain_limits(built) if math.isfinite(limit.ratio))
    assert worst < 0.75  # the closest: planar_4r and payload_change, k_r at 0.73 of its limit
