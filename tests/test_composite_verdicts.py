"""The verdict rules for the composite law and the internal-force integral (analysis/).

Theorem 1 is judged on the composite law's extended balance, rebuilt from the recorded
prediction errors and R; Theorem 2 is a claim that should hold for a controller built to
settle the squeeze (the composite law, or K_i > 0), while the paper's own law keeps its
"known not to hold"; Corollary 1 reads the composite law's recorded parameter term.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import tomllib

import coopadapt as ca
from coopadapt.analysis import judge_claims

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _planar(**controller):
    """scenarios/planar_4r.toml for 2 s (two planar 4R arms, wrong estimates, 5 N squeeze)."""
    with open(SCENARIOS / "planar_4r.toml", "rb") as f:
        scenario = tomllib.load(f)
    scenario["simulation"]["duration"] = 2.0
    scenario["controller"].update(controller)
    return ca.simulate(copy.deepcopy(scenario), report=False)


def _rejudged(result, **conditions):
    """The run's verdicts with some of its recorded conditions replaced."""
    data = result.data.to_dict()
    cond = json.loads(data["attrs"]["conditions"])
    cond.update(conditions)
    data["attrs"]["conditions"] = json.dumps(cond)
    return judge_claims(data)


@pytest.fixture(scope="module")
def composite():
    return _planar(variant="composite")


def test_the_composite_law_is_judged_on_its_extended_balance(composite):
    """Measured: the extended balance closes to 0.011 J (tolerance 0.15 J); judged without
    its ``1/2 eps^T R eps`` term it misses by 1.12 J, so the rule must read the term."""
    claims = composite.summary["claims"]
    assert claims["theorem1"]["status"] == "holds", claims["theorem1"]
    cond = json.loads(composite.data["attrs"]["conditions"])
    assert cond["variant"] == "composite"
    assert cond["composite"]["bandwidth"] == 10.0
    assert len(cond["composite"]["prediction_weights"]) == 3 + 8  # load task rows, joints
    naive = _rejudged(composite, composite=None)["theorem1"]
    assert naive.status == "fails" and naive.figure > 5 * naive.tolerance, naive


def test_corollary1_reads_the_composite_laws_parameter_term(composite):
    """The capped weighting stays below w_max over the 2 s, so Corollary 1 applies: the
    kinetic part V - V_parameters stays below V(0) (measured 3.7e-4 J against 7.66 J)."""
    assert "V_parameters" in composite.data
    claim = composite.summary["claims"]["corollary1"]
    assert claim["status"] == "holds", claim
    v, parameters = composite["V"], composite["V_parameters"]
    assert np.all(parameters <= v + 1e-12) and parameters[0] > 0.9 * v[0]


def test_theorem2_holds_for_the_controllers_that_settle_the_squeeze_and_not_for_the_papers(
    composite,
):
    """Measured after 2 s: the paper's law ends at 0.119 of the squeeze (known not to hold,
    parameters wrong); the composite law at 8.4e-3 and the integral (K_i = 50 1/s) at 1.2e-3
    (both hold). Had the paper's run been a controller with an integral, the same figure
    would be a failure: the rule gives such a controller no excuse."""
    paper = _planar()
    assert paper.summary["claims"]["theorem2"]["status"] == "known_not_to_hold"
    assert _rejudged(paper, k_i=[50.0] * 6)["theorem2"].status == "fails"
    assert composite.summary["claims"]["theorem2"]["status"] == "holds"
    integral = _planar(k_i=50.0)
    assert integral.summary["claims"]["theorem2"]["status"] == "holds"
    assert integral.summary["claims"]["theorem1"]["status"] == "holds"


def _scenario(**controller) -> dict:
    with open(SCENARIOS / "default_composite.toml", "rb") as f:
        scenario = tomllib.load(f)
    scenario["controller"].update(controller)
    return scenario


@pytest.mark.parametrize(
    ("controller", "key", "fragment"),
    [
        pytest.param(
            {"variant": "adaptive", "composite": {"bandwidth": 5.0}},
            "controller.composite",
            'applies to variant = "composite"',
            id="table-unused",
        ),
        pytest.param(
            {"adaptation_load": 0.0},
            "controller.adaptation_load",
            "positive adaptation rates",
            id="zero-rate",
        ),
        pytest.param({"robust": {"sigma": 0.1}}, "controller.robust", "no sigma", id="sigma"),
        pytest.param({"k_i": -1.0}, "controller.k_i", "at least 0", id="negative-k-i"),
        pytest.param(
            {"composite": {"bandwidth": 0.0}},
            "controller.composite.bandwidth",
            "greater than 0",
            id="zero-bandwidth",
        ),
        pytest.param(
            {"composite": {"robot_gains": 1.0}},
            "controller.composite.robot_gains",
            "",
            id="unknown-key",
        ),
    ],
)
def test_the_composite_and_integral_keys_refuse_bad_values(controller, key, fragment):
    with pytest.raises(ca.ScenarioError) as err:
        ca.load_scenario(_scenario(**controller))
    assert err.value.path == key, str(err.value)
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_the_composite_table_with_its_defaults_loads_under_any_variant():
    """A resolved scenario.toml writes every table with its defaults: that must load back."""
    ca.load_scenario(_scenario(variant="adaptive", composite={}))
    resolved = ca.load_scenario(_scenario()).resolved()
    assert resolved["controller"]["composite"]["load_moment_gain"] == 100.0
    ca.load_scenario(resolved)
