"""``coopadapt show``: a scenario with every default filled in."""

from __future__ import annotations

import click

from coopadapt.cli.common import (
    scenario_path,
)

__all__ = ["show"]


@click.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
def show(file: str | None) -> None:
    """Print the resolved scenario (defaults filled in) of FILE, or of the default.

    The scenario is also built (robots, closure, controller: milliseconds), so a file that
    ``run`` would refuse is refused here too.
    """
    import tomli_w

    from coopadapt.scenario import build, load_scenario

    scenario = load_scenario(scenario_path(file))
    build(scenario)
    click.echo(tomli_w.dumps(scenario.resolved()), nl=False)
