"""Timing helpers of the bench: repeated calls, percentiles, medians with their spread.

:class:`OthersLoad` measures how busy the machine was with other processes while a block
ran (Linux: ``/proc/stat`` less this process's own CPU time), so that a figure taken on a
busy machine can be told from one taken on a quiet machine; :class:`HostSteal` how much CPU
time the virtual machine's host took away meanwhile; :class:`OtherTasks` which of the
machine's own other tasks (processes and kernel threads) ran meanwhile, and for how long.
"""

from __future__ import annotations

import gc
import os
import time
from collections.abc import Callable

import numpy as np

__all__ = [
    "percentiles",
    "time_calls",
    "median_spread",
    "OthersLoad",
    "HostSteal",
    "OtherTasks",
]


def percentiles(samples_s: list[float]) -> dict[str, float]:
    """p50, p99 and p999 of timings given in seconds, in microseconds, and their count."""
    us = np.asarray(samples_s) * 1e6
    return {
        "p50": float(np.percentile(us, 50)),
        "p99": float(np.percentile(us, 99)),
        "p999": float(np.percentile(us, 99.9)),
        "n": int(us.size),
    }


def time_calls(fn: Callable[[int], object], n: int) -> list[float]:
    """Wall seconds of ``fn(0) .. fn(n - 1)``, one by one, after a garbage collection.

    ``fn`` gets the call's index (to cycle through prepared inputs).
    """
    gc.collect()
    out = []
    for j in range(n):
        start = time.perf_counter()
        fn(j)
        out.append(time.perf_counter() - start)
    return out


def median_spread(values: list[float]) -> dict[str, float | list[float]]:
    """The median of repeated measurements, their range and the range over the median."""
    arr = np.asarray(values, dtype=float)
    median = float(np.median(arr))
    return {
        "median": median,
        "min": float(arr.min()),
        "max": float(arr.max()),
        "spread": float((arr.max() - arr.min()) / median) if median else 0.0,
        "runs": arr.tolist(),
    }


def _cpu_ticks() -> list[int] | None:
    """/proc/stat's first line: user, nice, system, idle, iowait, irq, softirq, steal (ticks).

    None without /proc or where the line has no steal count.
    """
    try:
        with open("/proc/stat") as f:
            ticks = [int(x) for x in f.readline().split()[1:9]]
    except (OSError, ValueError):
        return None
    return ticks if len(ticks) == 8 else None


def _busy_seconds() -> float | None:
    """CPU seconds all processes have used since boot (all cores), or None without /proc."""
    ticks = _cpu_ticks()
    if ticks is None:
        return None
    user, nice, system, _idle, _iowait, irq, softirq, steal = ticks
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def _steal_seconds() -> float | None:
    """CPU seconds the hypervisor has given to other guests since boot (all vCPUs), or None."""
    ticks = _cpu_ticks()
    return None if ticks is None else ticks[7] / os.sysconf("SC_CLK_TCK")


class HostSteal:
    """Seconds of this virtual machine's CPU time that its host gave elsewhere in a ``with`` block.

    ``seconds`` (all vCPUs together; None where ``/proc/stat`` has no steal count): time
    when a vCPU was ready to run and its host ran something else instead. A 1 kHz loop
    misses every deadline of such a stall, however fast its controller; the figure tells a
    run on a disturbed host from a run on a quiet one. Accurate to one clock tick (10 ms).
    """

    seconds: float | None = None

    def __enter__(self) -> HostSteal:
        self._start = _steal_seconds()
        return self

    def __exit__(self, *_exc) -> None:
        end = _steal_seconds()
        if end is not None and self._start is not None:
            self.seconds = max(0.0, end - self._start)


class OthersLoad:
    """Cores' worth of CPU that other processes used during a ``with`` block (``cores``).

    ``cores`` is None where ``/proc/stat`` cannot be read; it is accurate to about one clock
    tick (10 ms) of CPU per block.
    """

    cores: float | None = None

    def __enter__(self) -> OthersLoad:
        self._start = (_busy_seconds(), _own_seconds(), time.perf_counter())
        return self

    def __exit__(self, *_exc) -> None:
        busy, own, wall = _busy_seconds(), _own_seconds(), time.perf_counter()
        if busy is None or self._start[0] is None or wall <= self._start[2]:
            return
        others = (busy - self._start[0]) - (own - self._start[1])
        self.cores = max(0.0, others / (wall - self._start[2]))


def _own_seconds() -> float:
    times = os.times()
    return times.user + times.system


def task_times(proc: str = "/proc") -> dict[int, tuple[str, int, int, int]]:
    """Every task's ``(name, parent pid, start, CPU ticks)`` by pid, from ``<pid>/stat``.

    ``start`` is the task's start time since boot (clock ticks), which tells a task from a
    later one given the same pid; the CPU ticks are user and system time (``utime +
    stime``, a process's threads together; ``os.sysconf("SC_CLK_TCK")`` of them a second).
    Tasks that end while they are read are left out; an empty dict without ``proc``.
    """
    out = {}
    try:
        entries = [e for e in os.listdir(proc) if e.isdigit()]
    except OSError:
        return out
    for entry in entries:
        try:
            with open(f"{proc}/{entry}/stat") as f:
                line = f.read()
        except OSError:  # ended meanwhile
            continue
        name, _, rest = line[line.find("(") + 1 :].rpartition(")")  # a name may hold ") "
        fields = rest.split()
        try:  # after the name: state, ppid, ..., utime (12th), stime (13th), ..., start (20th)
            ticks = int(fields[11]) + int(fields[12])
            out[int(entry)] = (name, int(fields[1]), int(fields[19]), ticks)
        except (IndexError, ValueError):
            continue
    return out


class OtherTasks:
    """The CPU time the machine's other tasks used during a ``with`` block, by task.

    Other tasks: every process and kernel thread visible in ``proc`` and alive at the end of
    the block (one that ended during it is missed), except this process and its direct
    children still running (a 1 kHz run's simulated robot has been stopped by then).
    ``seconds`` is their total (None without ``proc``), ``top`` the largest, ``[name,
    seconds]`` from the largest down, those of one clock tick (10 ms) or more, at most
    ``keep`` (a kernel worker's name carries the work queue it last served). A task started
    during the block counts from zero. Each task's figure is accurate to two clock ticks (its
    user and its system time are each counted in whole ticks). On a virtual machine these
    tasks, not only the host's steal, take the CPUs a fixed-rate loop spins on (the guest's
    own memory reclaim, for one: docs/realtime.md).
    """

    def __init__(self, keep: int = 3, proc: str = "/proc"):
        self.keep, self.proc = keep, proc
        self.seconds: float | None = None
        self.top: list[list] = []

    def __enter__(self) -> OtherTasks:
        self._start = task_times(self.proc)
        return self

    def __exit__(self, *_exc) -> None:
        end = task_times(self.proc)
        if not end or not self._start:  # without both, every task would count from boot
            return
        own = os.getpid()
        used: dict[str, int] = {}  # ticks by name
        for pid, (name, parent, start, ticks) in end.items():
            if pid == own or parent == own:
                continue
            before = self._start.get(pid)
            same = before is not None and before[2] == start  # not a new task on an old pid
            spent = ticks - (before[3] if same else 0)
            if spent > 0:
                used[name] = used.get(name, 0) + spent
        tick = os.sysconf("SC_CLK_TCK")
        self.seconds = sum(used.values()) / tick
        largest = sorted(used.items(), key=lambda item: (-item[1], item[0]))
        self.top = [[name, ticks / tick] for name, ticks in largest[: self.keep]]
