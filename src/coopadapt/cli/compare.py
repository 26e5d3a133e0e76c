"""``coopadapt compare``: every controller on a set of scenarios, one table and one figure."""

from __future__ import annotations

import sys

import click

from coopadapt.cli.common import (
    EXIT_INTERRUPTED,
    logging_options,
    note_first_compile,
    quiet_asked,
)

__all__ = ["compare"]


@click.command()
@click.argument("scenarios", nargs=-1, type=click.Path(dir_okay=False))
@click.option(
    "--variants",
    default="all",
    show_default=True,
    help="comma-separated controller variants, or 'all' (every registered one)",
)
@click.option(
    "--out",
    "out",
    type=click.Path(file_okay=False),
    required=True,
    help="comparison folder (a second run on it resumes)",
)
@click.option("--workers", type=click.IntRange(min=1), default=2, show_default=True)
@click.option(
    "--duration",
    type=click.FloatRange(min=0.0, min_open=True),
    default=None,
    help="shorten every scenario to this many seconds",
)
@logging_options
def compare(
    scenarios: tuple[str, ...],
    variants: str,
    out: str,
    workers: int,
    duration: float | None,
) -> None:
    """Run every controller variant on SCENARIOS into OUT: comparison.md, .csv and .png.

    Without SCENARIOS: the default run, the three-arm plate, the payload change and two
    faults (torque limits, sensor noise), from the repository's scenarios/ folder.
    """
    from tqdm import tqdm

    from coopadapt.comparison import DEFAULT_SCENARIOS, compare, comparison_cases, describe
    from coopadapt.control import CONTROLLER_VARIANTS

    chosen = (
        list(CONTROLLER_VARIANTS)
        if variants.strip() == "all"
        else [v.strip() for v in variants.split(",") if v.strip()]
    )
    paths = list(scenarios) or list(DEFAULT_SCENARIOS)
    comparison_cases(paths, chosen, duration)  # refuse bad input before the folder exists
    quiet = quiet_asked()  # no progress bar, no Dask logs
    note_first_compile()
    bar = tqdm(unit="run", disable=quiet)

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    try:
        rows = compare(
            paths, chosen, out, workers=workers, duration=duration, progress=progress,
            quiet=quiet,
        )  # fmt: skip
    except KeyboardInterrupt:
        bar.close()
        click.echo(f"interrupted: finished runs are kept in {out}/cases; run again", err=True)
        sys.exit(EXIT_INTERRUPTED)
    bar.close()
    click.echo(
        f"{describe(rows)}; the table is {out}/comparison.md, the figure {out}/comparison.png"
    )
