"""``coopadapt verify``: the paper's claims recomputed from a results folder."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import click

from coopadapt.cli.common import EXIT_CLAIM_FAILED, EXIT_DIVERGED, EXIT_INPUT_ERROR, logging_options

__all__ = ["verify", "STATUS_LABELS"]

_log = logging.getLogger("coopadapt.cli")

STATUS_LABELS = {
    "holds": "holds",
    "fails": "FAILS",
    "known_not_to_hold": "known",
    "not_applicable": "n/a",
}


@click.command()
@click.argument("directory", type=click.Path(file_okay=False))
@click.option(
    "--literal",
    is_flag=True,
    default=False,
    help="judge the paper's claims as it states them, whatever the run's conditions "
    "(faults, noise, known limits): no 'known' or assumption-based 'n/a'",
)
@logging_options
def verify(directory: str, literal: bool) -> None:
    """Recompute the paper's claims from DIRECTORY/trajectory.h5.

    Each claim holds, FAILS, is known not to hold here (with the doc section) or does not
    apply (with the assumption the run violates). Exit code 1 if a claim that should hold
    under the run's conditions fails (with --literal: any claim that fails), 3 if the run
    diverged and nothing failed, 2 if there is nothing to judge.
    """
    from coopadapt.results import judge, read_trajectory, trajectory_status
    from coopadapt.results.summary import quiet_numerics

    path = Path(directory) / "trajectory.h5"
    status = trajectory_status(path)  # the reader's one line on a partial run
    if status.state != "complete":
        click.echo(status.describe())
    if not status.samples:
        click.echo(
            f"error: {path} holds no samples (the run stopped before its first control "
            "period): nothing to judge",
            err=True,
        )
        sys.exit(EXIT_INPUT_ERROR)
    diverged = status.state == "diverged"
    data = read_trajectory(path)
    with quiet_numerics():  # a diverged run's overflowed numbers are measured as they are
        claims = judge(data, literal=literal)
    failed = False
    for name, claim in claims.items():
        click.echo(f"{name:13s} {STATUS_LABELS[claim.status]:5s}  {claim.detail}")
        if claim.reason and claim.status == "known_not_to_hold":
            click.echo(f"{'':13s} {'':5s}  why: {claim.reason} (see {claim.doc})")
        elif claim.reason and not claim.detail.startswith("not applicable"):
            click.echo(f"{'':13s} {'':5s}  not applicable: {claim.reason}")
        failed |= claim.status == "fails"
    summary_path = Path(directory) / "summary.json"
    if summary_path.is_file() and not literal:
        recorded = json.loads(summary_path.read_text()).get("claims", {})
        for name, claim in claims.items():
            old = recorded.get(name, {})
            said = old.get("status", old.get("passed"))
            now = claim.status if "status" in old else claim.passed
            if name in recorded and said != now:
                _log.warning("summary.json says %s %s, recomputed %s", name, said, now)
    sys.exit(EXIT_CLAIM_FAILED if failed else EXIT_DIVERGED if diverged else 0)
