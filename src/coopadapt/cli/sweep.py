"""``coopadapt sweep``: a parameter study on Dask (``--quiet``: no bar, no Dask logs)."""

from __future__ import annotations

import sys

import click

from coopadapt.cli.common import (
    EXIT_INTERRUPTED,
    logging_options,
    note_first_compile,
    quiet_asked,
)
from coopadapt.interrupts import shielded

__all__ = ["sweep"]


@click.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option(
    "--out",
    "out",
    type=click.Path(file_okay=False),
    required=True,
    help="sweep folder (a second run on it resumes)",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=2,
    show_default=True,
    help="LocalCluster worker processes",
)
@click.option("--scheduler", default=None, help="address of an existing Dask scheduler")
@click.option(
    "--keep-runs",
    is_flag=True,
    default=False,
    help="keep each case's run folder in OUT/runs (sent back from the workers)",
)
@logging_options
def sweep(file: str, out: str, workers: int, scheduler: str | None, keep_runs: bool) -> None:
    """Run a parameter sweep FILE on Dask, one task per case, into OUT."""
    try:
        with shielded(give_up_after=3):  # a Ctrl-C now is raised after the imports
            from tqdm import tqdm

            from coopadapt.sweep import check_cases, load_sweep, run_sweep

            spec = load_sweep(file)
            check_cases(spec)  # every case's scenario valid, before the folder is made
    except KeyboardInterrupt:
        click.echo("interrupted before the sweep started: nothing written", err=True)
        sys.exit(EXIT_INTERRUPTED)
    quiet = quiet_asked()  # no progress bar, no Dask logs
    note_first_compile()
    bar = tqdm(unit="case", disable=quiet)

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    try:
        rows = run_sweep(
            spec,
            out,
            workers=workers,
            scheduler=scheduler,
            keep_runs=keep_runs,
            progress=progress,
            quiet=quiet,
        )
    except KeyboardInterrupt:
        bar.close()
        click.echo(
            f"interrupted: finished cases are kept in {out}/cases; run again to resume", err=True
        )
        sys.exit(EXIT_INTERRUPTED)
    bar.close()
    counts: dict[str, int] = {}
    for row in rows:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    click.echo(
        f"{len(rows)} cases in {out}/results.parquet: "
        + ", ".join(f"{n} {status}" for status, n in sorted(counts.items()))
    )
