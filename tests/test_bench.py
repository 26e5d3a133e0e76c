"""``coopadapt bench`` produces every documented figure (no timing assertions here)."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from coopadapt.bench.realtime import SETTINGS
from coopadapt.cli import cli

KEYS = (
    "controller_step_us",
    "plant_step_us",
    "floor_us",
    "floor_us_spread",
    "steps_rounds",
    "rtf_default",
    "controller_step_us_by_k",
    "plant_step_us_by_k",
    "controller_step_us_by_joints",
    "mujoco_step_us",
    "work_precision",
    "work_precision_reference",
    "work_precision_at",
    "realtime_1khz",
)
BY = ("controller_step_us_by_k", "plant_step_us_by_k", "controller_step_us_by_joints")
POINT_KEYS = {
    "simulator",
    "integrator",
    "label",
    "step_s",
    "weld_timeconst_s",
    "error_m",
    "error_rad",
    "us_per_sim_s",
    "us_per_sim_s_spread",
    "us_per_sim_s_runs",
}


@pytest.fixture(scope="module")
def quick_bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    result = CliRunner().invoke(cli, ["bench", "--quick", "--out", str(out)])
    assert result.exit_code == 0, result.output
    return json.loads(out.read_text()), result.output


def test_bench_quick_writes_every_documented_key(quick_bench):
    data, output = quick_bench
    for key in KEYS:
        assert key in data, key
    assert set(data["controller_step_us"]) >= {"p50", "p99", "p999", "p50_spread", "p50_runs"}
    assert len(data["controller_step_us"]["p50_runs"]) == data["steps_rounds"]
    assert set(data["controller_step_us_by_k"]) == {"2", "3", "4", "8"}
    assert data["controller_step_us"]["p50"] > data["floor_us"] > 0.0
    assert "controller step (2 Pandas)" in output and "work-precision" in output
    realtime = data["realtime_1khz"]  # the four keys, and the cycles they cover
    assert set(realtime) >= {"p50_us", "p99_us", "p999_us", "missed_fraction", "cycles"}
    assert 0.0 < realtime["p50_us"] <= realtime["p99_us"] <= realtime["p999_us"]
    assert 0.0 <= realtime["missed_fraction"] <= 1.0
    assert ("the host took" in output) == (realtime["host_steal_s"] is not None)
    assert ("other tasks used" in output) == (realtime["other_tasks_s"] is not None)
    assert realtime["settings"] == SETTINGS  # and the robot spun as they say
    assert realtime["robot"]["spin_s"] == SETTINGS["robot_spin_s"]
    assert all(seconds >= 0.01 for _, seconds in realtime["other_tasks_top"])
    host = data["machine"]  # what tells one host from another
    assert set(host) >= {"cpu_model", "cpu_mhz", "cpus", "python_build", "python_probe_us"}
    assert "machine " in output and "Python probe" in output


@pytest.mark.parametrize("key", BY)
def test_each_median_has_its_spread_beside_it(quick_bench, key):
    data, _ = quick_bench
    medians, spreads = data[key], data[f"{key}_spread"]
    assert set(medians) == set(spreads)
    for label, median in medians.items():
        s = spreads[label]
        assert s["median"] == median > 0.0
        assert s["min"] <= median <= s["max"]
        assert len(s["runs"]) == data["steps_rounds"]
        assert s["spread"] == pytest.approx((s["max"] - s["min"]) / median)


def test_work_precision_points_are_complete_and_positive(quick_bench):
    data, _ = quick_bench
    points = data["work_precision"]
    assert {p["simulator"] for p in points} == {"coopadapt", "mujoco"}
    for p in points:
        assert POINT_KEYS <= set(p), POINT_KEYS - set(p)
        assert p["step_s"] > 0.0 and p["us_per_sim_s"] > 0.0 and p["error_m"] > 0.0
        assert (p["weld_timeconst_s"] is None) == (p["simulator"] == "coopadapt")
    ref = data["work_precision_reference"]
    assert ref["self_convergence_m"] < min(p["error_m"] for p in points)
    assert set(data["work_precision_at"]) == {"1e-06", "1e-07", "1e-08", "1e-09"}


def test_every_work_precision_line_gets_more_accurate_with_a_smaller_step(quick_bench):
    """Within each line the error falls as the step (and MuJoCo's weld time constant) does.

    Measured (0.2 s): coopadapt 1.8e-13, 9.9e-15, 2.7e-15 m at 2, 1, 0.67 ms; MuJoCo's RK4
    line 3.5e-7 .. 1.4e-9 m, each halving a factor 4; Euler 4.3e-5 .. 2.6e-6 m.
    """
    data, _ = quick_bench
    for label in {p["label"] for p in data["work_precision"]}:
        line = sorted(
            (p for p in data["work_precision"] if p["label"] == label), key=lambda p: -p["step_s"]
        )
        errors = [p["error_m"] for p in line]
        assert errors == sorted(errors, reverse=True), (label, errors)


def test_the_full_bench_times_its_steps_in_a_fresh_process():
    """The full bench's rounds run in new processes; one tiny round gives every system."""
    from coopadapt.bench.steps import K_VALUES, LINKS, _in_fresh_process

    raw = _in_fresh_process(1, 3, 3, 0)
    assert set(raw["controller"]) == {f"k{k}" for k in K_VALUES} | {f"n{n}" for n in LINKS}
    assert set(raw["plant"]) == {f"k{k}" for k in K_VALUES}
    assert all(len(r) == 1 and len(r[0]) == 3 for r in raw["controller"].values())
    assert len(raw["floor"]) == len(raw["others"]) == 1 and raw["floor"][0] > 0.0
