"""Sweeps on Dask: one row per case, resumable, failures recorded and never fatal."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from coopadapt.sweep import case_id, expand_cases, load_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = {
    "case_id",
    "status",
    "error",
    "wall_time_s",
    "final_error",
    "claim:theorem1",
    "claim:theorem2",
    "claim:proposition5",
    "claim:corollary1",
}


def _sweep_file(tmp_path, axes: str, duration=0.2) -> Path:
    text = f'''
name = "test sweep"
base = "{ROOT / "scenarios" / "planar_4r.toml"}"
mode = "grid"
metrics = ["final_error", "final_internal_force_error_N"]
[overrides]
simulation = {{ duration = {duration} }}
{axes}
'''
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    return path


SIX_CASES = """
[[axes]]
key = "load.mass"
values = [0.5, 1.0, 2.0]
[[axes]]
key = "controller.weighting.kind"
values = ["capped", "constant"]
"""


def test_small_sweep_on_two_workers_gives_one_row_per_case(tmp_path):
    spec = load_sweep(_sweep_file(tmp_path, SIX_CASES))
    rows = run_sweep(spec, tmp_path / "out", workers=2)
    table = pd.read_parquet(tmp_path / "out" / "results.parquet")
    assert len(table) == len(rows) == 6
    assert COLUMNS <= set(table.columns)
    assert {"param:load.mass", "param:controller.weighting.kind"} <= set(table.columns)
    assert set(table["status"]) == {"ok"}
    assert sorted(table["case_id"]) == sorted(c["id"] for c in expand_cases(spec))
    pairs = set(
        zip(table["param:load.mass"], table["param:controller.weighting.kind"], strict=True)
    )
    assert pairs == {(m, w) for m in (0.5, 1.0, 2.0) for w in ("capped", "constant")}
    assert (tmp_path / "out" / "summary.png").is_file()
    assert not (tmp_path / "out" / "runs").exists()  # run folders only when asked


def test_failed_and_invalid_cases_are_recorded_and_the_rest_complete(tmp_path):
    axes = """
[[axes]]
key = "controller.k_r"
values = [10.0, 400.0]
[[axes]]
key = "load.mass"
values = [1.0, -1.0]
"""
    spec = load_sweep(_sweep_file(tmp_path, axes, duration=0.4))
    rows = {
        (r["param:controller.k_r"], r["param:load.mass"]): r
        for r in run_sweep(spec, tmp_path / "out", workers=2)
    }
    assert rows[(10.0, 1.0)]["status"] == "ok"
    assert rows[(400.0, 1.0)]["status"] == "diverged"
    assert "diverged at t =" in rows[(400.0, 1.0)]["error"]
    for k_r in (10.0, 400.0):
        assert rows[(k_r, -1.0)]["status"] == "error"
        assert "load.mass" in rows[(k_r, -1.0)]["error"]


def test_interrupted_sweep_resumes_and_runs_each_case_once(tmp_path):
    path = _sweep_file(tmp_path, SIX_CASES, duration=1.0)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "coopadapt",
            "sweep",
            str(path),
            "--out",
            str(out),
            "--workers",
            "1",
            "--quiet",
        ],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    cases_dir = out / "cases"
    deadline = time.time() + 180
    while time.time() < deadline and not (cases_dir.is_dir() and any(cases_dir.glob("*.json"))):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    first = {p.name: p.read_text() for p in cases_dir.glob("*.json")}
    assert 1 <= len(first) < 6, stderr
    spec = load_sweep(path)
    rows = run_sweep(spec, out, workers=2)
    ids = [r["case_id"] for r in rows]
    assert len(ids) == 6 and len(set(ids)) == 6
    for name, text in first.items():  # finished cases were not run again
        assert (cases_dir / name).read_text() == text
    assert len(pd.read_parquet(out / "results.parquet")) == 6


def test_case_ids_are_stable_and_random_mode_is_seeded(tmp_path):
    assert case_id({"a": 1.0, "b": "x"}) == case_id({"b": "x", "a": 1.0})
    path = tmp_path / "random.toml"
    path.write_text(f"""
base = "{ROOT / "scenarios" / "planar_4r.toml"}"
mode = "random"
samples = 4
seed = 3
[[axes]]
key = "robots[0].parameter_error"
random = {{ low = 0.0, high = 0.5 }}
""")
    a, b = expand_cases(load_sweep(path)), expand_cases(load_sweep(path))
    assert [c["values"] for c in a] == [c["values"] for c in b]
    assert len({c["id"] for c in a}) == 4
    assert all(0.0 <= c["scenario"]["robots"][0]["parameter_error"] <= 0.5 for c in a)


def test_bad_sweep_files_name_the_fix(tmp_path):
    from coopadapt.sweep import SweepError

    path = tmp_path / "s.toml"
    path.write_text('base = "nope.toml"\n[[axes]]\nkey = "load.mass"\nvalues = [1.0]\n')
    with pytest.raises(SweepError, match="sweep key 'base': no scenario file 'nope.toml'"):
        load_sweep(path)
    path.write_text(
        f'base = "{ROOT / "scenarios" / "planar_4r.toml"}"\nmodes = "grid"\n'
        '[[axes]]\nkey = "load.mass"\nvalues = [1.0]\n'
    )
    with pytest.raises(SweepError, match="sweep key 'modes': unknown key"):
        load_sweep(path)
