"""The Python API of the main job: ``simulate(scenario) -> Result``, optionally writing a folder.

The results folder holds ``scenario.toml`` (the resolved scenario, defaults filled in),
``trajectory.h5`` (see :mod:`coopadapt.results`), ``summary.json``, ``report.png`` and, on
request, ``animation.mp4`` (both written by :func:`coopadapt.report.write_run_pictures`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import tomli_w

from coopadapt.results import Result, TrajectoryWriter, judge, summarize
from coopadapt.scenario import Scenario, build, load_scenario

__all__ = ["simulate"]


def simulate(
    scenario: Scenario | str | Path | Mapping[str, Any],
    out: str | Path | None = None,
    *,
    progress=None,
    report: bool | None = None,
    animate: bool | None = None,
) -> Result:
    """Run a scenario; write the results folder ``out`` if given.

    ``progress`` is called with the simulated time (s) after each control period. A
    divergence stops the run and keeps the data so far (``Result.failure``); an interrupt
    (KeyboardInterrupt) leaves a valid partial ``trajectory.h5`` and propagates.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    built = build(scenario)
    built.warm_up()  # loads the compiled kernels, before anything is written or timed
    out_dir = None if out is None else Path(out)
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "scenario.toml").write_text(tomli_w.dumps(scenario.resolved()))
    writer = TrajectoryWriter(None if out_dir is None else out_dir / "trajectory.h5", built)
    start = time.perf_counter()
    try:
        log = built.run(progress=progress, on_sample=writer.append)
    except BaseException:
        writer.close(failure="interrupted", complete=False)
        raise
    wall = time.perf_counter() - start
    data = writer.close(failure=log.failure, complete=log.failure is None)
    summary = summarize(data, wall_time=wall)
    result = Result(data, summary, out_dir, log.failure, judge(data))
    if out_dir is not None:
        result.write_summary(out_dir / "summary.json")
        from coopadapt.report import write_run_pictures

        write_run_pictures(
            out_dir,
            built,
            data,
            summary,
            report=scenario.outputs.report if report is None else report,
            animate=scenario.outputs.animate if animate is None else animate,
        )
    return result
