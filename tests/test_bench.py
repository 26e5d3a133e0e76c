"""``coopadapt bench`` produces every documented figure (no timing assertions here)."""

from __future__ import annotations

import json

from click.testing import CliRunner

from coopadapt.cli import cli

KEYS = (
    "controller_step_us",
    "plant_step_us",
    "floor_us",
    "rtf_default",
    "controller_step_us_by_k",
    "plant_step_us_by_k",
    "controller_step_us_by_joints",
    "mujoco_step_us",
)


def test_bench_quick_writes_every_documented_key(tmp_path):
    out = tmp_path / "bench.json"
    result = CliRunner().invoke(cli, ["bench", "--quick", "--out", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    for key in KEYS:
        assert key in data, key
    assert set(data["controller_step_us"]) >= {"p50", "p99", "p999"}
    assert set(data["controller_step_us_by_k"]) == {"2", "3", "4", "8"}
    assert data["controller_step_us"]["p50"] > data["floor_us"] > 0.0
    assert "controller step (2 Pandas)" in result.output
