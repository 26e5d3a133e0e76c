"""The simulated robot: the exact plant in a process of its own, behind the robot interface.

:class:`SimulatedRobot` is the runner's side of the link: it makes the shared-memory block
(:mod:`coopadapt.realtime.shm`), starts
:func:`coopadapt.realtime.plant_process.robot_process` in a fresh interpreter (a
:class:`subprocess.Popen`, in a session of its own) and implements
:class:`coopadapt.realtime.RobotInterface` over the block. Use it as a context manager:
however the block ends (normally, an exception, Ctrl-C), the process is stopped (asked,
then terminated, then killed) and the segment unlinked from /dev/shm.
"""

from __future__ import annotations

import logging
import os
import pickle
import signal
import subprocess
import sys
import time

import numpy as np

from coopadapt.realtime.interface import RobotInfo, RobotLinkError, Sample
from coopadapt.realtime.shm import COMMAND, STATUS, Layout, SharedBlock

__all__ = ["SimulatedRobot", "FIFO_SPIN_SHARE"]

_log = logging.getLogger("coopadapt.realtime.simulated")
_STOP_GRACE_S = 2.0  # how long a stopping robot may take before it is terminated
#: under SCHED_FIFO the robot spins this share of each period before its tick, and sleeps
#: the rest, so that its CPU's kernel workers can run: a median of 0.120 % of deadlines
#: missed over 7 runs, against 0.253 % in a run spinning the whole period
#: (docs/realtime.md, "Without steal")
FIFO_SPIN_SHARE = 0.8


class SimulatedRobot:
    """The plant of a built scenario, run in another process at the control period.

    Parameters
    ----------
    built : coopadapt.scenario.Built
        The run's objects; the robot process builds its own plant and sensors from
        ``built.scenario`` (the same arithmetic: the build is deterministic).
    lockstep : bool
        Wait for each torque instead of the clock (tests: the offline loop's numbers).
    cpu : int or None
        The CPU the robot process is pinned to (None: unpinned).
    spin_s : float or None
        How long before each tick the robot stops sleeping and spins (s). None (the
        default): the whole period, so that it never sleeps (a process woken from a sleep
        steps 3 times slower on this project's VM, and its wake-ups come late:
        docs/realtime.md); with a ``priority``, :data:`FIFO_SPIN_SHARE` of the period, so
        that it sleeps the rest (a FIFO process that never sleeps starves its CPU's kernel
        workers, or is throttled by the kernel).
    priority : int or None
        The robot process's ``SCHED_FIFO`` priority (None: ordinary scheduling).
    startup_timeout_s : float
        How long the process may take to build the plant and report ready (s).
    """

    def __init__(
        self,
        built,
        *,
        lockstep: bool = False,
        cpu: int | None = None,
        spin_s: float | None = None,
        priority: int | None = None,
        startup_timeout_s: float = 120.0,
    ):
        system = built.plant.system
        self.info = RobotInfo(
            period_s=built.control_period,
            n_joints=system.nv,
            n_robots=system.n_robots,
            task_dim=system.task.dim,
            lockstep=lockstep,
        )
        self._scenario = built.scenario
        self._cpu = cpu
        if spin_s is None:
            spin_s = built.control_period * (1.0 if priority is None else FIFO_SPIN_SHARE)
        self._spin_s = spin_s
        self._priority = priority
        self._startup_timeout_s = startup_timeout_s
        self._block: SharedBlock | None = None
        self._process = None
        self._last = -1
        self.figures: dict[str, float] = {}  # the robot's own timings, once it has stopped
        self.ticks = 0
        self.held = 0

    # -- the interface --------------------------------------------------------------------
    def open(self) -> None:
        """Make the block, start the robot process and wait until its plant is built."""
        info = self.info
        layout = Layout(info.n_joints, info.task_dim, info.n_robots)
        self._block = SharedBlock.create(layout, info.period_s, info.lockstep)
        try:
            args = [self._block.name, "-" if self._cpu is None else str(self._cpu)]
            args += [str(os.getpid()), repr(self._spin_s)]
            args += ["-" if self._priority is None else str(self._priority)]
            self._process = subprocess.Popen(
                [sys.executable, "-m", "coopadapt.realtime.plant_process", *args],
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                start_new_session=True,  # a terminal's Ctrl-C goes to the runner alone
            )
            self._process.stdin.write(pickle.dumps(self._scenario))
            self._process.stdin.close()
            self._wait_status(("ready",), self._startup_timeout_s, "build its plant")
        except BaseException:
            self.close()
            raise
        _log.debug("simulated robot ready (pid %d, block %s)", self._process.pid, self.name)

    def start(self) -> None:
        """Ask the robot to start ticking and wait until it does."""
        self._block.v["command"][0] = COMMAND["go"]
        self._wait_status(("running",), 10.0, "start ticking")

    def poll(self) -> Sample | None:
        """The newest whole sample not returned yet, or None."""
        sample = self._block.read_sample(self._last)
        if sample is not None:
            self._last = sample.index
        return sample

    def write(self, index: int, tau: np.ndarray) -> None:
        """The torque for sample ``index``, latched at its deadline."""
        self._block.write_torque(index, tau)

    def check(self) -> None:
        """Raise :class:`RobotLinkError` if the robot failed or its process ended."""
        block = self._block
        if block is not None and block.v["status"][0] == STATUS["failed"]:
            raise RobotLinkError(f"the simulated robot failed: {block.error()}")
        process = self._process
        if process is not None and process.poll() is not None:
            raise RobotLinkError(
                f"the simulated robot's process (pid {process.pid}) {_ending(process.returncode)}"
            )

    def close(self) -> None:
        """Stop the process (ask, terminate, kill) and unlink the block; safe to repeat."""
        block, process = self._block, self._process
        try:
            if block is not None:
                block.v["command"][0] = COMMAND["stop"]
            if process is not None:
                _stop(process)
        finally:
            self._process = None
            if block is not None:
                self.figures = block.figures()
                self.ticks, self.held = int(block.v["ticks"][0]), int(block.v["held"][0])
                block.close()
                self._block = None

    # -- helpers --------------------------------------------------------------------------
    @property
    def name(self) -> str | None:
        """The shared-memory segment's name (under /dev/shm), while open."""
        return None if self._block is None else self._block.name

    @property
    def spin_s(self) -> float:
        """How long before each tick the robot stops sleeping and spins (s)."""
        return self._spin_s

    @property
    def pid(self) -> int | None:
        """The robot process's id, while it runs."""
        return None if self._process is None else self._process.pid

    def _wait_status(self, wanted: tuple[str, ...], timeout_s: float, doing: str) -> None:
        codes = {STATUS[w] for w in wanted}
        give_up = time.monotonic() + timeout_s
        while self._block.v["status"][0] not in codes:
            self.check()
            if time.monotonic() > give_up:
                raise RobotLinkError(
                    f"the simulated robot did not {doing} within {timeout_s:g} s; "
                    "raise startup_timeout_s on a slow machine"
                )
            time.sleep(1e-3)

    def __enter__(self) -> SimulatedRobot:
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _stop(process: subprocess.Popen) -> None:
    """Wait for a process asked to stop; terminate it, then kill it, if it does not."""
    for action, grace in ((None, _STOP_GRACE_S), (process.terminate, 1.0), (process.kill, 1.0)):
        if action is not None:
            action()
        try:
            process.wait(grace)
            return
        except subprocess.TimeoutExpired:
            continue


def _ending(code: int | None) -> str:
    if code is None:
        return "is still running"
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited with code {code}"
