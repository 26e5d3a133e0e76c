"""Parameter studies on Dask: a base scenario, axes over any key, one task per case.

A sweep file (TOML)::

    base = "../planar_4r.toml"        # a scenario file, relative to the sweep file
    mode = "grid"                     # or "random" (then: samples = N, seed = S)
    metrics = ["final_error", "final_internal_force_error_N"]   # keys of summary.json
    [overrides]                       # set on the base before the axes
    simulation = { duration = 2.0 }
    [[axes]]
    key = "load.mass"                 # dotted path; lists by index: robots[0].parameter_error
    values = [0.5, 1.0, 2.0]          # or range = {start, stop, num}, or
                                      # random = {low, high} (random mode)

Each case runs as a Dask task (a LocalCluster bound to 127.0.0.1 by default, or an
existing scheduler). Every finished case is written at once to ``cases/<id>.json`` (the
id is a hash of the case's values), so a second invocation on the same folder skips the
finished cases and an interruption loses nothing written; ``results.parquet`` (one row a
case: its values, metrics, each claim's verdict, wall time, status and error text) and
``summary.png`` are rebuilt from those files. A case that diverges or is invalid is
recorded with its error; the others go on.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import os
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from coopadapt.errors import CoopAdaptError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["SweepError", "load_sweep", "expand_cases", "run_case", "run_sweep", "collect"]

DEFAULT_METRICS = (
    "final_error",
    "peak_error",
    "mean_error_second_half",
    "final_internal_force_error_N",
    "final_load_mass_estimate_kg",
    "peak_torque",
    "max_grasp_residual",
)


class SweepError(CoopAdaptError, ValueError):
    """A sweep file that cannot be used: what is wrong and how to fix it."""


def load_sweep(path: str | Path) -> dict:
    """Read a sweep file; resolve its base scenario (a path) into a dict."""
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"no sweep file at {str(path)!r}; check the path")
    try:
        spec = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise SweepError(f"{path.name} is not valid TOML: {err}") from err
    unknown = set(spec) - {
        "base",
        "mode",
        "samples",
        "seed",
        "metrics",
        "axes",
        "overrides",
        "name",
    }
    if unknown:
        raise SweepError(
            f"unknown sweep keys {sorted(unknown)}; valid keys are base, mode, "
            "samples, seed, metrics, axes, overrides, name"
        )
    base = spec.get("base")
    if isinstance(base, str):
        base_path = (path.parent / base).resolve()
        if not base_path.is_file():
            raise SweepError(f"base scenario {base!r} not found next to {path.name}")
        base = tomllib.loads(base_path.read_text())
        for robot in base.get("robots", []):  # URDF paths stay relative to the base file
            model = robot.get("model", "")
            if model.endswith(".urdf") and not Path(model).is_absolute():
                robot["model"] = str(base_path.parent / model)
    elif not isinstance(base, dict):
        raise SweepError("'base' must be a scenario file path or an inline scenario table")
    spec["base"] = base
    spec.setdefault("mode", "grid")
    if spec["mode"] not in ("grid", "random"):
        raise SweepError(f"mode must be 'grid' or 'random', found {spec['mode']!r}")
    if not spec.get("axes"):
        raise SweepError("a sweep needs at least one [[axes]] table with a key")
    spec.setdefault("metrics", list(DEFAULT_METRICS))
    return spec


_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")


def set_key(data: dict, key: str, value: Any) -> None:
    """Set a dotted key (``robots[0].base.position``) in a nested dict, creating tables."""
    parts = key.split(".")
    node: Any = data
    for i, part in enumerate(parts):
        match = _PART.fullmatch(part)
        if match is None:
            raise SweepError(f"sweep key {key!r}: cannot read part {part!r}")
        name, indices = match.group(1), [int(x) for x in re.findall(r"\d+", match.group(2))]
        last = i == len(parts) - 1
        if last and not indices:
            node[name] = value
            return
        node = node.setdefault(name, {} if indices == [] else [])
        for j, index in enumerate(indices):
            if not isinstance(node, list) or index >= len(node):
                raise SweepError(f"sweep key {key!r}: no element {index} at {name!r}")
            if last and j == len(indices) - 1:
                node[index] = value
                return
            node = node[index]


def _axis_values(axis: dict, mode: str, rng: np.random.Generator, samples: int) -> list:
    if "values" in axis:
        return list(axis["values"])
    if "range" in axis:
        r = axis["range"]
        return [float(v) for v in np.linspace(r["start"], r["stop"], int(r["num"]))]
    if "random" in axis:
        if mode != "random":
            raise SweepError(f"axis {axis['key']!r}: 'random' draws need mode = 'random'")
        r = axis["random"]
        return [float(v) for v in rng.uniform(r["low"], r["high"], samples)]
    raise SweepError(f"axis {axis.get('key')!r} needs values, range or random")


def case_id(values: dict) -> str:
    """A stable id of a case: a hash of its axis values."""
    text = json.dumps(values, sort_keys=True, default=float)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def expand_cases(spec: dict) -> list[dict]:
    """The cases of a sweep: ``{"id", "values", "scenario"}`` dicts."""
    base = copy.deepcopy(spec["base"])
    for key, value in _flatten(spec.get("overrides", {})):
        set_key(base, key, value)
    rng = np.random.default_rng(int(spec.get("seed", 0)))
    samples = int(spec.get("samples", 10))
    keys = []
    columns = []
    for axis in spec["axes"]:
        if "key" not in axis:
            raise SweepError("every [[axes]] table needs a 'key'")
        keys.append(axis["key"])
        columns.append(_axis_values(axis, spec["mode"], rng, samples))
    if spec["mode"] == "grid":
        combos = list(itertools.product(*columns))
    else:
        combos = [
            tuple(col[i % len(col)] if len(col) != samples else col[i] for col in columns)
            for i in range(samples)
        ]
    cases = []
    for combo in combos:
        values = dict(zip(keys, combo, strict=True))
        scenario = copy.deepcopy(base)
        for key, value in values.items():
            set_key(scenario, key, value)
        scenario.setdefault("outputs", {})
        scenario["outputs"]["report"] = False
        cases.append({"id": case_id(values), "values": values, "scenario": scenario})
    return cases


def _flatten(table: dict, prefix: str = ""):
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            yield from _flatten(value, name + ".")
        else:
            yield name, value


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


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def collect(out_dir: Path) -> list[dict]:
    """Every finished case row of a sweep folder."""
    rows = []
    for path in sorted((Path(out_dir) / "cases").glob("*.json")):
        rows.append(json.loads(path.read_text()))
    return rows


def write_table(out_dir: Path) -> Path:
    """Rebuild results.parquet from the case files."""
    import pandas as pd

    frame = pd.DataFrame(collect(out_dir))
    path = Path(out_dir) / "results.parquet"
    frame.to_parquet(path, index=False)
    return path


def write_summary_plot(out_dir: Path, spec: dict) -> Path | None:
    """A metric against the first numeric axis, one line per value of the second axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    frame = pd.DataFrame(collect(out_dir))
    if frame.empty:
        return None
    axes = [f"param:{a['key']}" for a in spec["axes"]]
    numeric = [a for a in axes if pd.api.types.is_numeric_dtype(frame[a])]
    if not numeric:
        return None
    x = numeric[0]
    group = next((a for a in axes if a != x), None)
    metric = spec["metrics"][0]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    groups = [(None, frame)] if group is None else list(frame.groupby(group))
    for label, part in groups:
        part = part.sort_values(x)
        ok = part["status"] == "ok"
        line = ax.plot(
            part[x][ok],
            part[metric][ok],
            "o-",
            label=f"{group.removeprefix('param:')} = {label}" if group else metric,
        )[0]
        bad = part[~ok]
        if not bad.empty:
            ax.plot(
                bad[x],
                np.full(
                    len(bad),
                    np.nanmax(frame[metric].astype(float)) if frame[metric].notna().any() else 1.0,
                ),
                "x",
                color=line.get_color(),
                ms=10,
                label=f"failed ({label})",
            )
    ax.set_xlabel(x.removeprefix("param:"))
    ax.set_ylabel(metric)
    if (frame[metric].dropna().astype(float) > 0).all():
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(spec.get("name", "sweep"))
    fig.tight_layout()
    path = Path(out_dir) / "summary.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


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
                _write_atomic(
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
