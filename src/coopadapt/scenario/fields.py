"""The building blocks of the scenario schema: bounded numbers and names, the strict base table.

:class:`StrictTable` is every table's base: unknown keys refused, strict types, finite
numbers, immutable (an assignment raises :class:`ImmutableScenarioError`), and a
``model_copy(update=...)`` validated like a file. The errors a scenario raises live here too.
"""

from __future__ import annotations

import functools
import typing
from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
)

from coopadapt.errors import CoopAdaptError, shown
from coopadapt.scenario.messages import first_problem, model_in, more_problems

__all__ = [
    "LIMIT",
    "NAME_LIMIT",
    "MAX_PLANT_STEPS",
    "MAX_CONTROL_RATE",
    "Real",
    "Positive",
    "NonNegative",
    "Vec3",
    "Name",
    "ScenarioError",
    "KeyedValueError",
    "ImmutableScenarioError",
    "StrictTable",
    "check_name",
    "table_of",
]

LIMIT = 1e9  # the largest magnitude of a real number in a scenario (SI units)
NAME_LIMIT = 200  # characters of a name
MAX_PLANT_STEPS = 10_000  # plant steps per control period
MAX_CONTROL_RATE = 1e6  # Hz

Real = Annotated[float, Field(ge=-LIMIT, le=LIMIT)]
Positive = Annotated[float, Field(gt=0.0, le=LIMIT)]
NonNegative = Annotated[float, Field(ge=0.0, le=LIMIT)]
Vec3 = Annotated[list[Real], Field(min_length=3, max_length=3)]
Name = Annotated[str, Field(max_length=NAME_LIMIT, pattern=r"^[^\x00-\x1f\x7f]*$")]


class ScenarioError(CoopAdaptError, ValueError):
    """A scenario that does not validate: the key path, what was expected, what was found.

    ``path`` is the dotted key (``robots[0].base.position``), or ``(file)`` for a file that
    cannot be read, when ``file`` names it.
    """

    def __init__(
        self, path: str, message: str, found: Any = None, more: int = 0, file: str | None = None
    ):
        self.path = path
        self.found = found
        tail = more_problems(more)
        value = "" if found is None else f", found {shown(found)}"
        where = f"scenario file {shown(file, 160)}" if file else f"scenario key {shown(path)}"
        super().__init__(f"{where}: {message}{value}{tail}")


class KeyedValueError(ValueError):
    """A model validator's refusal of one of its keys (``key``, relative to the model)."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


class ImmutableScenarioError(CoopAdaptError, AttributeError):
    """An assignment to a scenario's key: scenarios are immutable, ``with_updates`` makes one."""

    def __init__(self, key: str, value: Any):
        self.key = key
        super().__init__(
            f"a scenario is immutable: cannot assign {shown(key)}; make a new one with "
            f"scenario.with_updates({{{key!r}: {shown(value)}}}), validated like a file"
        )


class StrictTable(BaseModel):
    """A table of a scenario file: strict, immutable, validated on copy."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    def __setattr__(self, name: str, value: Any) -> None:
        raise ImmutableScenarioError(table_of(type(self)) + name, value)

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False):
        """A copy; with ``update``, validated like a file (pydantic's copy would not be).

        ``Scenario.with_updates`` takes dotted keys and is the way to change a scenario.
        """
        copied = super().model_copy(update=update, deep=deep)
        if update:
            try:
                type(self).model_validate(copied.model_dump(warnings=False))
            except ValidationError as err:
                problem = first_problem(err, type(self), table_of(type(self)).rstrip("."))
                raise ScenarioError(
                    problem.path, problem.message, problem.found, problem.more
                ) from None
        return copied


def check_name(value: str | None, key: str) -> None:
    """Refuse a name longer than :data:`NAME_LIMIT` or with unprintable characters."""
    if value is not None and (len(value) > NAME_LIMIT or not value.isprintable()):
        raise KeyedValueError(key, f"expected a name of at most {NAME_LIMIT} printable characters")


@functools.cache
def _tables() -> dict[type, str]:
    """Each model's dotted table in a scenario (``robots[i].base.``), the first found."""
    from coopadapt.scenario.schema import Scenario

    found: dict[type, str] = {Scenario: ""}

    def walk(model: type[BaseModel], prefix: str) -> None:
        for name, info in model.model_fields.items():
            inner = model_in(info.annotation)
            if inner is None or inner in found:
                continue
            is_list = typing.get_origin(info.annotation) is list or "list[" in str(info.annotation)
            found[inner] = f"{prefix}{name}{'[i]' if is_list else ''}."
            walk(inner, found[inner])

    walk(Scenario, "")
    return found


def table_of(model: type) -> str:
    """The dotted table of a model in a scenario (``robots[i].base.``), or ""."""
    return _tables().get(model, "")
