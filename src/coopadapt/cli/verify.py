"""``coopadapt verify``: the paper's claims recomputed from a results folder."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from coopadapt.cli.common import (
    EXIT_CLAIM_FAILED,
)

__all__ = ["verify"]


@click.command()
@click.argument("directory", type=click.Path(file_okay=False))
def verify(directory: str) -> None:
    """Recompute the paper's claims from DIRECTORY/trajectory.h5; exit 1 if one fails."""
    from coopadapt.results import judge, read_trajectory, trajectory_status

    status = trajectory_status(Path(directory) / "trajectory.h5")
    if status.state != "complete":
        click.echo(status.describe())
    if not status.samples:
        sys.exit(EXIT_CLAIM_FAILED)  # nothing to judge
    data = read_trajectory(Path(directory) / "trajectory.h5")
    claims = judge(data)
    failed = False
    for name, claim in claims.items():
        verdict = {True: "pass", False: "FAIL", None: "n/a"}[claim.passed]
        click.echo(f"{name:13s} {verdict:4s}  {claim.detail}")
        failed |= claim.passed is False
    summary_path = Path(directory) / "summary.json"
    if summary_path.is_file():
        recorded = json.loads(summary_path.read_text())["claims"]
        for name, claim in claims.items():
            if name in recorded and recorded[name]["passed"] != claim.passed:
                click.echo(
                    f"warning: summary.json says {name} "
                    f"{recorded[name]['passed']}, recomputed {claim.passed}",
                    err=True,
                )
    sys.exit(EXIT_CLAIM_FAILED if failed else 0)
