"""A pydantic ``ValidationError`` as one line: the key's dotted path, what it expects, what it got.

Shared by scenario and sweep files. pydantic reports every problem with a location such as
``('controller', 'k_r', 'list[...]', 1)``, in which union members appear as tags; the path
is rebuilt by walking the models, so that only real keys and list indices remain
(``controller.k_r[1]``), and of the errors of a union the one that went deepest into the
input is the one reported (``k_r = [1, -1]`` is a list with a bad element, not a bad
number).
"""

from __future__ import annotations

import types
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from coopadapt.errors import shown

__all__ = ["Problem", "first_problem", "join_path", "model_in", "more_problems"]

_TYPES = {
    "float_type": "expected a number",
    "float_parsing": "expected a number",
    "int_type": "expected a whole number",
    "int_parsing": "expected a whole number",
    "int_from_float": "expected a whole number",
    "bool_type": "expected true or false",
    "bool_parsing": "expected true or false",
    "string_type": "expected a string (in quotes)",
    "list_type": "expected a list",
    "dict_type": "expected a table",
    "model_type": "expected a table",
    "model_attributes_type": "expected a table",
    "finite_number": "expected a finite number (nan and inf are not allowed)",
    "missing": "missing: this key is required",
    "string_pattern_mismatch": "expected text without control characters (newlines, tabs)",
}


class Problem(typing.NamedTuple):
    """One validation problem: key path, message, the value found (or None), how many more."""

    path: str
    message: str
    found: Any
    more: int


def more_problems(count: int) -> str:
    """`` (and 2 more problems)``, or nothing."""
    return f" (and {count} more problem{'s' if count > 1 else ''})" if count else ""


def join_path(parts) -> str:
    """``('robots', 0, 'base')`` -> ``robots[0].base``."""
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else ("." if out else "") + str(part)
    return out


def model_in(annotation) -> type[BaseModel] | None:
    """The pydantic model inside an annotation (``X | None``, ``list[X]``, ``Annotated``)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        if not isinstance(arg, str | int | float | types.NoneType):
            found = model_in(arg)
            if found is not None:
                return found
    return None


def _walk(root: type[BaseModel], loc: tuple) -> tuple[tuple, type[BaseModel] | None, int]:
    """The real keys of a location, the model holding the last one, its first tag's index.

    A tag names a union member or a validator, not a key; ``len(loc)`` when there is none.
    The part after a ``dict[...]`` member's tag is a key of that table.
    """
    parts: list = []
    node: type[BaseModel] | None = root
    holder: type[BaseModel] | None = root
    tag = len(loc)
    for i, part in enumerate(loc):
        if isinstance(part, int) or (i and str(loc[i - 1]).startswith("dict[")):
            parts.append(part)  # a list index, or a key of a table of numbers (locked_joints)
        elif node is not None and part in node.model_fields:
            parts.append(part)
            holder = node
            node = model_in(node.model_fields[part].annotation)
        elif node is not None and i == len(loc) - 1 and part != node.__name__:  # unknown key
            parts.append(part)
            holder, node = node, None
        else:  # a union member's tag, or a validator's name: not a key
            tag = min(tag, i)
    return tuple(parts), holder, tag


def _describe(error: dict, holder: type[BaseModel] | None) -> str:
    kind, msg, ctx = error["type"], error["msg"], error.get("ctx") or {}
    if kind == "extra_forbidden":
        valid = ", ".join(holder.model_fields) if holder is not None else ""
        return "unknown key; check its spelling" + (f" (valid keys: {valid})" if valid else "")
    if kind == "value_error":
        return str(ctx.get("error", msg.removeprefix("Value error, ")))
    if kind in ("too_short", "too_long"):
        bound = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        word = "at least" if kind == "too_short" else "at most"
        if _exact_length(holder, error["loc"]) == bound:
            word = "exactly"
        if kind == "too_short" and bound == 1 and word == "at least":
            return "expected a non-empty list"
        return f"expected a list of {word} {bound} items"
    if kind in ("string_too_long", "string_too_short"):
        bound = ctx.get("max_length", ctx.get("min_length"))
        word = "at most" if kind == "string_too_long" else "at least"
        return f"expected {word} {bound} characters"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        bound = next(iter(ctx.values()), None)
        if isinstance(bound, float) and abs(bound) >= 1e9:
            return f"expected a number of magnitude at most {bound:.0e} (SI units)"
        word = {
            "greater_than": "greater than",
            "greater_than_equal": "at least",
            "less_than": "less than",
            "less_than_equal": "at most",
        }[kind]
        number = "a whole number" if isinstance(bound, int) else "a number"
        return f"expected {number} {word} {_number(bound)}"
    if kind in _TYPES:
        return _TYPES[kind]
    return "expected " + msg.removeprefix("Input should be ")


def _number(value) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e6:
        return str(int(value))
    return f"{value:g}" if isinstance(value, float) else shown(value)


def _exact_length(holder: type[BaseModel] | None, loc) -> int | None:
    """The length a list key must have exactly, if its field says so."""
    name = next((p for p in reversed(loc) if isinstance(p, str)), None)
    if holder is None or name not in holder.model_fields:
        return None
    bounds = {type(m).__name__: m for m in holder.model_fields[name].metadata}
    low, high = bounds.get("MinLen"), bounds.get("MaxLen")
    if low is not None and high is not None and low.min_length == high.max_length:
        return low.min_length
    return None


def first_problem(err: ValidationError, root: type[BaseModel], prefix: str = "") -> Problem:
    """The first problem of ``err`` (validated against model ``root``), as a :class:`Problem`.

    ``prefix`` is put before the path (``axes[0]``, for a table inside a bigger file).
    """
    errors = err.errors()
    walked = [_walk(root, tuple(e["loc"])) for e in errors]
    first, tag = tuple(errors[0]["loc"]), walked[0][2]
    # the first error, and the other members' errors of the union it belongs to
    group = [
        i
        for i, e in enumerate(errors)
        if tuple(e["loc"]) == first
        or (tag < len(first) and tuple(e["loc"])[:tag] == first[:tag] and walked[i][2] == tag)
    ]
    deepest = max(len(walked[i][0]) for i in group)
    chosen = [i for i in group if len(walked[i][0]) == deepest]
    texts: list[str] = []
    for i in chosen:
        text = _describe(errors[i], walked[i][1])
        if text not in texts:
            texts.append(text)
    message = texts[0] + "".join(
        " or " + t.removeprefix("expected ") for t in texts[1:] if t.startswith("expected ")
    )
    pick = errors[chosen[0]]
    found = pick.get("input")
    key = getattr((pick.get("ctx") or {}).get("error"), "key", None)
    if (
        pick["type"] in ("missing", "extra_forbidden")
        or (pick["type"] == "value_error" and key)  # its message says what it found
        or isinstance(found, dict | BaseModel)
    ):
        found = None
    path = join_path(walked[chosen[0]][0])
    if pick["type"] == "value_error" and key:
        path = f"{path}.{key}" if path else key
    if prefix:
        path = f"{prefix}.{path}" if path and not path.startswith("[") else prefix + path
    others = {walked[i][0] for i in range(len(errors)) if i not in group}
    return Problem(path or "(top level)", message, found, len(others))
