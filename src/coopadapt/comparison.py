"""The comparison of controllers: every variant on a set of scenarios, one table, one figure.

:func:`compare` runs each scenario once per controller variant (by default every registered
one, :data:`coopadapt.control.CONTROLLER_VARIANTS`, so a new controller joins the table by
registering), through the sweep machinery (:func:`coopadapt.sweep.run_cases`: one Dask task
per case, each finished case written at once to ``cases/<id>.json``, a second run on the
same folder resumes). Then, in this process and one variant after another (so that they
share the machine's state), it times each controller's step on states of a short run of the
same scenario, and writes

* ``comparison.csv`` and ``comparison.md``: one row per (scenario, variant): the tracking
  error (mean over the second half and peak, m and rad together), the internal-force error
  at the end (N, from the plant's constraint wrenches), the load-mass estimate's error at
  the end (relative; a baseline keeps its nominal mass), the peak applied torque (N m), the
  loop's wall time per simulated second and the controller's step (median, us), and how the
  run ended;
* ``comparison.png``: the same figures as bars, one panel per figure, one group per
  scenario;
* ``results.parquet``: the sweep's table of every case (every summary metric and verdict).
"""

from __future__ import annotations

import copy
import csv
import logging
import math
import re
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from coopadapt.errors import CoopAdaptError, ParameterError
from coopadapt.scenario.loading import read_toml
from coopadapt.scenario.schema import ScenarioError
from coopadapt.sweep.spec import case_id

__all__ = [
    "DEFAULT_SCENARIOS",
    "COLUMNS",
    "comparison_cases",
    "compare",
    "step_times",
    "write_table",
    "write_figure",
]

#: the scenarios :func:`compare` runs without arguments (paths from the repository root)
DEFAULT_SCENARIOS = (
    "scenarios/default.toml",
    "scenarios/three_arms_plate.toml",
    "scenarios/payload_change.toml",
    "scenarios/faults/torque_limits.toml",
    "scenarios/faults/noise.toml",
)
_METRICS = [
    "mean_error_second_half",
    "peak_error",
    "final_internal_force_error_N",
    "final_load_mass_estimate_kg",
    "load_mass_kg",
    "peak_torque_applied",
    "duration_s",
    "real_time_factor",
]
#: the table's columns: (key, heading)
COLUMNS = (
    ("scenario", "scenario"),
    ("variant", "controller"),
    ("tracking_error", "tracking error, 2nd half (m, rad)"),
    ("peak_error", "peak error (m, rad)"),
    ("internal_force_error_N", "internal-force error at the end (N)"),
    ("mass_estimate_error", "load-mass estimate error at the end"),
    ("peak_torque_Nm", "peak applied torque (N m)"),
    ("wall_per_sim_s", "loop wall time per simulated s (s)"),
    ("step_us", "controller step, median (us)"),
    ("outcome", "outcome"),
)


def _scenario_table(path: Path) -> dict:
    """A scenario file as a table, its relative URDF paths made absolute."""

    def refuse(message: str) -> ScenarioError:
        return ScenarioError("(file)", message, file=str(path))

    data = read_toml(path, refuse)
    for robot in data.get("robots", []) if isinstance(data.get("robots"), list) else []:
        model = robot.get("model", "") if isinstance(robot, dict) else ""
        if isinstance(model, str) and model.endswith(".urdf") and not model.startswith("erd:"):
            if not Path(model).is_absolute():
                robot["model"] = str(path.parent / model)
    return data


def comparison_cases(
    scenarios: Sequence[str | Path], variants: Sequence[str], duration: float | None = None
) -> list[dict]:
    """The cases of a comparison: ``{"id", "values", "scenario"}``, scenarios first.

    Every scenario file is validated here, so a bad file or variant name is refused before
    anything runs. A variant that refuses a scenario's settings (the composite law with an
    adaptation rate of zero) gives a case with ``"not_run"``: the reason, its row says so.
    ``duration`` (s), if given, shortens every scenario.
    """
    from coopadapt.control import CONTROLLER_VARIANTS
    from coopadapt.scenario import load_scenario

    unknown = [v for v in variants if v not in CONTROLLER_VARIANTS]
    if unknown or not variants:
        raise ParameterError(
            "--variants", ",".join(unknown), f"names from {', '.join(CONTROLLER_VARIANTS)}"
        )
    cases = []
    for path in map(Path, scenarios):
        if not path.is_file():
            raise ScenarioError("(file)", "no such file; check the path", file=str(path))
        base = _scenario_table(path)
        load_scenario(base)  # a bad file is refused now, with its key, before anything runs
        for variant in variants:
            scenario = copy.deepcopy(base)
            scenario.setdefault("controller", {})["variant"] = variant
            if duration is not None:
                scenario.setdefault("simulation", {})["duration"] = float(duration)
            scenario.setdefault("outputs", {})["report"] = False
            values = {"scenario": path.stem, "controller.variant": variant}
            case = {"id": case_id(scenario), "values": values, "scenario": scenario}
            try:
                load_scenario(scenario)
            except ScenarioError as err:  # this variant cannot run this scenario as it is
                case["not_run"] = str(err).removeprefix("scenario ")
            cases.append(case)
    return cases


class _TimedController:
    """A controller whose ``compute`` calls are timed (wall seconds into ``samples``)."""

    def __init__(self, controller):
        self._controller = controller
        self.samples: list[float] = []

    def __getattr__(self, name):
        return getattr(self._controller, name)

    def compute(self, meas, state):
        """The wrapped controller's ``compute``, timed."""
        start = time.perf_counter()
        out = self._controller.compute(meas, state)
        self.samples.append(time.perf_counter() - start)
        return out


def step_times(scenario: dict, periods: int = 100) -> float:
    """The controller's median step (us) over the first ``periods`` of a scenario's run.

    ``coopadapt bench``'s way: in this process, after a warm-up, on the states of the run.
    """
    from coopadapt.scenario import build, load_scenario
    from coopadapt.sim import run_closed_loop

    quiet = logging.getLogger("coopadapt")
    level = quiet.level
    quiet.setLevel(logging.ERROR)  # the scene's notices were given by the case's own run
    try:
        built = build(load_scenario(scenario))
    finally:
        quiet.setLevel(level)
    built.warm_up()
    timed = _TimedController(built.controller)
    period = built.control_period
    run_closed_loop(
        built.plant, timed, built.initial_state, built.estimates,
        min(periods, built.scenario.simulation.periods) * period, period,
        sensors=built.sensors, record_lyapunov=False,
    )  # fmt: skip
    return float(np.median(timed.samples) * 1e6) if timed.samples else math.nan


def _row(case: dict, result: dict, step_us: float) -> dict:
    status = result.get("status")
    error = result.get("error") or ""
    mass, estimate = result.get("load_mass_kg"), result.get("final_load_mass_estimate_kg")
    rtf = result.get("real_time_factor")
    if status == "ok":
        outcome = "ran"
    elif status == "diverged":
        at = re.search(r"at t = ([0-9.eE+-]+) s", error)
        outcome = "diverged" + (f" at {at.group(1)} s" if at else "")
    elif status == "not_run":
        outcome = f"not run: {error[:100]}"
    else:
        outcome = f"error: {error[:60]}"
    return {
        "scenario": case["values"]["scenario"],
        "variant": case["values"]["controller.variant"],
        "tracking_error": result.get("mean_error_second_half"),
        "peak_error": result.get("peak_error"),
        "internal_force_error_N": result.get("final_internal_force_error_N"),
        "mass_estimate_error": None if not mass else abs(estimate - mass) / mass,
        "peak_torque_Nm": result.get("peak_torque_applied"),
        "wall_per_sim_s": None if not rtf else 1.0 / rtf,
        "step_us": step_us,
        "outcome": outcome,
    }


def compare(
    scenarios: Sequence[str | Path],
    variants: Sequence[str],
    out_dir: str | Path,
    *,
    workers: int = 2,
    duration: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    quiet: bool = False,
) -> list[dict]:
    """Run every variant on every scenario into ``out_dir``; return the table's rows.

    See the module docstring for what is written. Raises :class:`ScenarioError` or
    :class:`ParameterError` for a bad scenario or variant before anything is written.
    """
    from coopadapt.sweep import run_cases

    cases = comparison_cases(scenarios, variants, duration)
    runnable = [case for case in cases if "not_run" not in case]
    out_dir = Path(out_dir)
    results = run_cases(
        runnable, out_dir, _METRICS, workers=workers, progress=progress, quiet=quiet
    )
    by_id = {r["case_id"]: r for r in results}
    rows = []
    for case in cases:
        if "not_run" in case:
            rows.append(_row(case, {"status": "not_run", "error": case["not_run"]}, math.nan))
            continue
        try:
            step = step_times(case["scenario"])
        except CoopAdaptError:
            step = math.nan
        rows.append(_row(case, by_id.get(case["id"], {"status": "error"}), step))
    write_table(rows, out_dir)
    write_figure(rows, out_dir / "comparison.png")
    return rows


def _cell(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def write_table(rows: list[dict], out_dir: Path) -> None:
    """``comparison.csv`` (every figure, full precision) and ``comparison.md`` (3 digits)."""
    keys = [key for key, _ in COLUMNS]
    with open(out_dir / "comparison.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    lines = [
        "| " + " | ".join(head for _, head in COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    lines += ["| " + " | ".join(_cell(row[key]) for key in keys) + " |" for row in rows]
    (out_dir / "comparison.md").write_text("\n".join(lines) + "\n")


_PANELS = (
    ("tracking_error", "tracking error, 2nd half (m, rad)"),
    ("internal_force_error_N", "internal-force error at the end (N)"),
    ("mass_estimate_error", "load-mass estimate error (relative)"),
    ("peak_torque_Nm", "peak applied torque (N m)"),
    ("wall_per_sim_s", "wall time per simulated second (s)"),
    ("step_us", "controller step, median (us)"),
)


_MARKS = (("diverged", "x"), ("not run", "n/a"))  # a bar's outcome, marked above it


def write_figure(rows: list[dict], path: Path) -> None:
    """The table as bars: one panel per figure, a group per scenario, a bar per variant."""
    import matplotlib
    from matplotlib.figure import Figure  # not pyplot: no global backend, no open figure

    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    table = {(r["scenario"], r["variant"]): r for r in rows}
    fig = Figure(figsize=(10, 2.3 * len(_PANELS)))
    axes = fig.subplots(len(_PANELS), 1, sharex=True)
    width = 0.8 / len(variants)
    colours = matplotlib.colormaps["tab10"]
    for ax, (key, label) in zip(axes, _PANELS, strict=True):
        for j, variant in enumerate(variants):
            heights, marks = [], []
            for scenario in scenarios:
                row = table.get((scenario, variant), {})
                value = row.get(key)
                ok = isinstance(value, float | int) and math.isfinite(value) and value > 0
                heights.append(value if ok else np.nan)
                outcome = str(row.get("outcome", ""))
                marks.append(next((m for o, m in _MARKS if outcome.startswith(o)), ""))
            x = np.arange(len(scenarios)) + (j - (len(variants) - 1) / 2) * width
            ax.bar(x, heights, width, label=variant, color=colours(j))
            for xi, mark in zip(x, marks, strict=True):
                if mark:
                    ax.text(xi, 0.97, mark, transform=ax.get_xaxis_transform(), ha="center",
                            va="top", color=colours(j), fontsize=8, rotation=90)  # fmt: skip
        ax.set_yscale("log")
        ax.set_ylabel(label, fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=7, ncol=min(len(variants), 6), loc="upper center",
                   bbox_to_anchor=(0.5, 1.45))  # fmt: skip
    axes[-1].set_xticks(np.arange(len(scenarios)), scenarios, fontsize=8)
    fig.suptitle(
        "coopadapt compare: every controller on every scenario (x: diverged, n/a: not run)",
        y=0.995,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def describe(rows: list[dict]) -> str:
    """One line a row count and the outcomes (for the command line)."""
    counts: dict[str, int] = {}
    for row in rows:
        key = row["outcome"].split(" at ")[0].split(":")[0]
        counts[key] = counts.get(key, 0) + 1
    return f"{len(rows)} runs: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
