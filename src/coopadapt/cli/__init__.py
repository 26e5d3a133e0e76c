"""The ``coopadapt`` command line: ``run``, ``verify``, ``show``, ``robots``, ``sweep``, ``bench``.

And ``compare`` (every controller on a set of scenarios), ``render`` (the animation of
a results folder), ``view`` (the browser viewer) and ``schema`` (the JSON Schema of
scenario and sweep files). Every command takes ``--verbose`` and ``--quiet``
(:func:`coopadapt.cli.common.logging_options`).

Built on click (a well-kept CLI library: subcommands, typed options, help, exit codes) and
tqdm (progress bars). Exit codes: 0 success, 1 a claim failed (``verify``), 2 bad input (a
one-line message, never a traceback), 3 numerical divergence (data kept up to that point),
130 interrupted (a valid partial ``trajectory.h5`` is kept).
"""

from __future__ import annotations

import signal
import sys

import click

from coopadapt.cli.bench import bench
from coopadapt.cli.common import EXIT_INPUT_ERROR, EXIT_INTERRUPTED, configure_logging
from coopadapt.cli.compare import compare
from coopadapt.cli.realtime import realtime
from coopadapt.cli.render import render
from coopadapt.cli.robots import robots
from coopadapt.cli.run import run
from coopadapt.cli.schema import schema
from coopadapt.cli.show import show
from coopadapt.cli.sweep import sweep
from coopadapt.cli.verify import verify
from coopadapt.cli.view import view
from coopadapt.errors import CoopAdaptError
from coopadapt.interrupts import caused_by_interrupt, interrupted, orderly_interrupts

__all__ = ["cli", "main"]

_HELP_ASKED = getattr(click.exceptions, "NoArgsIsHelpError", ())  # click >= 8.2


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="coopadapt")
def cli() -> None:
    """Adaptive control of redundant robots in cooperative manipulation."""


for _command in (run, verify, show, schema, robots, sweep, compare, bench, render, view, realtime):
    cli.add_command(_command)


def main() -> None:
    """Entry point: our errors become one line on stderr and exit code 2.

    A Ctrl-C anywhere (also while starting up) ends with one line and exit code 130, and
    never goes unnoticed: a run that finished although a SIGINT arrived exits 130 too.
    """
    try:
        with orderly_interrupts():
            try:
                _main()
            except BaseException as err:
                if not interrupted() or getattr(err, "code", None) == EXIT_INTERRUPTED:
                    raise
                click.echo("interrupted", err=True)
                sys.exit(EXIT_INTERRUPTED)
        if interrupted():
            click.echo("interrupted", err=True)
            sys.exit(EXIT_INTERRUPTED)
    finally:
        if interrupted():  # the process is ending: another Ctrl-C must not kill its exit
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def _main() -> None:
    configure_logging()
    try:
        cli.main(standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except KeyboardInterrupt:
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except click.UsageError as err:  # one line, like every other refusal
        if isinstance(err, _HELP_ASKED):  # bare ``coopadapt``: the help is the answer
            err.show()
            sys.exit(err.exit_code)
        command = err.ctx.command_path if err.ctx is not None else "coopadapt"
        click.echo(f"error: {err.format_message()} (see '{command} --help')", err=True)
        sys.exit(err.exit_code)
    except click.ClickException as err:
        err.show()
        sys.exit(err.exit_code)
    except CoopAdaptError as err:
        click.echo(f"error: {err}", err=True)
        sys.exit(EXIT_INPUT_ERROR)
    except click.exceptions.Exit as err:
        sys.exit(err.exit_code)
    except SystemError as err:  # Ctrl-C inside a compiled kernel's call surfaces as this
        if not caused_by_interrupt(err):
            raise
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
