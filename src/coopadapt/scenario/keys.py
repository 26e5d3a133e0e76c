"""Dotted scenario keys (``controller.k_r``, ``robots[0].base.position``): one syntax everywhere.

The same keys name a value in a sweep's axes and overrides, in
:meth:`Scenario.with_updates <coopadapt.scenario.Scenario.with_updates>` and in
``coopadapt run FILE -s KEY=VALUE``: parts joined by dots, each a TOML bare key optionally
followed by list indices (``[0]``). A value given as text (on the command line) is read as a
TOML value, so ``-s controller.k_o=[40,40,40,4,4,4]`` is a list and ``-s
trajectory.kind=circle`` (a bare word) a string.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Iterator, Mapping
from typing import Any

from coopadapt.errors import CoopAdaptError, shown

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "DottedKeyError",
    "KEY_EXAMPLE",
    "is_dotted_key",
    "set_key",
    "overlap",
    "flatten",
    "parse_value",
    "parse_assignment",
]

KEY_EXAMPLE = "'load.mass' or 'robots[0].parameter_error'"
_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")
_BARE_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_:/.+-]*")


class DottedKeyError(CoopAdaptError, ValueError):
    """A dotted key that cannot be read or set, or a value that cannot be read.

    ``key`` is the key, ``problem`` what is wrong with it (the message is both).
    """

    def __init__(self, key: str, problem: str):
        self.key = key
        self.problem = problem
        super().__init__(f"key {shown(key)}: {problem}")


def is_dotted_key(key: str) -> bool:
    """Whether ``key`` has the syntax of a dotted key (it may still name nothing)."""
    return bool(key) and all(_PART.fullmatch(part) for part in key.split("."))


def set_key(data: dict, key: str, value: Any) -> None:
    """Set a dotted key in a nested dict (a scenario's plain data), creating tables.

    A missing table is created (the schema then names an unknown key); a list index must
    exist. Raises :class:`DottedKeyError` naming the key otherwise.
    """
    if not is_dotted_key(key):
        raise DottedKeyError(key, f"expected a dotted key such as {KEY_EXAMPLE}")
    parts = key.split(".")
    node: Any = data
    for i, part in enumerate(parts):
        match = _PART.fullmatch(part)
        if not isinstance(node, dict):
            where = shown(".".join(parts[:i]))
            raise DottedKeyError(key, f"{where} is not a table")
        name, indices = match.group(1), [int(x) for x in re.findall(r"\d+", match.group(2))]
        last = i == len(parts) - 1
        if last and not indices:
            node[name] = value
            return
        node = node.setdefault(name, {} if indices == [] else [])
        for j, index in enumerate(indices):
            if not isinstance(node, list) or index >= len(node):
                size = len(node) if isinstance(node, list) else 0
                raise DottedKeyError(
                    key,
                    f"no element {index} in {shown(name)} (it has {size})",
                )
            if last and j == len(indices) - 1:
                node[index] = value
                return
            node = node[index]


def overlap(a: str, b: str) -> bool:
    """Whether two dotted keys set the same value or one sets a part of the other."""
    return a == b or any(
        longer.startswith(shorter) and longer[len(shorter)] in ".["
        for shorter, longer in ((a, b), (b, a))
        if len(longer) > len(shorter)
    )


def flatten(table: Mapping, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """``(dotted key, value)`` for every leaf of a nested table (lists are leaves)."""
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            yield from flatten(value, name + ".")
        else:
            yield name, value


def parse_value(key: str, text: str) -> Any:
    """A value given as text, read as a TOML value (a bare word is a string)."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError as err:
        if _BARE_WORD.fullmatch(text.strip()) and text.strip() not in ("true", "false"):
            return text.strip()
        reason = str(err).split(" (at ")[0]
        raise DottedKeyError(
            key,
            f"the value {shown(text)} is not a TOML value ({reason}); write numbers as 20 or "
            '0.5, lists as [1, 2], strings as "text"',
        ) from None


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"controller.k_r=20"`` -> ``("controller.k_r", 20)``, or :class:`DottedKeyError`."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep:
        raise DottedKeyError(key, "expected KEY=VALUE, such as controller.k_r=20")
    if not is_dotted_key(key):
        raise DottedKeyError(key, f"expected a dotted scenario key such as {KEY_EXAMPLE}")
    if not value.strip():
        raise DottedKeyError(key, f"no value given: write {key}=VALUE")
    return key, parse_value(key, value.strip())
