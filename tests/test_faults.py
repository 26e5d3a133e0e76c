"""Faults beyond the paper and the robust-adaptation remedies."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import coopadapt as ca
from coopadapt.control.robust import box_bounds, project_physical

ROOT = Path(__file__).resolve().parents[1]
FAULTS = ROOT / "scenarios" / "faults"
# documented in docs/faults.md: the mean tracking error over the second half of each
# fault scenario, with its remedy on, stays below this (m, rad)
ERROR_BOUND = 1e-2


def _scenario(path, **simulation):
    scenario = ca.load_scenario(path)
    if simulation:
        scenario = scenario.model_copy(
            update={"simulation": scenario.simulation.model_copy(update=simulation)}
        )
    return scenario


@pytest.mark.parametrize("name", sorted(p.stem for p in FAULTS.glob("*.toml")))
def test_each_fault_scenario_runs_to_the_end_with_its_remedy(name):
    result = ca.simulate(_scenario(FAULTS / f"{name}.toml", duration=4.0))
    assert result.failure is None, result.failure
    assert result.summary["mean_error_second_half"] < ERROR_BOUND
    assert result.summary["max_grasp_residual"] < 1e-9


def test_payload_change_estimates_move_and_the_error_recovers():
    result = ca.simulate(FAULTS / "payload.toml")
    t, mass_hat = result["t"], result["P_o_hat"][:, 0]
    e = np.linalg.norm(result["e"], axis=1)
    change = 3.0
    before = (t > change - 1.0) & (t < change)
    assert result["P_o_true"][-1, 0] == pytest.approx(2.0)
    assert mass_hat[-1] > mass_hat[before].mean() + 0.3  # the estimate moved to the new mass
    recovered = t > change + 2.0  # documented recovery time: 2 s
    assert e[recovered].max() < 2.0 * e[before].max()
    assert e[(t > change) & (t < change + 1.0)].max() > e[before].max()  # it was disturbed


def test_torque_limits_are_never_exceeded_in_the_plant():
    scenario = _scenario(FAULTS / "torque_limits.toml", duration=3.0)  # clipping from 2.09 s
    result = ca.simulate(scenario)
    limits = scenario.faults.torque_limit_scale * np.concatenate(
        [r.effort_limits for r in ca.scenario.build(scenario).system.robots]
    )
    assert np.all(np.abs(result["tau_applied"]) <= limits + 1e-12)
    assert np.any(np.abs(result["tau"]) > limits)  # the limits were active


def test_all_faults_and_remedies_off_equal_the_plain_controller_exactly():
    plain = _scenario(ROOT / "scenarios" / "planar_4r.toml", duration=0.3).resolved()
    explicit = {
        **plain,
        "faults": {
            "measurement_delay": 0,
            "torque_limits": False,
            "viscous_friction": 0.0,
            "coulomb_friction": 0.0,
            "external_wrench": [0.0] * 6,
        },
        "sensors": {"joint_velocity_std": 0.0, "wrench_std": 0.0},
    }
    explicit["controller"] = {
        **plain["controller"],
        "robust": {"projection": "none", "sigma": 0.0, "dead_zone": 0.0},
    }
    plain.pop("faults", None)
    plain["controller"].pop("robust", None)
    a, b = ca.simulate(plain), ca.simulate(explicit)
    for name in ("q", "qd", "tau", "P_r_hat", "P_o_hat", "F_e"):
        np.testing.assert_array_equal(a[name], b[name])


def test_physical_projection_makes_inertias_consistent_and_keeps_consistent_ones():
    panda = ca.load_robot("panda")
    good = panda.parameters
    np.testing.assert_allclose(project_physical(good), good, atol=1e-12)
    bad = good.copy()
    bad[4] = -1.0  # I_xx of body 1 made impossible
    bad[10] = -0.5  # mass of body 2 negative
    fixed = project_physical(bad).reshape(-1, 10)
    assert fixed[1, 0] > 0.0
    for body in fixed:
        inertia = ca.RigidLoad.from_parameters(body).inertia_com
        assert np.linalg.eigvalsh(inertia).min() >= -1e-9


def test_box_bounds_contain_the_reference_and_scale_with_the_margin():
    ref = ca.RigidLoad.box(1.0, (0.2, 0.1, 0.1)).parameters
    lo, hi = box_bounds(ref, 0.5)
    assert np.all(lo < ref) and np.all(ref < hi)
    lo2, hi2 = box_bounds(ref, 1.0)
    np.testing.assert_allclose(hi2 - ref, 2.0 * (hi - ref))


def test_two_period_delay_destabilises_the_stiff_loop():
    """Documented in docs/findings.md: the remedy for delay is a lower gain, not adaptation."""
    scenario = ca.load_scenario(FAULTS / "delay.toml").resolved()
    scenario["faults"]["measurement_delay"] = 2
    scenario["controller"].update(k_r=10.0, k_o=50.0)
    scenario["simulation"]["duration"] = 0.5
    result = ca.simulate(scenario)
    assert result.failure is not None and "diverged" in result.failure
