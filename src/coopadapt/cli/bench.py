"""``coopadapt bench``: timings of the controller, the plant and the default run."""

from __future__ import annotations

from pathlib import Path

import click

from coopadapt.cli.common import (
    logging_options,
    note_first_compile,
)

__all__ = ["bench"]


@click.command()
@click.option(
    "--out",
    "out",
    type=click.Path(dir_okay=False),
    default=None,
    help="also write the figures as JSON",
)
@click.option(
    "--quick",
    is_flag=True,
    default=False,
    help="fewer samples and rounds, a 1 s default run, 0.2 s of work-precision",
)
@click.option(
    "--sweep",
    "sweep_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="also run this sweep on 1 and 2 workers (parallel efficiency)",
)
@logging_options
def bench(out: str | None, quick: bool, sweep_file: str | None) -> None:
    """Time the controller, the plant and the default run on this machine."""
    from coopadapt.bench import format_table, run_benchmarks, sweep_scaling, write_json

    note_first_compile()
    result = run_benchmarks(quick=quick)
    if sweep_file:
        result["sweep"] = sweep_scaling(sweep_file)
    click.echo(format_table(result))
    if out:
        write_json(result, Path(out))
        click.echo(f"wrote {out}")
