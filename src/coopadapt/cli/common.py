"""What the commands share: exit codes, the scenario path, the first-compile notice."""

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
    "note_first_compile",
    "scenario_path",
]

EXIT_CLAIM_FAILED = 1
EXIT_INPUT_ERROR = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


def note_first_compile(quiet: bool) -> None:
    """Say so when the numeric kernels are about to be compiled (once per installation)."""
    from coopadapt.kernels import compiled_cache_present

    if not quiet and not compiled_cache_present():
        click.echo(
            "coopadapt: compiling its numeric kernels (first run after installing: about a "
            "minute on 2 cores; cached afterwards)",
            err=True,
        )


def scenario_path(file: str | None) -> Path:
    """The scenario file a command reads: FILE, or the embedded default."""
    from coopadapt.scenario import DEFAULT_SCENARIO

    return DEFAULT_SCENARIO if file is None else Path(file)


class _OneLine(logging.Formatter):
    """``coopadapt: <notice>`` for information, ``warning: <message>`` for warnings."""

    def format(self, record: logging.LogRecord) -> str:
        prefix = "coopadapt" if record.levelno < logging.WARNING else record.levelname.lower()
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
