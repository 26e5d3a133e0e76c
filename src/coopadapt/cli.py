"""The ``coopadapt`` command line.

Built on click (a well-kept, widely used CLI library): subcommands, typed options, help
text and exit codes without hand-written argument parsing.
"""

from __future__ import annotations

import sys

import click
import numpy as np

from coopadapt.errors import CoopAdaptError
from coopadapt.model.library import BUILTIN_ROBOTS, load_robot

EXIT_INPUT_ERROR = 2


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="coopadapt")
def cli() -> None:
    """Adaptive control of redundant robots in cooperative manipulation."""


@cli.command()
def robots() -> None:
    """List the built-in robot models."""
    width = max(len(n) for n in BUILTIN_ROBOTS)
    for name, text in BUILTIN_ROBOTS.items():
        click.echo(f"{name:<{width}}  {text}")


@cli.command()
def run() -> None:
    """Check the models of the built-in robots (the full job comes with the scenarios)."""
    for name in BUILTIN_ROBOTS:
        robot = load_robot(name)
        data = robot.create_data()
        rng = np.random.default_rng(0)
        q = rng.uniform(robot.lower_limits, robot.upper_limits)
        v, a = rng.standard_normal((2, robot.nv))
        y = robot.regressor(data, q, v, v, a)
        ref = robot.mass_matrix(data, q) @ a + robot.bias_torque(data, q, v)
        err = np.linalg.norm(y @ robot.parameters - ref) / np.linalg.norm(ref)
        click.echo(
            f"{name:<13} n = {robot.nv}  task = {robot.task.name:<18} "
            f"|Y_r P - (D a + C v + G)| / |D a + C v + G| = {err:.1e}"
        )


def main() -> None:
    """Entry point: run the CLI, turning our errors into one line and exit code 2."""
    try:
        cli.main(standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("interrupted", err=True)
        sys.exit(130)
    except click.ClickException as err:
        err.show()
        sys.exit(err.exit_code)
    except CoopAdaptError as err:
        click.echo(f"error: {err}", err=True)
        sys.exit(EXIT_INPUT_ERROR)
