"""Sweep files: reading and checking them, dotted keys, and the expansion into cases."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np

from coopadapt.errors import CoopAdaptError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["SweepError", "DEFAULT_METRICS", "load_sweep", "set_key", "case_id", "expand_cases"]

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
        cases.append({"id": case_id(scenario), "values": values, "scenario": scenario})
    return cases


def _flatten(table: dict, prefix: str = ""):
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            yield from _flatten(value, name + ".")
        else:
            yield name, value
