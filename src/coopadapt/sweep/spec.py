"""Sweep files: reading and checking them, dotted keys, and the expansion into cases.

A sweep file is validated with pydantic like a scenario (strict types, finite numbers,
unknown keys refused, every message naming its key); :func:`check_cases` then validates
the scenario of every case, so that a sweep whose axis values or overrides make a scenario
invalid is refused before anything is written. Failures that only building a case can find
(an unreachable start pose, a singular one) are not refused: they are the study's outcome,
recorded as that case's error.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from coopadapt.errors import CoopAdaptError, shown
from coopadapt.results.summary import SUMMARY_METRICS
from coopadapt.scenario.keys import (
    KEY_EXAMPLE,
    DottedKeyError,
    flatten,
    is_dotted_key,
    overlap,
    set_key,
)
from coopadapt.scenario.loading import read_toml
from coopadapt.scenario.messages import first_problem, more_problems
from coopadapt.scenario.schema import NAME_LIMIT, KeyedValueError, Real, ScenarioError

__all__ = [
    "SweepError",
    "DEFAULT_METRICS",
    "METRICS",
    "MAX_CASES",
    "load_sweep",
    "check_cases",
    "set_key",
    "case_id",
    "expand_cases",
    "sweep_json_schema",
]

DEFAULT_METRICS = (
    "final_error",
    "peak_error",
    "mean_error_second_half",
    "final_internal_force_error_N",
    "final_load_mass_estimate_kg",
    "peak_torque",
    "max_grasp_residual",
)
METRICS = SUMMARY_METRICS  # the numeric keys of summary.json a sweep can tabulate
MAX_CASES = 100_000  # cases of one sweep


class SweepError(CoopAdaptError, ValueError):
    """A sweep file that cannot be used: what is wrong and how to fix it.

    ``path`` is the sweep key the message names (``axes[0].values``), when there is one.
    """

    def __init__(self, message: str, path: str | None = None):
        self.path = path
        super().__init__(message)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class RangeAxis(_Strict):
    """``num`` evenly spaced values from ``start`` to ``stop``, both included."""

    start: Real
    stop: Real
    num: Annotated[int, Field(ge=1, le=MAX_CASES)]


class RandomAxis(_Strict):
    """Uniform draws in [``low``, ``high``], one per sample (random mode)."""

    low: Real
    high: Real

    @model_validator(mode="after")
    def _ordered(self):
        if self.high < self.low:
            raise ValueError(
                f"expected low <= high, found low = {shown(self.low)} > high = {shown(self.high)}"
            )
        return self


class Axis(_Strict):
    """One axis: a dotted scenario key and its values (a list, a range or random draws)."""

    key: Annotated[str, Field(max_length=NAME_LIMIT)]
    values: Annotated[list[Any], Field(min_length=1, max_length=MAX_CASES)] | None = None
    range: RangeAxis | None = None
    random: RandomAxis | None = None

    @model_validator(mode="after")
    def _one_source(self):
        if not is_dotted_key(self.key):
            raise KeyedValueError(
                "key",
                f"expected a dotted scenario key such as {KEY_EXAMPLE}, found {shown(self.key)}",
            )
        given = [name for name in ("values", "range", "random") if getattr(self, name) is not None]
        if len(given) != 1:
            raise ValueError(
                "expected exactly one of values, range or random"
                + (f", found {' and '.join(given)}" if given else "")
            )
        if self.values is not None:
            seen = [json.dumps(v, sort_keys=True) for v in self.values]
            for i, text in enumerate(seen):
                if text in seen[:i]:
                    raise KeyedValueError(
                        "values", f"value {shown(self.values[i])} appears twice: one case each"
                    )
        return self

    @property
    def size(self) -> int | None:
        """The number of values (None for random draws: as many as samples)."""
        if self.values is not None:
            return len(self.values)
        return self.range.num if self.range is not None else None


class SweepSpec(_Strict):
    """A whole sweep file (see :mod:`coopadapt.sweep`)."""

    name: Annotated[str, Field(max_length=NAME_LIMIT, pattern=r"^[^\x00-\x1f\x7f]*$")] = "sweep"
    base: str | dict[str, Any]
    mode: Literal["grid", "random"] = "grid"
    samples: Annotated[int, Field(ge=1, le=MAX_CASES)] | None = None
    seed: Annotated[int, Field(ge=0)] = 0
    metrics: Annotated[list[Literal[METRICS]], Field(min_length=1)] = list(DEFAULT_METRICS)  # type: ignore[valid-type]
    axes: Annotated[list[Axis], Field(min_length=1)]
    overrides: dict[str, Any] = {}

    @model_validator(mode="after")
    def _consistent(self):
        if self.mode == "grid" and self.samples is not None:
            raise KeyedValueError("samples", "samples is for mode = 'random'; a grid has no draws")
        keys: list[str] = []
        for i, axis in enumerate(self.axes):
            if axis.random is not None and self.mode != "random":
                raise KeyedValueError(
                    f"axes[{i}].random", "random draws need mode = 'random' (and samples = N)"
                )
            for j, other in enumerate(keys):
                if overlap(axis.key, other):
                    raise KeyedValueError(
                        f"axes[{i}].key",
                        f"{shown(axis.key)} is also set by axes[{j}] ({shown(other)}); give "
                        "each key one axis",
                    )
            keys.append(axis.key)
        sizes = [a.size or 1 for a in self.axes]
        total = math.prod(sizes) if self.mode == "grid" else (self.samples or 10)
        if total > MAX_CASES:
            raise KeyedValueError("axes", f"{total} cases; a sweep may have at most {MAX_CASES}")
        return self


def sweep_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a sweep file (``base`` a path or a scenario table)."""
    from coopadapt.scenario.reference import JSON_SCHEMA_DIALECT

    schema = SweepSpec.model_json_schema()
    return {"$schema": JSON_SCHEMA_DIALECT, **schema, "title": "coopadapt sweep"}


def load_sweep(path: str | Path) -> dict:
    """Read and validate a sweep file; resolve its base scenario (a path) into a dict.

    Returns the sweep as plain data (the keys of the file, ``base`` a scenario table); the
    cases' scenarios are checked by :func:`check_cases`.
    """
    path = Path(path)
    label = shown(str(path), 160)

    def refuse(message: str) -> SweepError:
        return SweepError(f"sweep file {label}: {message}")

    if not _is_file(path):
        raise refuse("no such file; check the path")
    data = read_toml(path, refuse)
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as err:
        problem = first_problem(err, SweepSpec)
        found = "" if problem.found is None else f", found {shown(problem.found)}"
        raise SweepError(
            f"sweep key {shown(problem.path)}: {problem.message}{found}"
            + more_problems(problem.more),
            problem.path,
        ) from None
    out = spec.model_dump(exclude_none=True)
    base = spec.base
    if isinstance(base, str):
        base_path = path.parent / base
        if not _is_file(base_path):
            raise SweepError(
                f"sweep key 'base': no scenario file {shown(base)} next to {shown(path.name)}; "
                "give its path relative to the sweep file",
                "base",
            )

        def refuse_base(message: str) -> SweepError:
            return SweepError(f"sweep key 'base': scenario file {shown(base)} {message}", "base")

        base = read_toml(base_path, refuse_base)
        for robot in base.get("robots", []) if isinstance(base.get("robots"), list) else []:
            model = robot.get("model", "") if isinstance(robot, dict) else ""
            if isinstance(model, str) and model.endswith(".urdf") and not Path(model).is_absolute():
                robot["model"] = str(base_path.parent / model)  # relative to the base file
    out["base"] = base
    out.setdefault("samples", 10)
    return out


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except OSError:  # a name too long for the file system, say
        return False


def _axis_values(axis: dict, mode: str, rng: np.random.Generator, samples: int) -> list:
    if "values" in axis:
        return list(axis["values"])
    if "range" in axis:
        r = axis["range"]
        return [float(v) for v in np.linspace(r["start"], r["stop"], int(r["num"]))]
    if "random" in axis:
        if mode != "random":
            raise SweepError(f"axis {shown(axis['key'])}: 'random' draws need mode = 'random'")
        r = axis["random"]
        return [float(v) for v in rng.uniform(r["low"], r["high"], samples)]
    raise SweepError(f"axis {shown(axis.get('key'))} needs values, range or random")


def case_id(scenario: dict) -> str:
    """A stable id of a case: a hash of its whole scenario (base, overrides, axis values).

    Editing the base scenario or the overrides changes every id, so a resumed sweep never
    takes a case that ran with other settings for a current one.
    """
    text = json.dumps(scenario, sort_keys=True, default=float)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def expand_cases(spec: dict) -> list[dict]:
    """The cases of a sweep: ``{"id", "values", "scenario"}`` dicts."""
    base = copy.deepcopy(spec["base"])
    for key, value in flatten(spec.get("overrides", {})):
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
        cases.append({"id": case_id(scenario), "values": values, "scenario": scenario})
    return cases


def check_cases(spec: dict) -> list[dict]:
    """The cases of a validated sweep, each scenario validated; :class:`SweepError` if not.

    The message names the sweep key that made the scenario invalid (an axis, an override or
    the base scenario) and the scenario key with what it expects.
    """
    from coopadapt.scenario import load_scenario

    overrides = [key for key, _ in flatten(spec.get("overrides", {}))]
    try:
        cases = expand_cases(spec)
    except DottedKeyError as err:  # a key set_key cannot set: name the axis or override with it
        where = next(
            (f"axes[{i}].key" for i, a in enumerate(spec["axes"]) if a["key"] == err.key),
            f"overrides.{err.key}",
        )
        raise SweepError(f"sweep key {shown(where)}: {err}", where) from None
    for n, case in enumerate(cases, start=1):
        try:
            load_scenario(case["scenario"])
        except ScenarioError as err:
            where = _source(err.path, spec, overrides, case["values"])
            raise SweepError(f"{where} (case {n} of {len(cases)}): {err}", err.path) from None
    return cases


def _source(path: str, spec: dict, overrides: list[str], values: dict | None = None) -> str:
    """Which part of the sweep file sets scenario key ``path``: an axis, overrides or base."""
    for i, axis in enumerate(spec["axes"]):
        if overlap(path, axis["key"]):
            kind = next(k for k in ("values", "range", "random") if k in axis)
            value = "" if values is None else f" ({axis['key']} = {shown(values[axis['key']])})"
            return f"sweep key 'axes[{i}].{kind}'{value}"
    for key in overrides:
        if overlap(path, key):
            return f"sweep key {shown('overrides.' + key)}"
    return "sweep key 'base'"
