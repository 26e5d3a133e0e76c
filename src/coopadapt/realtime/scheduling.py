"""What a real-time loop asks of the operating system and of Python: timing, CPUs, the collector.

* :func:`sleep_until`: an absolute deadline on the monotonic clock, reached by sleeping until
  a margin before it and spinning for the rest (a sleep alone wakes 50-100 us late, and later
  on a busy machine);
* :func:`fine_timer_slack`: Linux's timer slack (50 us by default for ordinary threads, the
  amount a sleep may be stretched to batch wake-ups) set to 1 ns through ``prctl``;
* :func:`pin_to_cpu`: :func:`os.sched_setaffinity`, so the controller and the plant each keep
  a core of their own and their caches;
* :func:`raise_priority`: the ``SCHED_FIFO`` real-time policy (opt-in: it needs the
  privilege, and a spinning FIFO process starves everything else on its CPU, up to the
  kernel's real-time throttling, 95 % of each second by default);
* :class:`CollectorPaused`: the cyclic garbage collector collected, frozen and disabled
  around the loop, so that no collection (milliseconds on a large heap) falls inside a
  control period. The cost: cycles made during the loop are freed only when it ends (the
  loop counts them), reference-counted objects are freed at once as always.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import logging
import os
import time

__all__ = [
    "sleep_until",
    "fine_timer_slack",
    "pin_to_cpu",
    "restore_cpus",
    "raise_priority",
    "restore_priority",
    "spare_cpus",
    "CollectorPaused",
]

_log = logging.getLogger("coopadapt.realtime.scheduling")
_PR_SET_TIMERSLACK = 29


def sleep_until(deadline: float, spin_s: float) -> None:
    """Return at ``deadline`` (s, :func:`time.monotonic`): sleep until ``spin_s`` before, spin."""
    clock = time.monotonic
    rest = deadline - spin_s - clock()
    if rest > 0.0:
        time.sleep(rest)
    while clock() < deadline:
        pass


def fine_timer_slack() -> bool:
    """Set this thread's timer slack to 1 ns (Linux); False where that is not possible."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(_PR_SET_TIMERSLACK, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def spare_cpus() -> list[int]:
    """The CPUs this process may run on, in order."""
    try:
        return sorted(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return []


def pin_to_cpu(cpu: int | None) -> set[int] | None:
    """Run this process on ``cpu`` only; the previous CPU set, or None if nothing changed."""
    if cpu is None:
        return None
    try:
        previous = os.sched_getaffinity(0)
        os.sched_setaffinity(0, {cpu})
    except (AttributeError, OSError) as err:
        _log.info("could not pin to CPU %d (%s): running unpinned", cpu, err)
        return None
    return previous


def restore_cpus(previous: set[int] | None) -> None:
    """Undo :func:`pin_to_cpu` (given what it returned)."""
    if previous is not None:
        os.sched_setaffinity(0, previous)


def raise_priority(priority: int | None) -> tuple[int, int] | None:
    """Run this process under ``SCHED_FIFO`` at ``priority`` (1-99).

    Returns the previous (policy, priority) to restore, or None if nothing changed (not
    asked, or not permitted).
    """
    if priority is None:
        return None
    try:
        previous = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError) as err:
        _log.info("could not take SCHED_FIFO priority %d (%s): ordinary scheduling", priority, err)
        return None
    return previous


def restore_priority(previous: tuple[int, int] | None) -> None:
    """Undo :func:`raise_priority` (given what it returned)."""
    if previous is not None:
        os.sched_setscheduler(0, previous[0], os.sched_param(previous[1]))


class CollectorPaused:
    """``with CollectorPaused() as gc_info:`` collect, freeze and disable the collector.

    On exit the collector is enabled again (if it was), unfrozen, and run once;
    ``garbage_objects`` is what that run found unreachable (the cycles the loop made), the
    price of pausing it, and ``collect_s`` what the first collection cost.
    """

    def __init__(self):
        self.garbage_objects = 0
        self.collect_s = 0.0
        self._was_enabled = False

    def __enter__(self) -> CollectorPaused:
        self._was_enabled = gc.isenabled()
        start = time.perf_counter()
        gc.collect()
        self.collect_s = time.perf_counter() - start
        gc.freeze()  # the survivors move to a permanent generation no collection scans
        gc.disable()
        return self

    def __exit__(self, *exc) -> None:
        gc.unfreeze()
        if self._was_enabled:
            gc.enable()
        self.garbage_objects = gc.collect()
