"""What the composite law identifies on the shipped scenarios, and what it cannot.

The figures of docs/identification.md (``python docs/experiments/identification.py``),
each measured on the code as it is, with the tolerance the issue asks for or, where the
claim is a "not", a margin below what was measured.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import coopadapt as ca

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _reduction(result) -> np.ndarray:
    """Each load parameter's |error| at the end over its |error| at the start (NaN: exact)."""
    p_o, truth = result["P_o_hat"], result["P_o_true"][0]
    start, end = np.abs(p_o[0] - truth), np.abs(p_o[-1] - truth)
    return end / np.where(start > 0.0, start, np.nan)


def _squeeze_error(result) -> float:
    """The final ||F_Id - F_I|| over ||F_Id||, from the plant's own wrenches (the verdict's)."""
    return result.summary["claims"]["theorem2"]["figure"]


@pytest.fixture(scope="module")
def default_composite():
    return ca.simulate(SCENARIOS / "default_composite.toml", report=False)


def test_the_default_scenario_identifies_the_load_mass_and_settles_the_squeeze(default_composite):
    """scenarios/default_composite.toml (the default run, composite law), 10 s.

    Measured: the mass ends 0.10 % below the truth (the paper's law: 44 % below); e_f at
    1.6e-3 of the squeeze (the paper's law: 0.21). Theorem 1 (the extended balance: 0.042 J
    against 0.37 J) and Theorem 2 hold with wrong initial parameters.
    """
    result = default_composite
    assert result.failure is None
    mass, truth = result["P_o_hat"][-1, 0], result["P_o_true"][0, 0]
    assert abs(mass - truth) < 0.02 * truth, mass
    assert _squeeze_error(result) < 0.01
    claims = result.summary["claims"]
    assert claims["theorem1"]["status"] == "holds", claims["theorem1"]
    assert "eps^T R eps" in claims["theorem1"]["detail"]
    assert claims["theorem2"]["status"] == "holds", claims["theorem2"]


def test_the_default_path_does_not_identify_what_it_does_not_excite(default_composite):
    """The default path lifts and yaws the box: m and m c_x converge (1.7e-3 and 9.1e-5 of
    their errors at the start remain); m c_z and the inertias keep 0.56 to 1.0 of theirs."""
    reduction = _reduction(default_composite)
    assert reduction[0] < 1e-2 and reduction[1] < 1e-2, reduction
    assert np.all(reduction[[3, 4, 6, 9]] > 0.3), reduction


@pytest.mark.parametrize(
    ("file", "worst"),
    [
        # measured: every ratio at most 0.084 (I_yz; the rest 0.053 and below), mass -0.11 %
        pytest.param("default_composite_excited.toml", 0.084, id="two-pandas"),
        # measured: at most 0.026 (I_xz), mass -0.21 %
        pytest.param("three_arms_plate_composite_excited.toml", 0.026, id="three-arm-plate"),
    ],
)
def test_a_path_that_turns_the_load_identifies_every_load_parameter(file, worst):
    """Every load parameter's error falls at least tenfold, the mass within 2 %.

    The tolerance is the issue's own (10x, 2 %); the measured worst ratio is in the id. What
    limits it is the prediction's sampling error (about 1 % of the inertial wrench at 500
    Hz; docs/identification.md), not the excitation (lambda_min 230 and 110).
    """
    result = ca.simulate(SCENARIOS / file, report=False)
    assert result.failure is None
    reduction = _reduction(result)
    assert not np.any(np.isnan(reduction)), "every parameter starts wrong"
    assert np.all(reduction < 0.1), reduction
    assert reduction.max() == pytest.approx(worst, rel=0.05), reduction
    mass, truth = result["P_o_hat"][-1, 0], result["P_o_true"][0, 0]
    assert abs(mass - truth) < 0.02 * truth
    assert _squeeze_error(result) < 0.01
    assert result.summary["claims"]["theorem1"]["status"] == "holds"


def test_a_held_pose_identifies_the_static_parameters_only():
    """At a held pose only gravity excites: m and the horizontal first moments (the weight
    and its moment) converge; m c_z (along gravity) and the inertias cannot.

    Measured over 3 s of scenarios/default_composite.toml with its path held: m keeps
    6.8e-3 of its error and m c_x 5.7e-5 (m c_y starts exact); m c_z keeps 0.99 and the
    inertias 0.55 to 1.0.
    """
    scenario = ca.load_scenario(SCENARIOS / "default_composite.toml")
    scenario = scenario.model_copy(
        update={
            "trajectory": scenario.trajectory.model_copy(update={"kind": "hold"}),
            "simulation": scenario.simulation.model_copy(update={"duration": 3.0}),
        }
    )
    result = ca.simulate(scenario, report=False)
    reduction = _reduction(result)
    assert reduction[0] < 2e-2 and reduction[1] < 2e-2, reduction
    assert reduction[3] > 0.9 and np.all(reduction[[4, 6, 7, 9]] > 0.3), reduction
