"""``coopadapt realtime``: the controller at a fixed rate against the plant in another process."""

from __future__ import annotations

import json
from pathlib import Path

import click

from coopadapt.cli.common import logging_options, note_first_compile, scenario_path

__all__ = ["realtime"]


@click.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
@click.option(
    "--cycles",
    type=click.IntRange(min=1),
    default=10_000,
    show_default=True,
    help="control periods to run",
)
@click.option(
    "--rate",
    type=click.FloatRange(min=1.0),
    default=1000.0,
    show_default=True,
    help="control rate (Hz); the plant steps once per period",
)
@click.option(
    "--spin-us",
    type=click.FloatRange(min=0.0),
    default=800.0,
    show_default=True,
    help="how long before a deadline the runner stops sleeping and spins (us)",
)
@click.option(
    "--robot-spin-us",
    type=click.FloatRange(min=0.0),
    default=None,
    help="the same for the simulated robot's ticks (us)  [default: the whole period, it "
    "never sleeps; with --priority, 80 % of it]",
)
@click.option(
    "--priority",
    type=click.IntRange(1, 99),
    default=None,
    help="SCHED_FIFO priority for both processes (needs the privilege; keep spins below "
    "the period with it: a FIFO process that never sleeps starves its CPU's kernel workers "
    "or is throttled 50 ms a second)",
)
@click.option(
    "--no-pin",
    is_flag=True,
    default=False,
    help="leave both processes on every CPU (default: one CPU each)",
)
@click.option(
    "--lockstep",
    is_flag=True,
    default=False,
    help="the robot waits for each torque instead of the clock (the offline numbers)",
)
@click.option(
    "--out", type=click.Path(dir_okay=False), default=None, help="also write the figures as JSON"
)
@logging_options
def realtime(file, cycles, rate, spin_us, robot_spin_us, priority, no_pin, lockstep, out) -> None:
    """Run FILE's controller every period against its plant in another process.

    Prints the controller's latency percentiles (reading a sample to writing its torque)
    and the fraction of missed deadlines; docs/realtime.md defines them.
    """
    from coopadapt.bench.realtime import describe, run_measured
    from coopadapt.realtime import at_rate
    from coopadapt.scenario import load_scenario

    scenario = at_rate(load_scenario(scenario_path(file)), rate)
    note_first_compile()
    report, figures = run_measured(
        scenario,
        cycles,
        lockstep=lockstep,
        pin=not no_pin,
        spin_s=spin_us * 1e-6,
        robot_spin_s=None if robot_spin_us is None else robot_spin_us * 1e-6,
        priority=priority,
    )
    for line in describe({"realtime_1khz": figures}):
        click.echo(line)
    if report.failure is not None:
        click.echo(f"warning: the run stopped early: {report.failure}", err=True)
    if out:
        Path(out).write_text(json.dumps(figures, indent=2) + "\n")
        click.echo(f"wrote {out}")
