"""A Ctrl-C inside a compiled kernel's call is recognised through its chain of causes.

Measured (the two Ctrl-C 1 ms apart of ``tests/test_results_file.py``, 60 times): a SIGINT that
arrived while a kernel's call ran Numba's ``_numba_unpickle`` surfaced as a ``SystemError``
(the kernel's) caused by a ``SystemError`` (``_numba_unpickle``'s) caused by the
``KeyboardInterrupt``; reading only the first cause, the loop took it for a crash and the
results folder was removed, in 1 run of 60.
"""

from __future__ import annotations

from coopadapt.interrupts import caused_by_interrupt


def _chain(*errors: BaseException) -> BaseException:
    """``errors[0]`` caused by ``errors[1]`` caused by ..., as ``raise ... from`` links them."""
    for i in range(len(errors) - 1):
        errors[i].__cause__ = errors[i + 1]
    return errors[0]


def test_an_interrupt_two_causes_down_is_found():
    err = _chain(SystemError("kernel"), SystemError("_numba_unpickle"), KeyboardInterrupt())
    assert caused_by_interrupt(err)


def test_an_interrupt_itself_and_a_direct_cause_are_found():
    assert caused_by_interrupt(KeyboardInterrupt())
    assert caused_by_interrupt(_chain(SystemError("kernel"), KeyboardInterrupt()))


def test_other_chains_are_not_interrupts():
    assert not caused_by_interrupt(SystemError("kernel"))
    assert not caused_by_interrupt(_chain(SystemError("kernel"), ValueError("bad")))
    looped = _chain(SystemError("a"), SystemError("b"))
    looped.__cause__.__cause__ = looped  # a cycle ends the walk
    assert not caused_by_interrupt(looped)
