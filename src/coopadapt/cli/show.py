"""``coopadapt show``: a scenario with every default filled in, or every key of the schema."""

from __future__ import annotations

import click

from coopadapt.cli.common import logging_options, scenario_path

__all__ = ["show", "format_reference"]


def format_reference() -> str:
    """Every scenario key: its type, default (or ``required``), unit, and what it is."""
    from coopadapt.scenario.reference import key_reference

    lines = []
    for doc in key_reference():
        if doc.required:
            default = "required"
        elif doc.default is None:
            default = "" if doc.type == "table" else "optional"
        else:
            default = f"default {doc.default}"
        head = "  ".join(part for part in (doc.key, doc.type, default) if part)
        lines.append(head + (f"  [{doc.unit}]" if doc.unit else ""))
        lines.append(f"    {doc.description}")
    return "\n".join(lines)


@click.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
@click.option(
    "--all",
    "every_key",
    is_flag=True,
    default=False,
    help="list every key of a scenario file instead: type, default, unit, description",
)
@logging_options
def show(file: str | None, every_key: bool) -> None:
    """Print the resolved scenario (defaults filled in) of FILE, or of the default.

    The scenario is also built (robots, closure, controller: milliseconds), so a file that
    ``run`` would refuse is refused here too. With ``--all``, every key a scenario file can
    hold, those without a default too (``coopadapt schema`` writes them for editors).
    """
    if every_key:
        if file is not None:
            raise click.UsageError("--all lists the keys of every scenario file; give no FILE")
        click.echo(format_reference())
        return
    import tomli_w

    from coopadapt.scenario import build, load_scenario

    scenario = load_scenario(scenario_path(file))
    build(scenario)
    click.echo(tomli_w.dumps(scenario.resolved()), nl=False)
