"""The bench's loop section writes its set-up and end-to-end figures (no timing assertions)."""

from __future__ import annotations

from coopadapt.bench import loop


def test_loop_bench_writes_its_set_up_and_end_to_end_figures():
    result = loop.measure(quick=True)
    for key in ("setup_s", "setup_first_s", "import_s", "rtf_end_to_end", "end_to_end_wall_s"):
        assert set(result[key]) >= {"median", "min", "max", "spread", "runs"}, key
        assert 0.0 < result[key]["min"] <= result[key]["median"] <= result[key]["max"], key
    assert result["rtf_default"] > 0.0
    assert len(result["end_to_end_wall_s"]["runs"]) == 1  # quick: one 10 s run
    lines = loop.describe(result)
    assert any("end to end" in line for line in lines)
    assert any("set-up" in line for line in lines)
