"""``coopadapt schema``: the JSON Schema of scenario or sweep files, for editors."""

from __future__ import annotations

import json
from pathlib import Path

import click

from coopadapt.cli.common import logging_options

__all__ = ["schema", "json_schema"]


def json_schema(kind: str) -> dict:
    """The JSON Schema (draft 2020-12) of a ``scenario`` or a ``sweep`` file."""
    if kind == "scenario":
        from coopadapt.scenario.reference import scenario_json_schema

        return scenario_json_schema()
    from coopadapt.sweep.spec import sweep_json_schema

    return sweep_json_schema()


@click.command()
@click.argument(
    "kind", required=False, default="scenario", type=click.Choice(["scenario", "sweep"])
)
@click.option(
    "--out",
    "out",
    type=click.Path(dir_okay=False),
    default=None,
    help="write it to this file (default: print it)",
)
@logging_options
def schema(kind: str, out: str | None) -> None:
    """Write the JSON Schema of KIND files: scenario (the default) or sweep.

    Editors complete and check TOML against it: with the Even Better TOML (Taplo) extension,
    a first line ``#:schema ./scenario.schema.json`` in a scenario file. The schema checks
    each key's spelling, type and range; the rules that tie keys together (a box needs a
    size, waypoint times increase, ...) are checked by ``coopadapt show FILE``.
    """
    from coopadapt.results import write_atomic

    text = json.dumps(json_schema(kind), indent=2) + "\n"
    if out is None:
        click.echo(text, nl=False)
        return
    try:
        write_atomic(Path(out), text)
    except OSError as err:
        from coopadapt.errors import CoopAdaptError

        raise CoopAdaptError(f"cannot write {out!r}: {err.strerror or err}") from None
    click.echo(f"wrote {out}")
