"""Orderly Ctrl-C: the first SIGINT stops the work, the cleanup that follows cannot be broken.

Python's default SIGINT handler raises ``KeyboardInterrupt`` wherever the main thread is,
also inside the ``except``/``finally`` code that closes a results file, so a second Ctrl-C
a few milliseconds after the first could leave a file half-closed. Inside
:func:`orderly_interrupts` the handler raises ``KeyboardInterrupt`` once; later SIGINTs are
only counted. Code that must not be cut short (closing ``trajectory.h5``, moving a results
folder into place) runs inside :func:`shielded`: a SIGINT arriving there is held and raised
when the shielded block ends. :func:`interrupted` tells whether a SIGINT arrived at all,
so a caller can refuse to report success after one (a Ctrl-C is never swallowed); a
command for which Ctrl-C is the normal way to stop (a viewer) calls :func:`handled`.

Signal handlers belong to the main thread: elsewhere (a Dask worker's thread) both context
managers do nothing.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["orderly_interrupts", "shielded", "interrupted", "handled", "caused_by_interrupt"]


class _State:
    count = 0  # SIGINTs received inside orderly_interrupts
    raised = False  # whether one has been raised as KeyboardInterrupt
    shield = 0  # depth of shielded blocks
    held = False  # a SIGINT arrived inside a shielded block and is not raised yet
    depth = 0  # depth of orderly_interrupts scopes
    give_up_after: int | None = None  # the SIGINT count that ends the process at once


def _handler(signum, frame) -> None:
    _State.count += 1
    if _State.give_up_after is not None and _State.count >= _State.give_up_after:
        os.write(2, b"interrupted\n")
        os._exit(130)
    if _State.raised:
        return
    if _State.shield:
        _State.held = True
        return
    _State.raised = True
    raise KeyboardInterrupt


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def orderly_interrupts() -> Iterator[None]:
    """Within this block, the first SIGINT raises ``KeyboardInterrupt`` and later ones wait.

    Nested blocks share the outer one's state; the previous handler is restored on exit.
    """
    if not _main_thread():
        yield
        return
    if _State.depth:
        _State.depth += 1
        try:
            yield
        finally:
            _State.depth -= 1
        return
    previous = signal.signal(signal.SIGINT, _handler)
    _State.count, _State.raised, _State.shield, _State.held = 0, False, 0, False
    _State.give_up_after = None
    _State.depth = 1
    try:
        yield
    finally:
        _State.depth = 0
        signal.signal(signal.SIGINT, previous)


@contextmanager
def shielded(give_up_after: int | None = None) -> Iterator[None]:
    """Run a block that a SIGINT must not cut short; a SIGINT that arrived is raised after it.

    Also for code that would lose or garble a ``KeyboardInterrupt`` raised inside it:
    imports and Numba's loading of compiled kernels, where Python code runs inside C
    (a ctypes callback prints it and goes on; an exception leaving ``PyRun_String`` makes
    the interpreter exit by SIGINT whatever the exit code asked). ``give_up_after``: that
    many SIGINTs inside the block end the process at once (exit code 130), for a block
    that may take long (a first compilation) and holds nothing to close. Outside
    :func:`orderly_interrupts` (or off the main thread) the block is not shielded.
    """
    if not (_main_thread() and _State.depth):
        yield
        return
    _State.shield += 1
    before, limit = _State.count, _State.give_up_after
    if give_up_after is not None:
        _State.give_up_after = before + give_up_after
    try:
        yield
    finally:
        _State.shield -= 1
        _State.give_up_after = limit
        release = not _State.shield and _State.held
        if release:
            _State.held = False
    if release and not _State.raised:  # (an exception leaving the block goes on instead)
        _State.raised = True
        raise KeyboardInterrupt


def interrupted() -> bool:
    """Whether a SIGINT arrived inside the current (or last) :func:`orderly_interrupts` block."""
    return _State.count > 0


def handled() -> None:
    """Mark the SIGINTs received so far as answered (Ctrl-C was the way to stop, not an error).

    The next SIGINT raises ``KeyboardInterrupt`` again.
    """
    _State.count, _State.raised, _State.held = 0, False, False


def caused_by_interrupt(err: BaseException) -> bool:
    """Whether ``err`` was caused, directly or through other errors, by a ``KeyboardInterrupt``.

    A Ctrl-C that arrives while a compiled kernel's call runs Python code (Numba's
    ``_numba_unpickle``, which some kernels call on every call) surfaces as a
    ``SystemError`` caused by a ``SystemError`` caused by the ``KeyboardInterrupt``: the
    chain of causes is walked to its root.
    """
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, KeyboardInterrupt):
            return True
        seen.add(id(err))
        err = err.__cause__
    return False
