"""``coopadapt compare``: a smoke test of the command (the full comparison is docs/comparison.md).

Two tiny cases (two planar arms, 0.1 s, the paper's law and the impedance baseline) on one
worker: the table holds one row each with the figures of each run's own summary, the
figure is written, a second call resumes without running anything, a bad variant is refused
before the folder exists.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _compare(*args):
    return subprocess.run(
        [sys.executable, "-m", "coopadapt", "compare", *args],
        capture_output=True, text=True, cwd=ROOT, timeout=300,
    )  # fmt: skip


def test_compare_writes_one_row_per_run_and_resumes(tmp_path):
    out = tmp_path / "cmp"
    args = ["scenarios/planar_4r.toml", "--variants", "adaptive,object_impedance",
            "--duration", "0.1", "--workers", "1", "--quiet", "--out", str(out)]  # fmt: skip
    first = _compare(*args)
    assert first.returncode == 0, first.stderr
    assert "2 runs: 2 ran" in first.stdout
    with open(out / "comparison.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["variant"] for r in rows] == ["adaptive", "object_impedance"]
    cases = {json.loads(p.read_text())["param:controller.variant"]: json.loads(p.read_text())
             for p in (out / "cases").glob("*.json")}  # fmt: skip
    for row in rows:  # the table's figures are the runs' own summaries
        case = cases[row["variant"]]
        assert float(row["tracking_error"]) == case["mean_error_second_half"]
        assert float(row["peak_torque_Nm"]) == case["peak_torque_applied"]
        assert float(row["step_us"]) > 0.0
    assert (out / "comparison.png").stat().st_size > 10_000
    assert "| planar_4r | object_impedance |" in (out / "comparison.md").read_text()
    mtimes = {p: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")}
    second = _compare(*args)
    assert second.returncode == 0
    assert {p: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")} == mtimes


def test_compare_refuses_an_unknown_variant_before_writing(tmp_path):
    result = _compare("scenarios/planar_4r.toml", "--variants", "adaptive,pid", "--out",
                      str(tmp_path / "cmp"))  # fmt: skip
    assert result.returncode == 2
    assert "pid" in result.stderr and "object_impedance" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "cmp").exists()


def test_a_variant_that_refuses_a_scenario_gets_a_row_saying_why(tmp_path):
    # payload_change freezes the robot estimates (adaptation_robot = 0): the composite law
    # needs positive rates, so its case is not run; the comparison goes on without it
    from coopadapt.comparison import comparison_cases

    cases = comparison_cases(["scenarios/payload_change.toml"], ["adaptive", "composite"], 0.1)
    assert ["not_run" in c for c in cases] == [False, True]
    assert "controller.adaptation_robot" in cases[1]["not_run"]
    out = tmp_path / "cmp"
    result = _compare("scenarios/payload_change.toml", "--variants", "adaptive,composite",
                      "--duration", "0.1", "--workers", "1", "-q", "--out", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "2 runs: 1 not run, 1 ran" in result.stdout
    with open(out / "comparison.csv") as f:
        rows = {r["variant"]: r for r in csv.DictReader(f)}
    assert rows["composite"]["outcome"].startswith("not run: key 'controller.adaptation_robot'")
