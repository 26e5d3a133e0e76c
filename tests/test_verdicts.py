"""The verdict model: which claims apply to a run, and what ``coopadapt verify`` says and exits.

A user gates on ``verify``: it must pass every shipped scenario (the slow test runs all of them),
fail a deliberately broken controller, tell "not applicable" (with the violated assumption)
from "known not to hold" (with the doc section) from "fails", and read all of it from
trajectory.h5 alone.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import tomllib
from click.testing import CliRunner

from coopadapt import simulate
from coopadapt.analysis import STATUSES, judge_claims, read_conditions
from coopadapt.cli.run import _summary_table
from coopadapt.cli.verify import verify
from coopadapt.control.adaptive import AdaptiveController
from coopadapt.results import summarize

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "scenarios").glob("*.toml")) + sorted(
    (ROOT / "scenarios" / "faults").glob("*.toml")
)


def _scenario(name: str, duration: float, **changes) -> dict:
    scenario = tomllib.loads((ROOT / "scenarios" / name).read_text())
    scenario["simulation"]["duration"] = duration
    scenario["outputs"] = {"report": False}
    for key, value in changes.items():
        scenario[key] = value
    return scenario


def _exact(scenario: dict) -> dict:
    """The same scenario with the controller's estimates equal to the truth."""
    for robot in scenario["robots"]:
        robot["parameter_error"] = 0.0
    truth = {k: v for k, v in scenario["load"].items() if k not in ("estimate", "change", "pose")}
    scenario["load"]["estimate"] = truth
    return scenario


@pytest.fixture(scope="module")
def planar_run():
    """Two planar 4R arms on a circle, 1.5 s, wrong parameters: the data and the summary."""
    return simulate(_scenario("planar_4r.toml", 1.5))


def _verify(folder, *args):
    return CliRunner().invoke(verify, [str(folder), *args])


def test_claims_follow_the_summary_contract(planar_run):
    for claim in planar_run.summary["claims"].values():
        assert set(claim) == {"status", "passed", "figure", "tolerance", "detail", "reason", "doc"}
        assert claim["status"] in STATUSES
        assert claim["passed"] == {"holds": True, "fails": False}.get(claim["status"])
        if claim["status"] in ("known_not_to_hold", "not_applicable"):
            assert claim["reason"] and claim["doc"]
    theorem2 = planar_run.summary["claims"]["theorem2"]
    assert theorem2["status"] == "known_not_to_hold"
    assert theorem2["doc"] == "docs/findings.md#theorem-2-holds-with-exact-parameters-only"


def test_conditions_are_written_into_the_file_from_the_objects_that_ran(planar_run):
    cond = read_conditions(planar_run.data)
    assert cond["weighting"] == {"kind": "capped", "rate": 0.5, "w_max": 5.0}
    assert cond["task_rows"] == [0, 1, 5] and len(cond["k_r"]) == 8
    assert cond["k_f"] == [0.5] * 6 and np.linalg.norm(cond["internal_force_load"]) > 0
    assert cond["costs"] == ["quadratic", "quadratic"]
    assert cond["sensors"]["delay"] == 0 and cond["faults"]["torque_limits"] is None


def test_internal_force_is_judged_on_the_plants_wrenches_not_the_controllers(planar_run):
    data = planar_run.data.to_dict()
    data["F_I"][:] = data["F_I_des"]  # a controller that reports what it wants to see
    assert judge_claims(data)["theorem2"].figure == planar_run.claims["theorem2"].figure
    data["F_e_true"][-1] += 3.0  # the plant's truth moves the verdict
    assert judge_claims(data)["theorem2"].figure != planar_run.claims["theorem2"].figure


def test_the_balance_is_judged_on_the_recorded_references_not_the_controllers_s(planar_run):
    data = planar_run.data.to_dict()
    data["s_r"][:] = 0.0
    data["V_balance"][:] = data["V"][0]  # the loop's own bookkeeping, ignored
    assert judge_claims(data)["theorem1"].figure == planar_run.claims["theorem1"].figure
    data["v_r"][200:] += 0.05  # references the robots did not follow (rad/s): 1 J unaccounted
    assert judge_claims(data)["theorem1"].status == "fails"


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        pytest.param({"faults": {"viscous_friction": 0.5}}, "friction", id="friction"),
        pytest.param({"faults": {"external_wrench": [1, 0, 0, 0, 0, 0]}}, "external", id="wrench"),
        pytest.param({"sensors": {"delay": 1}}, "delay", id="delay"),
        pytest.param({"sensors": {"wrench_std": 0.5}}, "noise", id="noise"),
        pytest.param({"robust": {"sigma": 0.1}}, "robust", id="sigma"),
        pytest.param({"variant": "computed_torque"}, "computed-torque", id="baseline"),
    ],
)
def test_a_violated_assumption_makes_the_claims_not_applicable(planar_run, edit, words):
    data = planar_run.data.to_dict()
    cond = read_conditions(data)
    for key, value in edit.items():
        if isinstance(value, dict):
            cond[key].update(value)
        else:
            cond[key] = value
    data["attrs"]["conditions"] = json.dumps(cond)
    claims = judge_claims(data)
    for name in ("theorem1", "theorem2"):
        assert claims[name].status == "not_applicable", name
        assert words in claims[name].reason
    literal = judge_claims(data, literal=True)
    assert literal["theorem1"].status == "holds" and literal["theorem2"].status == "fails"


def test_torque_limits_count_only_where_they_clipped(planar_run):
    data = planar_run.data.to_dict()
    cond = read_conditions(data)
    cond["faults"]["torque_limits"] = [100.0] * 8
    data["attrs"]["conditions"] = json.dumps(cond)
    assert judge_claims(data)["theorem1"].status == "holds"  # limits set, never reached
    limit = 0.8 * np.abs(data["tau"]).max()
    data["tau_applied"] = np.clip(data["tau"], -limit, limit)
    cond["faults"]["torque_limits"] = [limit] * 8
    data["attrs"]["conditions"] = json.dumps(cond)
    claim = judge_claims(data)["theorem1"]
    assert claim.status == "not_applicable" and "clipped" in claim.reason
    summary = summarize(data)
    assert summary["peak_torque_applied"] == pytest.approx(limit)
    assert summary["peak_torque_commanded"] > summary["peak_torque_applied"]
    assert "commanded / applied" in _summary_table(summary)


def test_without_a_redundant_robot_proposition5_is_not_applicable_never_a_pass(planar_run):
    data = planar_run.data.to_dict()
    data["x_des"][:] = data["x_des"][-1]  # held still: only the redundancy is missing
    data["attrs"]["n_i"] = [3, 3]
    claim = judge_claims(data)["proposition5"]
    assert claim.status == "not_applicable" and "redundant" in claim.reason
    data["attrs"]["n_i"] = [4, 4]
    assert judge_claims(data)["proposition5"].status != "not_applicable"


def test_an_older_file_without_conditions_is_still_judged(planar_run):
    data = planar_run.data.to_dict()
    for name in ("F_e_true", "v_r", "v_o"):
        del data[name]
    del data["attrs"]["conditions"]
    claims = judge_claims(data)
    assert claims["theorem1"].status == "holds"
    assert claims["theorem2"].figure == pytest.approx(planar_run.claims["theorem2"].figure)


def test_exact_parameters_pass_theorem1_through_the_sampling_budget():
    """V is then the sampling error itself: 2e-2 of max V would call it a failure."""
    result = simulate(_exact(_scenario("planar_4r.toml", 2.0)))
    claim = result.claims["theorem1"]
    assert claim.status == "holds", claim.detail
    assert claim.figure > 0.02 * result.data["V"].max()  # measured 8.5 max V at 3 s
    assert result.claims["theorem2"].status == "holds"  # measured 4.5e-4 of the 7 N squeeze
    assert "V rose" in claim.detail


def test_verify_exits_0_on_a_good_run_and_1_on_a_broken_controller(tmp_path, monkeypatch):
    """A sign-flipped adaptation law (the controller's only change) must not verify."""
    scenario = _scenario("figure1_ppp.toml", 3.0)
    good = tmp_path / "good"
    simulate(scenario, good)
    result = _verify(good)
    assert result.exit_code == 0, result.output
    original = AdaptiveController.compute

    def flipped(self, meas, state):
        out = original(self, meas, state)
        return out._replace(
            robot_parameter_rate=-out.robot_parameter_rate,
            load_parameter_rate=-out.load_parameter_rate,
        )

    monkeypatch.setattr(AdaptiveController, "compute", flipped)
    broken = tmp_path / "broken"
    simulate(scenario, broken)
    result = _verify(broken)
    assert result.exit_code == 1, result.output
    assert "theorem1      FAILS" in result.output  # measured 1.8 max V against 2e-2


def test_verify_says_when_a_run_is_partial_and_when_there_is_nothing(tmp_path, planar_run):
    folder = tmp_path / "run"
    simulate(_scenario("planar_4r.toml", 0.5), folder)
    with h5py.File(folder / "trajectory.h5", "a") as f:
        f.attrs["complete"] = False
        f.attrs["failure"] = "simulation diverged at t = 0.5 s: test"
    result = _verify(folder)
    assert "partial run (simulation diverged at t = 0.5 s: test): 251 samples up to t = 0.5 s" in (
        result.output
    )
    assert result.exit_code == 3  # diverged, and no claim failed
    empty = tmp_path / "empty"
    empty.mkdir()
    with h5py.File(empty / "trajectory.h5", "w") as f:
        f.attrs["complete"] = False
    result = _verify(empty)
    assert result.exit_code == 2 and "no samples" in result.output


def test_literal_mode_judges_the_papers_claims_as_stated(tmp_path):
    folder = tmp_path / "run"
    simulate(_scenario("planar_4r.toml", 1.0), folder)
    assert _verify(folder).exit_code == 0
    result = _verify(folder, "--literal")
    assert result.exit_code == 1 and "theorem2      FAILS" in result.output


@pytest.mark.slow
@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_scenario_verifies_cleanly(tmp_path, path):
    scenario = tomllib.loads(path.read_text())
    scenario["outputs"] = {"report": False}
    simulate(scenario, tmp_path)
    result = _verify(tmp_path)
    assert result.exit_code == 0, result.output
