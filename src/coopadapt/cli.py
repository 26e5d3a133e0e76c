"""The ``coopadapt`` command line: ``run``, ``verify``, ``show``, ``robots``, ``bench``.

Built on click (a well-kept CLI library: subcommands, typed options, help, exit codes) and
tqdm (progress bars). Exit codes: 0 success, 1 a claim failed (``verify``), 2 bad input (a
one-line message, never a traceback), 3 numerical divergence (data kept up to that point),
130 interrupted (a valid partial ``trajectory.h5`` is kept).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from coopadapt.errors import CoopAdaptError

EXIT_CLAIM_FAILED = 1
EXIT_INPUT_ERROR = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


class _InputError(click.ClickException):
    exit_code = EXIT_INPUT_ERROR

    def show(self, file=None):
        click.echo(f"error: {self.message}", err=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="coopadapt")
def cli() -> None:
    """Adaptive control of redundant robots in cooperative manipulation."""


@cli.command()
def robots() -> None:
    """List the built-in robot models."""
    from coopadapt.model.library import BUILTIN_ROBOTS

    width = max(len(n) for n in BUILTIN_ROBOTS)
    for name, text in BUILTIN_ROBOTS.items():
        click.echo(f"{name:<{width}}  {text}")


def _note_first_compile(quiet: bool) -> None:
    """Say so when the numeric kernels are about to be compiled (once per installation)."""
    from coopadapt.kernels import compiled_cache_present

    if not quiet and not compiled_cache_present():
        click.echo(
            "coopadapt: compiling its numeric kernels (first run after installing: about a "
            "minute on 2 cores; cached afterwards)",
            err=True,
        )


def _scenario_path(file: str | None) -> Path:
    from coopadapt.scenario import DEFAULT_SCENARIO

    return DEFAULT_SCENARIO if file is None else Path(file)


@cli.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
def show(file: str | None) -> None:
    """Print the resolved scenario (defaults filled in) of FILE, or of the default."""
    import tomli_w

    from coopadapt.scenario import load_scenario

    scenario = load_scenario(_scenario_path(file))
    click.echo(tomli_w.dumps(scenario.resolved()), nl=False)


def _summary_table(summary: dict) -> str:
    rows = [
        ("final tracking error", f"{summary['final_error']:.3g} m, rad"),
        ("peak tracking error", f"{summary['peak_error']:.3g} m, rad"),
        ("final internal-force error", f"{summary['final_internal_force_error_N']:.3g} N"),
        (
            "load mass estimate / truth",
            f"{summary['final_load_mass_estimate_kg']:.3f} / {summary['load_mass_kg']:.3f} kg",
        ),
        ("peak torque", f"{summary['peak_torque']:.3g} N m"),
        ("max grasp residual", f"{summary['max_grasp_residual']:.2g} m, rad"),
    ]
    if summary.get("real_time_factor"):
        rows.append(("real-time factor", f"{summary['real_time_factor']:.2f}"))
    for name, claim in summary["claims"].items():
        verdict = {True: "pass", False: "FAIL", None: "n/a"}[claim["passed"]]
        rows.append((name, f"{verdict:4s}  {claim['detail']}"))
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"  {a:<{width}}  {b}" for a, b in rows)


@cli.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
@click.option(
    "--out",
    "out",
    type=click.Path(file_okay=False),
    default=None,
    help="results folder (default: runs/<scenario file name>)",
)
@click.option("--animate", is_flag=True, default=False, help="also write animation.gif")
@click.option("--no-report", is_flag=True, default=False, help="skip report.png")
@click.option("--quiet", is_flag=True, default=False, help="no progress bar")
def run(file: str | None, out: str | None, animate: bool, no_report: bool, quiet: bool) -> None:
    """Run FILE (a scenario TOML), or the embedded default scenario."""
    from tqdm import tqdm

    from coopadapt.api import simulate
    from coopadapt.scenario import load_scenario

    path = _scenario_path(file)
    scenario = load_scenario(path)
    out_dir = Path(out) if out else Path("runs") / (path.stem if file else "default")
    _note_first_compile(quiet)
    bar = tqdm(
        total=scenario.simulation.duration,
        unit="s sim",
        disable=quiet,
        bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s [{elapsed}<{remaining}]",
    )
    last = [0.0]
    started = [False]  # whether the closed loop (and its trajectory.h5) has begun

    def progress(t: float) -> None:
        started[0] = True
        t = min(t, bar.total)  # the last period can overshoot the total by round-off
        bar.update(t - last[0])
        last[0] = t

    try:
        result = simulate(
            scenario,
            out_dir,
            progress=progress,
            report=False if no_report else None,
            animate=True if animate else None,
        )
    except KeyboardInterrupt:
        bar.close()
        if started[0]:
            message = f"interrupted: the partial trajectory is in {out_dir / 'trajectory.h5'}"
        else:
            message = f"interrupted before the first control period ended: no samples in {out_dir}"
        click.echo(message, err=True)
        sys.exit(EXIT_INTERRUPTED)
    bar.close()
    click.echo(f"{scenario.name}: results in {out_dir}/")
    click.echo(_summary_table(result.summary))
    if result.failure:
        click.echo(f"diverged: {result.failure}; the data up to then are in {out_dir}/", err=True)
        sys.exit(EXIT_DIVERGED)


@cli.command()
@click.argument("directory", type=click.Path(file_okay=False))
def verify(directory: str) -> None:
    """Recompute the paper's claims from DIRECTORY/trajectory.h5; exit 1 if one fails."""
    from coopadapt.results import judge, read_trajectory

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


@cli.command()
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
@click.option("--keep-runs", is_flag=True, default=False, help="keep each case's run folder")
@click.option("--quiet", is_flag=True, default=False, help="no progress bar")
def sweep(
    file: str, out: str, workers: int, scheduler: str | None, keep_runs: bool, quiet: bool
) -> None:
    """Run a parameter sweep FILE on Dask, one task per case, into OUT."""
    from tqdm import tqdm

    from coopadapt.sweep import load_sweep, run_sweep

    spec = load_sweep(file)
    _note_first_compile(quiet)
    bar = tqdm(unit="case", disable=quiet)

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    try:
        rows = run_sweep(
            spec, out, workers=workers, scheduler=scheduler, keep_runs=keep_runs, progress=progress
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


@cli.command()
@click.option(
    "--out",
    "out",
    type=click.Path(dir_okay=False),
    default=None,
    help="also write the figures as JSON",
)
@click.option("--quick", is_flag=True, default=False, help="fewer samples, a 1 s default run")
@click.option(
    "--sweep",
    "sweep_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="also run this sweep on 1 and 2 workers (parallel efficiency)",
)
def bench(out: str | None, quick: bool, sweep_file: str | None) -> None:
    """Time the controller, the plant and the default run on this machine."""
    from coopadapt.bench import format_table, run_benchmarks, sweep_scaling, write_json

    _note_first_compile(False)
    result = run_benchmarks(quick=quick)
    if sweep_file:
        result["sweep"] = sweep_scaling(sweep_file)
    click.echo(format_table(result))
    if out:
        write_json(result, Path(out))
        click.echo(f"wrote {out}")


def main() -> None:
    """Entry point: our errors become one line on stderr and exit code 2."""
    try:
        cli.main(standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except KeyboardInterrupt:
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except click.ClickException as err:
        err.show()
        sys.exit(err.exit_code)
    except CoopAdaptError as err:
        click.echo(f"error: {err}", err=True)
        sys.exit(EXIT_INPUT_ERROR)
    except click.exceptions.Exit as err:
        sys.exit(err.exit_code)
    except SystemError as err:  # Ctrl-C inside a compiled kernel's call surfaces as this
        if not isinstance(err.__cause__, KeyboardInterrupt):
            raise
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
