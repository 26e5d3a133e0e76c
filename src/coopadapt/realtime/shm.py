"""The shared-memory block between the runner and the simulated robot: its layout and handshake.

One POSIX shared-memory segment (:mod:`multiprocessing.shared_memory`, in the standard
library) holds named fields of fixed shapes, in groups that each start on their own 64-byte
cache line (so the side that writes one group does not invalidate the other's line):

==============  =======================================================  ========
group           fields (dtype, shape)                                    written by
==============  =======================================================  ========
identity        magic (i8), dims (i8, 3: n, m, k), period (f8),          creator
                lockstep (i8)
control         status (i8), command (i8), pid (i8), epoch (f8)          both
measurement     meas_lock (i8), meas_index (i8), t (f8), deadline (f8),  robot
                q (f8, n), qdot (f8, n), load_position (f8, 3),
                load_rotation (f8, 3x3), load_twist (f8, m),
                wrenches (f8, m k)
torque          tau_lock (i8), tau_index (i8), tau (f8, n)               runner
robot figures   ticks (i8), held (i8), figures (f8, 8)                   robot
error           error (u1, 512): a UTF-8 message, NUL-padded             robot
==============  =======================================================  ========

The measurement and the torque each travel under a **seqlock**: the writer makes its lock
odd, writes the fields, then makes it even again (one more); a reader copies the fields
between two reads of the lock and keeps the copy only if both reads were equal and even.
Neither side ever waits for the other, and a process killed mid-write leaves an odd lock
(never a torn sample taken as whole). This relies on the stores of one process reaching the
other in program order, which x86-64 guarantees (total store order) and NumPy's separate C
calls keep; a port to a weakly ordered CPU (ARM) needs fences or a lock.
"""

from __future__ import annotations

import itertools
import os
from multiprocessing import shared_memory

import numpy as np

from coopadapt.errors import ParameterError
from coopadapt.plant.sensors import Measurement
from coopadapt.realtime.interface import RobotLinkError, Sample

__all__ = ["Layout", "SharedBlock", "MAGIC", "SEGMENT_PREFIX", "STATUS", "COMMAND"]

MAGIC = 0x636F6F7072740001  # "cooprt" and layout version 1
SEGMENT_PREFIX = "coopadapt-rt-"  # the segments' names in /dev/shm
ERROR_BYTES = 512
FIGURE_NAMES = (  # the robot's own timing figures, us, in the ``figures`` field
    "plant_p50_us",
    "plant_p99_us",
    "plant_p999_us",
    "plant_max_us",
    "tick_late_p50_us",
    "tick_late_p99_us",
    "tick_late_p999_us",
    "tick_late_max_us",
)
#: robot states in ``status``
STATUS = {"starting": 0, "ready": 1, "running": 2, "stopped": 3, "failed": 4}
#: runner requests in ``command``
COMMAND = {"wait": 0, "go": 1, "stop": 2}
_CACHE_LINE = 64
_TORQUE_TRIES = 100_000  # reads of an odd torque lock before giving up for this tick
_names = itertools.count()


def _groups(n: int, m: int, k: int) -> tuple[tuple[tuple[str, str, tuple[int, ...]], ...], ...]:
    return (
        (("magic", "i8", (1,)), ("dims", "i8", (3,)), ("period", "f8", (1,))),
        (("lockstep", "i8", (1,)),),
        (("status", "i8", (1,)), ("command", "i8", (1,)), ("pid", "i8", (1,))),
        (("epoch", "f8", (1,)),),
        (
            ("meas_lock", "i8", (1,)),
            ("meas_index", "i8", (1,)),
            ("t", "f8", (1,)),
            ("deadline", "f8", (1,)),
            ("q", "f8", (n,)),
            ("qdot", "f8", (n,)),
            ("load_position", "f8", (3,)),
            ("load_rotation", "f8", (3, 3)),
            ("load_twist", "f8", (m,)),
            ("wrenches", "f8", (m * k,)),
        ),
        (("tau_lock", "i8", (1,)), ("tau_index", "i8", (1,)), ("tau", "f8", (n,))),
        (("ticks", "i8", (1,)), ("held", "i8", (1,)), ("figures", "f8", (len(FIGURE_NAMES),))),
        (("error", "u1", (ERROR_BYTES,)),),
    )


class Layout:
    """Offsets, dtypes and shapes of every field for n joints, m task rows and k robots."""

    def __init__(self, n_joints: int, task_dim: int, n_robots: int):
        dims = (n_joints, task_dim, n_robots)
        if any(int(d) != d or d < 1 for d in dims):
            raise ParameterError("shared-memory dims (n, m, k)", dims, "positive whole numbers")
        self.dims = tuple(int(d) for d in dims)
        self.fields: dict[str, tuple[int, str, tuple[int, ...]]] = {}
        offset = 0
        for group in _groups(*self.dims):
            offset = -(-offset // _CACHE_LINE) * _CACHE_LINE
            for name, dtype, shape in group:
                self.fields[name] = (offset, dtype, shape)
                offset += np.dtype(dtype).itemsize * int(np.prod(shape))
        self.size = -(-offset // _CACHE_LINE) * _CACHE_LINE

    def views(self, buffer) -> dict[str, np.ndarray]:
        """Every field as a NumPy array over ``buffer`` (no copy)."""
        return {
            name: np.ndarray(shape, dtype=dtype, buffer=buffer, offset=offset)
            for name, (offset, dtype, shape) in self.fields.items()
        }


class SharedBlock:
    """The segment and its fields (``block.v[name]``), with the seqlocked exchanges."""

    def __init__(self, segment: shared_memory.SharedMemory, layout: Layout, owner: bool):
        self.segment = segment
        self.layout = layout
        self.owner = owner  # the creator unlinks the segment
        self.v = layout.views(segment.buf)
        self.name = segment.name

    @classmethod
    def create(cls, layout: Layout, period_s: float, lockstep: bool) -> SharedBlock:
        """A new zeroed segment named ``coopadapt-rt-<pid>-<count>``, identity written."""
        name = f"{SEGMENT_PREFIX}{os.getpid()}-{next(_names)}"
        segment = shared_memory.SharedMemory(name=name, create=True, size=layout.size)
        block = cls(segment, layout, owner=True)
        v = block.v
        v["dims"][:] = layout.dims
        v["period"][0] = period_s
        v["lockstep"][0] = int(lockstep)
        v["meas_index"][0] = v["tau_index"][0] = -1
        v["magic"][0] = MAGIC
        return block

    @classmethod
    def attach(cls, name: str) -> SharedBlock:
        """The segment ``name`` made by another process, its layout read from its dims."""
        segment = shared_memory.SharedMemory(name=name)
        head = np.ndarray((4,), dtype="i8", buffer=segment.buf)
        magic, dims = int(head[0]), tuple(int(d) for d in head[1:4])
        del head  # no view may outlive the segment's close
        if magic != MAGIC:
            segment.close()
            raise RobotLinkError(f"shared-memory segment {name!r} is not a coopadapt robot link")
        return cls(segment, Layout(*dims), owner=False)

    # -- the measurement (robot -> runner) ------------------------------------------------
    def publish(self, index: int, meas: Measurement, deadline: float) -> None:
        """Write sample ``index`` under the seqlock (the robot's side)."""
        v = self.v
        v["meas_lock"][0] += 1  # odd: being written
        v["t"][0] = meas.t
        v["deadline"][0] = deadline
        v["q"][:] = meas.q
        v["qdot"][:] = meas.qdot
        v["load_position"][:] = meas.load_position
        v["load_rotation"][:] = meas.load_rotation
        v["load_twist"][:] = meas.load_twist
        v["wrenches"][:] = meas.wrenches
        v["meas_index"][0] = index
        v["meas_lock"][0] += 1  # even: whole

    def read_sample(self, last_index: int) -> Sample | None:
        """The published sample if newer than ``last_index`` and whole, else None."""
        v = self.v
        lock = v["meas_lock"]
        before = int(lock[0])
        index = int(v["meas_index"][0])
        if before & 1 or index <= last_index:
            return None
        meas = Measurement(
            t=float(v["t"][0]),
            q=v["q"].copy(),
            qdot=v["qdot"].copy(),
            load_position=v["load_position"].copy(),
            load_rotation=v["load_rotation"].copy(),
            load_twist=v["load_twist"].copy(),
            wrenches=v["wrenches"].copy(),
        )
        deadline = float(v["deadline"][0])
        if int(lock[0]) != before:  # written meanwhile: the next poll reads it whole
            return None
        return Sample(index, meas, deadline)

    # -- the torque (runner -> robot) -----------------------------------------------------
    def write_torque(self, index: int, tau: np.ndarray) -> None:
        """Write the torque answering sample ``index`` under the seqlock (the runner's side)."""
        v = self.v
        v["tau_lock"][0] += 1
        v["tau"][:] = tau
        v["tau_index"][0] = index
        v["tau_lock"][0] += 1

    def read_torque(self) -> tuple[int, np.ndarray]:
        """``(index, tau)`` of the last whole torque written (index -1: none, or none whole).

        The runner holds the lock for a copy of n numbers, so a retry at once finds it free;
        a lock that stays odd (a runner killed mid-write) gives index -1 after a bounded
        number of tries, never a hang.
        """
        v = self.v
        lock = v["tau_lock"]
        for _ in range(_TORQUE_TRIES):
            before = int(lock[0])
            if before & 1:
                continue
            index, tau = int(v["tau_index"][0]), v["tau"].copy()
            if int(lock[0]) == before:
                return index, tau
        return -1, v["tau"].copy()

    # -- the error message ----------------------------------------------------------------
    def set_error(self, message: str) -> None:
        """Store a one-line message (cut to fit) for the other side."""
        data = message.replace("\n", " ").encode()[: ERROR_BYTES - 1]
        self.v["error"][:] = 0
        self.v["error"][: len(data)] = np.frombuffer(data, dtype="u1")

    def error(self) -> str:
        """The stored message ('' if none)."""
        return bytes(self.v["error"]).split(b"\0", 1)[0].decode(errors="replace")

    def figures(self) -> dict[str, float]:
        """The robot's own timing figures (us), as it wrote them when it stopped."""
        values = self.v["figures"]
        return {name: float(values[i]) for i, name in enumerate(FIGURE_NAMES)}

    def close(self) -> None:
        """Drop the views and the mapping; the owner also removes the segment from /dev/shm."""
        self.v = {}
        try:
            self.segment.close()
        except BufferError:  # a view escaped (a caller's reference): the mapping goes with it
            pass
        if self.owner:
            try:
                self.segment.unlink()
            except FileNotFoundError:
                pass
            self.owner = False
