"""Reading a scenario: a TOML file or a dict, validated into a :class:`Scenario`."""

from __future__ import annotations

import copy
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import (
    ValidationError,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


from coopadapt.model.urdf import ERD_PREFIX, resolve_urdf_path
from coopadapt.scenario.schema import Scenario, ScenarioError

__all__ = ["load_scenario", "DEFAULT_SCENARIO"]

DEFAULT_SCENARIO = Path(__file__).parent.parent / "scenarios" / "default.toml"


def _format_location(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not str(part).isidentifier():  # pydantic's union and type tags
            continue
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _describe(error: dict) -> str:
    """A pydantic error as 'expected ...' text that names the fix."""
    kind, msg, ctx = error["type"], error["msg"], error.get("ctx", {})
    if kind == "missing":
        return "missing: this key is required"
    if kind == "extra_forbidden":
        return "unknown key; check its spelling against the documented keys"
    if kind == "value_error":
        return msg.removeprefix("Value error, ")
    if kind in ("too_short", "too_long"):
        bound = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        word = "at least" if kind == "too_short" else "at most"
        return f"expected a list of {word} {bound} items"
    text = msg.removeprefix("Input should be ")
    if text.startswith(("greater", "less")):
        text = "a number " + text
    return "expected " + text


def load_scenario(source: str | Path | Mapping[str, Any]) -> Scenario:
    """Validate a scenario from a TOML file path or a dict; raise :class:`ScenarioError`."""
    if isinstance(source, Mapping):
        data = copy.deepcopy(dict(source))
        origin = None
    else:
        path = Path(source)
        if not path.is_file():
            raise ScenarioError("(file)", f"no scenario file at {str(path)!r}; check the path")
        try:
            data = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as err:
            raise ScenarioError("(file)", f"{path.name} is not valid TOML: {err}") from err
        origin = path.parent
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        first = err.errors()[0]
        found = first.get("input")
        if first["type"] in ("missing", "extra_forbidden") or (
            isinstance(found, dict | list) and len(repr(found)) > 60
        ):
            found = None
        raise ScenarioError(
            _format_location(first["loc"]), _describe(first), found, len(err.errors()) - 1
        ) from None
    if origin is not None:  # URDF paths are relative to the scenario file
        robots = []
        for spec in scenario.robots:
            if spec.model.endswith(".urdf") and not spec.model.startswith(ERD_PREFIX):
                resolved = resolve_urdf_path(spec.model, relative_to=origin.resolve())
                spec = spec.model_copy(update={"model": str(resolved)})
            robots.append(spec)
        scenario = scenario.model_copy(update={"robots": robots})
    return scenario
