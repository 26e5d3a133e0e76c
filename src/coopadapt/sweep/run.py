"""Running a sweep: one Dask task per case, each finished case written at once, resumable."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from coopadapt.errors import CoopAdaptError

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass

from coopadapt.sweep.plot import write_summary_plot
from coopadapt.sweep.spec import expand_cases
from coopadapt.sweep.store import collect, write_atomic, write_table

__all__ = ["run_case", "run_sweep"]


def run_case(case: dict, metrics: list[str], keep_dir: str | None = None) -> dict:
    """Run one case; always return a row (status ``ok``, ``diverged`` or ``error``)."""
    import warnings

    warnings.filterwarnings("ignore", category=RuntimeWarning)
    from coopadapt.api import simulate

    row: dict[str, Any] = {"case_id": case["id"]}
    for key, value in case["values"].items():  # tables and lists as JSON text in the table
        scalar = isinstance(value, int | float | str | bool)
        row[f"param:{key}"] = value if scalar else json.dumps(value, sort_keys=True)
    start = time.perf_counter()
    try:
        result = simulate(case["scenario"], keep_dir, report=False)
        summary = result.summary
        for name in metrics:
            row[name] = summary.get(name)
        for name, claim in summary["claims"].items():
            row[f"claim:{name}"] = claim["passed"]
            row[f"claim:{name}:figure"] = claim["figure"]
        row["status"] = "diverged" if result.failure else "ok"
        row["error"] = result.failure or ""
    except CoopAdaptError as err:
        row["status"] = "error"
        row["error"] = str(err)
    except Exception as err:  # a bug must not stop the sweep: record it
        row["status"] = "error"
        row["error"] = f"{type(err).__name__}: {err}"
    row["wall_time_s"] = time.perf_counter() - start
    return row


def run_sweep(
    spec: dict,
    out_dir: str | Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    keep_runs: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict]:
    """Run every unfinished case on Dask; return all rows (old and new)."""
    from dask.distributed import Client, LocalCluster, as_completed

    out_dir = Path(out_dir)
    (out_dir / "cases").mkdir(parents=True, exist_ok=True)
    cases = expand_cases(spec)
    done = {p.stem for p in (out_dir / "cases").glob("*.json")}
    todo = [c for c in cases if c["id"] not in done]
    (out_dir / "cases.json").write_text(
        json.dumps([{"id": c["id"], "values": c["values"]} for c in cases], indent=1, default=float)
    )
    if todo:
        if scheduler is None:
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            client = Client(cluster)
        else:
            cluster = None
            client = Client(scheduler)
        try:
            futures = [
                client.submit(
                    run_case,
                    case,
                    spec["metrics"],
                    str(out_dir / "runs" / case["id"]) if keep_runs else None,
                    key=f"case-{case['id']}",
                    pure=False,
                )
                for case in todo
            ]
            finished = len(cases) - len(todo)
            if progress:
                progress(finished, len(cases))
            for future in as_completed(futures):
                row = future.result()
                write_atomic(
                    out_dir / "cases" / f"{row['case_id']}.json", json.dumps(row, default=float)
                )
                finished += 1
                if progress:
                    progress(finished, len(cases))
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    write_table(out_dir)
    write_summary_plot(out_dir, spec)
    return collect(out_dir)
