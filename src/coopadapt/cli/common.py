"""What the commands share: exit codes, the scenario path, logging and its flags."""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import click

__all__ = [
    "EXIT_CLAIM_FAILED",
    "EXIT_INPUT_ERROR",
    "EXIT_DIVERGED",
    "EXIT_INTERRUPTED",
    "configure_logging",
    "logging_options",
    "note_first_compile",
    "quiet_asked",
    "scenario_path",
]

EXIT_CLAIM_FAILED = 1
EXIT_INPUT_ERROR = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


def note_first_compile() -> None:
    """Say so when the numeric kernels are about to be compiled (once per installation)."""
    from coopadapt.progress import announce_compilation

    announce_compilation()


def _set_level(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    if not value:
        return
    other = ctx.meta.get("coopadapt.verbosity")
    if other is not None and other != param.name:
        raise click.UsageError("--verbose and --quiet cannot be given together", ctx)
    ctx.meta["coopadapt.verbosity"] = param.name
    configure_logging(logging.DEBUG if param.name == "verbose" else logging.WARNING)


def logging_options(command):
    """``-v/--verbose`` and ``-q/--quiet`` on a command: how much goes to stderr.

    The default shows notices (``coopadapt: ...``) and warnings; ``--verbose`` adds debug
    lines (timings, files written); ``--quiet`` keeps warnings and errors only, and no
    progress bar.
    """
    command = click.option(
        "-q",
        "--quiet",
        is_flag=True,
        expose_value=False,
        callback=_set_level,
        help="warnings and errors only; no progress bar",
    )(command)
    return click.option(
        "-v",
        "--verbose",
        is_flag=True,
        expose_value=False,
        callback=_set_level,
        help="also debug lines: timings, files written",
    )(command)


def quiet_asked() -> bool:
    """Whether the running command was given ``--quiet``."""
    ctx = click.get_current_context(silent=True)
    return ctx is not None and ctx.meta.get("coopadapt.verbosity") == "quiet"


def scenario_path(file: str | None) -> Path:
    """The scenario file a command reads: FILE, or the embedded default."""
    from coopadapt.scenario import DEFAULT_SCENARIO

    return DEFAULT_SCENARIO if file is None else Path(file)


class _OneLine(logging.Formatter):
    """``coopadapt: <notice>``, ``warning: <message>``, ``debug: <line>`` (``--verbose``)."""

    def format(self, record: logging.LogRecord) -> str:
        if record.levelno < logging.INFO:
            prefix = "debug"
        elif record.levelno < logging.WARNING:
            prefix = "coopadapt"
        else:
            prefix = record.levelname.lower()
        return f"{prefix}: {record.getMessage()}"


class _Stderr(logging.StreamHandler):
    """A stream handler on whatever ``sys.stderr`` is when it writes (tests swap it)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):  # StreamHandler.__init__ assigns it; the property ignores it
        pass


def configure_logging(level: int = logging.INFO) -> None:
    """Send the ``coopadapt`` loggers' records to stderr, one line each, from ``level`` up.

    The library only logs (``logging.getLogger("coopadapt.<module>")``): notices at INFO
    (a choice it made for the user), warnings at WARNING (a doubtful input); the command
    line shows them, a program that imports coopadapt decides for itself.
    """
    logger = logging.getLogger("coopadapt")
    logger.setLevel(level)
    if not any(getattr(h, "_coopadapt_cli", False) for h in logger.handlers):
        handler = _Stderr()
        handler.setFormatter(_OneLine())
        handler._coopadapt_cli = True
        logger.addHandler(handler)
        logger.propagate = False
