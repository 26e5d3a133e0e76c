"""Reading a scenario: a TOML file or a dict, validated into a :class:`Scenario`."""

from __future__ import annotations

import copy
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import ValidationError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


from coopadapt.model.urdf import ERD_PREFIX, resolve_urdf_path
from coopadapt.scenario.messages import first_problem
from coopadapt.scenario.schema import Scenario, ScenarioError

__all__ = ["load_scenario", "read_toml", "DEFAULT_SCENARIO"]

DEFAULT_SCENARIO = Path(__file__).parent.parent / "scenarios" / "default.toml"


def read_toml(path: Path, error=ScenarioError) -> dict:
    """The table of a UTF-8 TOML file; ``error(message)`` for one that cannot be read.

    A byte-order mark and Windows line ends are accepted; a file that is not UTF-8 text,
    cannot be read or is not TOML is refused with its line and column.
    """
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise error(
            f"cannot be read ({err.strerror or err}); check the path and permissions"
        ) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        before = raw[: err.start]
        line, column = before.count(b"\n") + 1, err.start - (before.rfind(b"\n") + 1) + 1
        raise error(
            f"is not UTF-8 text (byte 0x{raw[err.start]:02x} at line {line}, column "
            f"{column}); save it as UTF-8"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise error(f"is not valid TOML: {err}") from None


def _plain(value):
    """Tuples and numpy arrays or scalars (a Python caller's dict) as TOML's lists and numbers."""
    if isinstance(value, Mapping):
        return {key: _plain(v) for key, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, str | bytes):
        return _plain(value.tolist())
    return value


def load_scenario(source: str | Path | Mapping[str, Any]) -> Scenario:
    """Validate a scenario from a TOML file path or a dict; raise :class:`ScenarioError`.

    The rules are those of :mod:`coopadapt.scenario.schema`; the error names the first
    problem's key, what it expects and what it found (and how many more problems there are).
    """
    if isinstance(source, Mapping):
        data = _plain(copy.deepcopy(dict(source)))
        origin = None
    else:
        path = Path(source)
        file = str(path)

        def refuse(message: str) -> ScenarioError:
            return ScenarioError("(file)", message, file=file)

        if not path.is_file():
            raise refuse("no such file; check the path")
        data = read_toml(path, refuse)
        origin = path.parent
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        problem = first_problem(err, Scenario)
        raise ScenarioError(problem.path, problem.message, problem.found, problem.more) from None
    if origin is not None:  # URDF paths are relative to the scenario file
        robots = []
        for spec in scenario.robots:
            if spec.model.endswith(".urdf") and not spec.model.startswith(ERD_PREFIX):
                resolved = resolve_urdf_path(spec.model, relative_to=origin.resolve())
                spec = spec.model_copy(update={"model": str(resolved)})
            robots.append(spec)
        scenario = scenario.model_copy(update={"robots": robots})
    return scenario
