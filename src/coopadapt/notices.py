"""Notices held while a scenario is built: shown when it is accepted, dropped when refused.

Building a scenario makes choices for the user and checks its inputs as it goes (a grasp
frame chosen, an initial guess found, a gain near its sampled-loop limit), and can still
refuse the input afterwards. A refused input must read as one line: the error, not the
notices of a run that will never happen. :func:`held_notices` holds every record of the
``coopadapt`` loggers while its block runs, passes them on, in order, when the block
succeeds and drops them when it raises.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["held_notices"]


class _Held(logging.Handler):
    """Keeps the records it is given."""

    def __init__(self) -> None:
        super().__init__(logging.NOTSET)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@contextmanager
def held_notices() -> Iterator[None]:
    """Hold the ``coopadapt`` loggers' records until the block ends; drop them if it raises.

    The records pass on through the ``coopadapt`` logger as they would have (its handlers,
    then the root logger's when it propagates). Nested blocks hold until the outermost ends.
    Not for builds in several threads at once (the logger's handlers are swapped).
    """
    logger = logging.getLogger("coopadapt")
    if any(isinstance(h, _Held) for h in logger.handlers):  # an outer block holds them
        yield
        return
    handlers, propagate = list(logger.handlers), logger.propagate
    held = _Held()
    logger.handlers, logger.propagate = [held], False
    try:
        yield
    finally:
        logger.handlers, logger.propagate = handlers, propagate
    for record in held.records:  # the block succeeded
        logger.handle(record)
