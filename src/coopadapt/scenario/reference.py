"""Every key of a scenario file, from its JSON Schema: type, default, unit and description.

:func:`scenario_json_schema` is pydantic's JSON Schema of :class:`Scenario` (what
``coopadapt schema`` writes for editors); :func:`key_reference` walks it into one
:class:`KeyDoc` a key (what ``coopadapt show --all`` prints). A key's unit is the
bracketed end of its description in :mod:`coopadapt.scenario.schema`
(``"mass [kg]"``), so both come from one place. The schema checks each key's type, range
and spelling; the rules that tie keys together (a box needs ``size``, a waypoint's times
increase, ...) are checked by :func:`coopadapt.load_scenario` only.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

from coopadapt.scenario.schema import Scenario

__all__ = ["KeyDoc", "key_reference", "scenario_json_schema", "JSON_SCHEMA_DIALECT"]

JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"
_UNIT = re.compile(r"^(.*?)\s*\[([^\[\]]+)\]$", re.S)


def scenario_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a scenario file."""
    schema = Scenario.model_json_schema()
    return {"$schema": JSON_SCHEMA_DIALECT, **schema, "title": "coopadapt scenario"}


@dataclass(frozen=True)
class KeyDoc:
    """One key: its dotted name, type, default (``None``: required or no default), unit, text."""

    key: str
    type: str
    default: str | None
    required: bool
    unit: str
    description: str


def split_unit(description: str) -> tuple[str, str]:
    """``"mass [kg]"`` -> ``("mass", "kg")``; ``("text", "")`` without a unit."""
    found = _UNIT.match(description.strip())
    return (found.group(1), found.group(2)) if found else (description.strip(), "")


def _resolve(node: dict, defs: dict) -> dict:
    ref = node.get("$ref")
    return defs[ref.rsplit("/", 1)[-1]] if ref else node


def _bound(node: dict) -> str:
    parts = []
    for name, word in (
        ("exclusiveMinimum", ">"),
        ("minimum", ">="),
        ("exclusiveMaximum", "<"),
        ("maximum", "<="),
    ):
        if name in node and abs(node[name]) < 1e9:  # the 1e9 magnitude limit goes unsaid
            parts.append(f"{word} {node[name]:g}")
    return " " + ", ".join(parts) if parts else ""


def _type(node: dict, defs: dict) -> str:
    """A key's type in words: ``number > 0``, ``list of 3 numbers``, ``"a" | "b"``."""
    node = _resolve(node, defs)
    if "anyOf" in node:
        kinds = [_type(n, defs) for n in node["anyOf"] if n.get("type") != "null"]
        return " | ".join(kinds)
    if "enum" in node or "const" in node:
        return " | ".join(json.dumps(v) for v in node.get("enum", [node.get("const")]))
    kind = node.get("type")
    if kind == "array":
        items = node.get("items", {})
        low, high = node.get("minItems"), node.get("maxItems")
        count = f"{low} " if low is not None and low == high else ""
        inner = _type(items, defs) if items else "value"
        if _resolve(items, defs).get("type") == "object" and "properties" in _resolve(items, defs):
            inner = "table"
        if " | " not in inner:  # "list of 3 numbers > 0"
            head, _, tail = inner.partition(" ")
            inner = (head + "s" if head in ("number", "string", "table", "bool") else head) + (
                " " + tail if tail else ""
            )
        return f"list of {count}{inner}" + ("" if count or not low else f" (at least {low})")
    if kind == "object":
        if "properties" in node:
            return "table"
        extra = node.get("additionalProperties")
        return f"table of {_type(extra, defs)}" if isinstance(extra, dict) else "table"
    words = {"number": "number", "integer": "whole number", "string": "string", "boolean": "bool"}
    return words.get(kind, kind or "value") + (
        _bound(node) if kind in ("number", "integer") else ""
    )


def _tables_of(node: dict, defs: dict) -> list[tuple[str, dict]]:
    """The sub-tables a key opens: ``("", model)`` for a table, ``("[i]", model)`` for a list."""
    out = []
    for option in node.get("anyOf", [node]):
        option = _resolve(option, defs)
        if option.get("type") == "object" and "properties" in option:
            out.append(("", option))
        elif option.get("type") == "array":
            items = _resolve(option.get("items", {}), defs)
            if items.get("type") == "object" and "properties" in items:
                out.append(("[i]", items))
    return out


def key_reference(schema: dict | None = None) -> list[KeyDoc]:
    """Every key of a scenario file (tables first, then their keys), in the schema's order."""
    schema = scenario_json_schema() if schema is None else schema
    defs = schema.get("$defs", {})
    out: list[KeyDoc] = []

    def walk(model: dict, prefix: str) -> None:
        required = set(model.get("required", ()))
        for name, node in model.get("properties", {}).items():
            key = f"{prefix}{name}"
            text, unit = split_unit(node.get("description", ""))
            default = node.get("default")
            tables = _tables_of(node, defs)
            table = bool(tables) and all(suffix == "" for suffix, _ in tables)
            shown = None if default is None or table else _toml(default)  # a table: its keys
            out.append(KeyDoc(key, _type(node, defs), shown, name in required, unit, text))
            for suffix, table in tables:
                walk(table, f"{key}{suffix}.")

    walk(schema, "")
    return out


def _toml(value: Any) -> str:
    """A default as TOML writes it (``true``, ``"capped"``, ``[0.0, 0.0, 0.0]``, a table)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(value)
