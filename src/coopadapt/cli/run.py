"""``coopadapt run``: one scenario, with a progress bar and a summary table."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from coopadapt.cli.common import (
    EXIT_DIVERGED,
    EXIT_INTERRUPTED,
    logging_options,
    quiet_asked,
    scenario_path,
)
from coopadapt.errors import CoopAdaptError
from coopadapt.interrupts import shielded

__all__ = ["run", "OverrideError", "apply_overrides"]


class OverrideError(CoopAdaptError, ValueError):
    """A ``-s KEY=VALUE`` that cannot be applied: the option as given, and why."""

    def __init__(self, given: str, problem: str):
        self.given = given
        super().__init__(f"-s {given}: {problem}")


def apply_overrides(scenario, assignments: tuple[str, ...]):
    """The scenario with each ``KEY=VALUE`` set (dotted keys, TOML values), validated."""
    from coopadapt.scenario import ScenarioError
    from coopadapt.scenario.keys import DottedKeyError, parse_assignment

    updates = {}
    for given in assignments:
        try:
            key, value = parse_assignment(given)
        except DottedKeyError as err:
            raise OverrideError(given, err.problem) from None
        updates[key] = value
    if not updates:
        return scenario
    try:
        return scenario.with_updates(updates)
    except ScenarioError as err:
        given = next((g for g in assignments if g.partition("=")[0].strip() == err.path), None)
        raise OverrideError(given or ", ".join(assignments), str(err)) from None


def _summary_table(summary: dict) -> str:
    commanded = summary.get("peak_torque_commanded", summary["peak_torque"])
    torque = f"{commanded:.3g} / {summary.get('peak_torque_applied', commanded):.3g} N m"
    if summary.get("torque_limit_max") is not None:
        torque += (
            f" (limits up to {summary['torque_limit_max']:.3g} N m, clipped at "
            f"{summary.get('torque_clipped_samples', 0)} samples)"
        )
    rows = [
        ("final tracking error", f"{summary['final_error']:.3g} m, rad"),
        ("peak tracking error", f"{summary['peak_error']:.3g} m, rad"),
        ("final internal-force error", f"{summary['final_internal_force_error_N']:.3g} N"),
        (
            "load mass estimate / truth",
            f"{summary['final_load_mass_estimate_kg']:.3f} / {summary['load_mass_kg']:.3f} kg",
        ),
        ("peak torque, commanded / applied", torque),
        ("max grasp residual", f"{summary['max_grasp_residual']:.2g} m, rad"),
    ]
    if summary.get("real_time_factor"):
        rows.append(("real-time factor", f"{summary['real_time_factor']:.2f}"))
    labels = {"holds": "holds", "fails": "FAILS", "known_not_to_hold": "known"}
    for name, claim in summary["claims"].items():
        status = claim.get("status") or {True: "holds", False: "fails"}.get(claim["passed"], "")
        rows.append((name, f"{labels.get(status, 'n/a'):5s}  {claim['detail']}"))
        if status == "known_not_to_hold":
            rows.append(("", f"       why: {claim['reason']} (see {claim['doc']})"))
        elif claim.get("reason") and not claim["detail"].startswith("not applicable"):
            rows.append(("", f"       not applicable: {claim['reason']}"))
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"  {a:<{width}}  {b}" for a, b in rows)


@click.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
@click.option(
    "--out",
    "out",
    type=click.Path(file_okay=False),
    default=None,
    help="results folder (default: runs/<scenario file name>); it must not hold files",
)
@click.option(
    "--force",
    is_flag=True,
    default=False,
    help="replace a results folder that holds files (as a whole, when the run ends)",
)
@click.option(
    "--animate",
    is_flag=True,
    default=False,
    help="also write animation.mp4 (the robots' meshes; `coopadapt render` for a GIF)",
)
@click.option("--no-report", is_flag=True, default=False, help="skip report.png")
@click.option(
    "-s",
    "--set",
    "assignments",
    multiple=True,
    metavar="KEY=VALUE",
    help="set a scenario key (dotted, as in sweeps; a TOML value), e.g. -s controller.k_r=5 "
    "-s controller.k_o=[40,40,40,4,4,4]; repeatable",
)
@logging_options
def run(
    file: str | None,
    out: str | None,
    force: bool,
    animate: bool,
    no_report: bool,
    assignments: tuple[str, ...],
) -> None:
    """Run FILE (a scenario TOML), or the embedded default scenario."""
    try:
        with shielded(give_up_after=3):  # a Ctrl-C now is raised after the imports (see there)
            from coopadapt.api import simulate
            from coopadapt.scenario import load_scenario

            path = scenario_path(file)
            scenario = apply_overrides(load_scenario(path), assignments)
    except KeyboardInterrupt:
        click.echo("interrupted before the run started: nothing written", err=True)
        sys.exit(EXIT_INTERRUPTED)
    out_dir = Path(out) if out else Path("runs") / (path.stem if file else "default")
    started = time.time()
    try:
        result = simulate(
            scenario,
            out_dir,
            force=force,
            progress=not quiet_asked(),
            report=False if no_report else None,
            animate=True if animate else None,
        )
    except KeyboardInterrupt:
        click.echo(_interrupted_message(out_dir, started), err=True)
        sys.exit(EXIT_INTERRUPTED)
    click.echo(f"{scenario.name}: results in {out_dir}/")
    if result.summary["samples"]:
        click.echo(_summary_table(result.summary))
    if result.failure:
        click.echo(f"diverged: {result.failure}; the data up to then are in {out_dir}/", err=True)
        sys.exit(EXIT_DIVERGED)


def _interrupted_message(out_dir: Path, started: float) -> str:
    """One line: what an interrupted run left behind (``started``: the command's start)."""
    from coopadapt.errors import CoopAdaptError
    from coopadapt.results import trajectory_status

    path = out_dir / "trajectory.h5"
    try:
        status = trajectory_status(path)
        written = path.stat().st_mtime >= started - 0.05  # (file clocks are coarse)
    except (CoopAdaptError, OSError):
        return "interrupted before the run started: nothing written"
    if not written:  # the folder holds an earlier run (--force)
        return f"interrupted before the run started: {out_dir} is as it was"
    if status.failure != "interrupted":
        return f"interrupted after the run ended: {path} is whole, the summary may be missing"
    held = (
        f"{status.samples} samples up to t = {status.last_time:.4g} s"
        if status.samples
        else ("no samples yet")
    )
    return f"interrupted: {path} holds the partial run ({held})"
