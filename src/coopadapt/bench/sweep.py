"""The sweep figure: the same sweep on 1 and 2 workers (``coopadapt bench --sweep FILE``)."""

from __future__ import annotations

import time
from pathlib import Path

__all__ = ["sweep_scaling", "describe"]


def sweep_scaling(sweep_file: str | Path) -> dict:
    """The same sweep on 1 and 2 LocalCluster workers: wall times and parallel efficiency."""
    import tempfile

    from coopadapt.sweep import load_sweep, run_sweep

    spec = load_sweep(sweep_file)
    walls = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            rows = run_sweep(spec, Path(tmp) / "sweep", workers=workers)
            walls[str(workers)] = time.perf_counter() - start
    return {
        "file": str(sweep_file),
        "cases": len(rows),
        "wall_s_by_workers": walls,
        "speedup": walls["1"] / walls["2"],
        "parallel_efficiency": walls["1"] / (2.0 * walls["2"]),
    }


def describe(result: dict) -> list[str]:
    """The sweep's line, when ``--sweep`` ran."""
    sweep = result.get("sweep")
    if not sweep:
        return []
    w = sweep["wall_s_by_workers"]
    return [
        f"sweep of {sweep['cases']} cases           1 worker {w['1']:.1f} s, "
        f"2 workers {w['2']:.1f} s: speed-up {sweep['speedup']:.2f}, parallel "
        f"efficiency {sweep['parallel_efficiency']:.2f}"
    ]
