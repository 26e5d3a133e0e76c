"""Every arm of example-robot-data holds a load in the standard cooperative scenario, or is
refused up front in one line (issue 13); the cases are in tests/arms.py."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

import coopadapt as ca
from arms import ARM_CASES, DURATION
from notices import NoticeLog

SWEEPS = Path(__file__).resolve().parents[1] / "scenarios" / "sweeps"

# Measured (0.3 s runs, 2 cm lift, wrong estimates; python docs/experiments/every_arm_table.py):
# grasp residual at most 1.1e-13 m, rad; final tracking error 0.0098 (two Pandas) to
# 0.062 m, rad (both PR2 arms: 41 kg of arm each, 30 % off). A dropped load falls 0.44 m
# in 0.3 s, and a diverging run ends with errors above 1, so 0.1 separates holding the
# load from losing it.
RESIDUAL_TOLERANCE = 1e-9
ERROR_TOLERANCE = 0.1
# find_start's climb stops on a step criterion, so where it puts the grasps depends on the
# host's round-off (its LAPACK kernels): the second robot's base of the cases that run
# moved by at most 5.3e-9 m between the hosts of 2026-12-15 and 2026-12-22 (the refused
# five-joint arms by 0.7 mm: their climb is another problem, and a refused case's bases do
# not matter, since it is refused on robots[0] before anything is placed). 1e-6 m is far
# above the first and far below a changed case (another arm's grasp: centimetres).
BASE_TOLERANCE_M = 1e-6


@pytest.fixture(scope="module")
def outcomes():
    """Each case run once: (result or refusal, the notices logged)."""
    cache = {}

    def run(case):
        if case.id not in cache:
            handler = NoticeLog()
            logger = logging.getLogger("coopadapt")
            level = logger.level
            logger.addHandler(handler)
            logger.setLevel(logging.INFO)
            try:
                cache[case.id] = (ca.simulate(case.scenario), handler.messages)
            except ca.CoopAdaptError as err:
                cache[case.id] = (err, handler.messages)
            finally:
                logger.removeHandler(handler)
                logger.setLevel(level)
        return cache[case.id]

    return run


@pytest.mark.parametrize("case", [pytest.param(c, id=c.id) for c in ARM_CASES])
def test_every_arm_runs_the_cooperative_scenario_or_is_refused_in_one_line(outcomes, case):
    outcome, notices = outcomes(case)
    if case.refused is not None:
        assert isinstance(outcome, ca.CoopAdaptError), f"{case.id} was not refused"
        text = str(outcome)
        assert "\n" not in text and case.refused in text, text
        assert text.startswith("scenario key 'robots[0]'"), text  # before anything ran
        return
    assert not isinstance(outcome, Exception), outcome
    result = outcome
    assert result.failure is None, result.failure
    assert result["t"][-1] == pytest.approx(DURATION)
    assert np.max(result["grasp_residual"]) < RESIDUAL_TOLERANCE
    assert result.summary["final_error"] < ERROR_TOLERANCE
    assert np.all(np.isfinite(result["q"])) and np.all(np.isfinite(result["tau"]))


@pytest.mark.parametrize("case", [pytest.param(c, id=c.id) for c in ARM_CASES if not c.refused])
def test_every_arm_states_its_redundancy_and_stays_within_its_limits(outcomes, case):
    result, notices = outcomes(case)
    attrs = result.data["attrs"]
    built = ca.scenario.build(ca.load_scenario(case.scenario))
    for robot, n_i in zip(built.system.robots, attrs["n_i"], strict=True):
        assert robot.nv == n_i
        says_so = any(f"robot {robot.name!r} has {robot.nv} joints" in m for m in notices)
        assert says_so == (robot.nv == 6), notices  # the notice exactly when n_i == m
    q = result["q"]  # one column per joint, continuous ones included (an angle each)
    assert q.shape[1] == len(attrs["joint_names"]) == sum(attrs["n_i"])
    lower = np.concatenate([r.lower_limits for r in built.system.robots])
    upper = np.concatenate([r.upper_limits for r in built.system.robots])
    assert np.all((q > lower) & (q < upper))


def test_the_sweep_file_of_the_docs_holds_these_cases():
    # docs/experiments/every_arm_table.py runs scenarios/sweeps/every_arm.toml: the same cases
    # as here (the second robot's base where find_start puts the grasps today)
    from coopadapt.sweep import expand_cases, load_sweep

    cases = expand_cases(load_sweep(SWEEPS / "every_arm.toml"))
    ours = [c for c in ARM_CASES if not c.id.endswith(".toml")]
    assert len(cases) == len(ours)
    for case, arm in zip(cases, ours, strict=True):
        expected = {key: value for key, value in arm.scenario.items() if key != "name"}
        found = {key: value for key, value in case["scenario"].items() if key != "name"}
        if arm.refused is not None:  # where it would have placed the robots does not matter
            expected, found = (_without_bases(tree) for tree in (expected, found))
        assert _same_case(found, expected), (arm.id, found, expected)


def _without_bases(scenario: dict) -> dict:
    robots = [{k: v for k, v in r.items() if k != "base"} for r in scenario["robots"]]
    return scenario | {"robots": robots}


def _same_case(found, expected) -> bool:
    """Equal scenario trees, numbers to within BASE_TOLERANCE_M (the only floats: bases)."""
    if isinstance(expected, dict):
        return (
            isinstance(found, dict)
            and found.keys() == expected.keys()
            and all(_same_case(found[k], expected[k]) for k in expected)
        )
    if isinstance(expected, list | tuple):
        return (
            isinstance(found, list | tuple)
            and len(found) == len(expected)
            and all(_same_case(f, e) for f, e in zip(found, expected, strict=True))
        )
    if isinstance(expected, float):
        return isinstance(found, int | float) and abs(found - expected) <= BASE_TOLERANCE_M
    return found == expected
