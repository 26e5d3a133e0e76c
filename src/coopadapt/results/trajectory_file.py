"""``trajectory.h5``: the schema, the writer that streams samples to it, its version.

One row per control sample, written as the run goes, readable at every moment (format 2):

=================== ============ ==========================================================
dataset             shape        meaning (units)
=================== ============ ==========================================================
t                   (N,)         time (s)
q, qd, tau          (N, n)       joints (rad, m), velocities, torques (N m, N); n = sum n_i
tau_applied         (N, n)       the torque the actuators delivered (after the torque limits)
x, x_des            (N, 7)       load frame pose: position (m) and quaternion x, y, z, w
xd, xd_des          (N, 6)       load twist [v; w], world axes (m/s, rad/s)
e                   (N, m)       task error (m, rad); m = task_dim
F_e, F_I, F_I_des   (N, 6k)      wrench by each robot on the load at its grasp, world (N, N m)
F_e_true            (N, 6k)      the plant's own constraint wrenches F_e, before the sensors
v_r, v_o            (N, n), (N, m) the controller's reference velocities (Eqs. 33-34)
P_r_hat             (N, p)       robot parameter estimates; p = 10 per moving body
P_o_hat, P_o_true   (N, 10)      load parameter estimate and truth
V, V_balance        (N,)         Lyapunov function (53) and V + int(rho^T K rho) (J)
w                   (N,)         weighting w(t)
H, null_grad        (N, k)       redundancy cost H_i and ||P_J grad H_i||
grasp_residual      (N,)         largest grasp pose error (m, rad)
s_r, s_o            (N, n), (N, m) joint and load velocity errors qdot - v_r, xdot - v_o
eps                 (N, m + n)   composite law only: prediction error W Phat - y, [load task
                                 rows; joints] (N, N m)
V_parameters        (N,)         composite law only: V's parameter term 1/2 Pt^T Gamma(t) Pt (J)
P_r_true            (p,)         true robot parameters
n_samples           ()           how many rows hold samples (format 2)
=================== ============ ==========================================================

Attributes: ``format_version`` (2; files without it are format 1), ``robot_names``,
``joint_names`` (one string per joint, prefixed by the robot name), ``n_i``, ``task_dim``,
``task``, ``control_period``, ``weighting``, ``weighting_rate``, ``squeeze``,
``load_change_time``, ``base_placements`` (k, 7: each robot's base in the world, position
and quaternion x, y, z, w; format 1 stored the first joint's placement here instead),
``grasp_placements`` (k, 7: each grasp frame in the load frame), ``planned_samples`` (the
rows a run to its end records), ``coopadapt_version``, ``complete`` (True only for a run
that reached its end) and ``failure`` (``""``, the diagnosis of a divergence,
``"interrupted"``, or :data:`UNFINISHED` while the run is going or after it was killed)
and ``conditions`` (JSON: the gains, weighting, costs, desired internal wrenches, faults,
sensors and remedies of the run, :func:`coopadapt.analysis.run_conditions`; what ``verify``
reads to decide which claims apply). Files older than ``F_e_true``, ``v_r``, ``v_o`` and
``conditions`` still read; the claims then fall back to the controller's own signals.

How it is written (so that a kill at any moment leaves a readable file). The file is made
whole before the first sample: every per-sample dataset is allocated for the run's
``planned_samples`` rows (contiguous, filled with NaN), ``n_samples`` = 0 and
``failure`` = :data:`UNFINISHED`; it is built under a temporary name and renamed into
place. HDF5 is then closed, and the samples go in as plain writes into the allocated rows,
``flush_every`` rows at a time, each block followed by the new ``n_samples``: nothing else
in the file changes, so HDF5's own structures are never half-written. When the run ends
(finished, diverged, interrupted) HDF5 builds a second file of the same layout with the
exact lengths and ``complete`` and ``failure`` set, the rows are copied into it as bytes
(``copy_file_range``: neither decoded nor compressed; for a 10 s default run about 0.02 s
against 0.15 s for re-encoding them with LZF, and a file of 13.8 MB against 11.8 MB), and
it is renamed over the first. A killed run thus leaves the
first file: every dataset ``planned_samples`` long, the first ``n_samples`` rows hold every
sample up to the last flush, the rest NaN; :func:`coopadapt.results.read_trajectory` and
:func:`~coopadapt.results.trajectory_status` read it so. (HDF5's SWMR mode was measured
and rejected: after a kill, a plain reader cannot open such a file without ``h5clear``,
and datasets flushed one by one end at different lengths.)

Adding a dataset: its name goes in :data:`DATASETS`, its per-sample shape in
:func:`sample_shapes`, and readers must tolerate its absence in older files. The
composite law's datasets (``eps``, ``V_parameters``) are written by its runs only.
"""

from __future__ import annotations

import errno
import json
import operator
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np
import pinocchio as pin

from coopadapt.analysis import run_conditions
from coopadapt.interrupts import shielded

__all__ = [
    "TrajectoryWriter",
    "DATASETS",
    "FORMAT_VERSION",
    "UNFINISHED",
    "INTERRUPTED",
    "sample_shapes",
    "planned_samples",
]

FORMAT_VERSION = 2
UNFINISHED = (
    "unfinished: the run did not close this file (it is still going, or it was killed); "
    "its first n_samples rows hold every sample up to the last flush"
)
INTERRUPTED = "interrupted"

DATASETS = (
    "t",
    "q",
    "qd",
    "tau",
    "x",
    "x_des",
    "xd",
    "xd_des",
    "e",
    "F_e",
    "F_I",
    "F_I_des",
    "P_r_hat",
    "P_o_hat",
    "P_o_true",
    "V",
    "V_balance",
    "w",
    "H",
    "null_grad",
    "grasp_residual",
    "s_r",
    "s_o",
    "tau_applied",
    "F_e_true",
    "v_r",
    "v_o",
    "eps",
    "V_parameters",
)
COMPOSITE_DATASETS = ("eps", "V_parameters")  # written by the composite law's runs only
_WRENCHES = ("F_e", "F_e_true", "F_I", "F_I_des")  # recorded in task rows, stored in 6 rows a grasp


def sample_shapes(system, controller=None) -> dict[str, tuple[int, ...]]:
    """The shape of one sample of each dataset a run of ``controller`` on ``system`` writes.

    Every name of :data:`DATASETS` but the composite law's, which come with a controller
    that has a ``lyapunov_extension`` (:mod:`coopadapt.control.composite`).
    """
    n, k, m = system.nv, system.n_robots, system.task.dim
    p = sum(r.n_parameters for r in system.robots)
    shapes = {"t": (), "V": (), "V_balance": (), "w": (), "grasp_residual": ()}
    shapes.update({name: (n,) for name in ("q", "qd", "tau", "tau_applied", "s_r", "v_r")})
    shapes.update({"x": (7,), "x_des": (7,), "xd": (6,), "xd_des": (6,), "e": (m,), "s_o": (m,)})
    shapes["v_o"] = (m,)
    shapes.update({name: (6 * k,) for name in _WRENCHES})
    shapes.update({"P_r_hat": (p,), "P_o_hat": (10,), "P_o_true": (10,), "H": (k,)})
    shapes["null_grad"] = (k,)
    if getattr(controller, "lyapunov_extension", None) is not None:
        shapes.update(dict(zip(COMPOSITE_DATASETS, ((m + n,), ()), strict=True)))
    return shapes


def planned_samples(built) -> int:
    """The rows a run of ``built`` records when it reaches its end: one per control period + 1."""
    return int(round(built.scenario.simulation.duration / built.control_period)) + 1


def _xyzquat(placement: pin.SE3) -> np.ndarray:
    return pin.SE3ToXYZQUAT(placement).copy()


def _allocated(f: h5py.File, name: str, shape: tuple[int, ...], fill) -> None:
    """A contiguous dataset allocated at creation (its later writes touch only data).

    Filled with ``fill`` (an int or a float), or, with ``None``, left as it comes (float:
    every byte is written afterwards).
    """
    dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    dcpl.set_layout(h5py.h5d.CONTIGUOUS)
    dcpl.set_alloc_time(h5py.h5d.ALLOC_TIME_EARLY)
    if fill is None:
        dcpl.set_fill_time(h5py.h5d.FILL_TIME_NEVER)
        fill = np.float64(np.nan)
    else:
        dcpl.set_fill_time(h5py.h5d.FILL_TIME_ALLOC)
        fill = np.asarray(fill, dtype="<i8" if isinstance(fill, int) else "<f8")
        dcpl.set_fill_value(fill)
    dcpl.set_obj_track_times(False)
    space = h5py.h5s.create_simple(shape) if shape else h5py.h5s.create(h5py.h5s.SCALAR)
    h5py.h5d.create(f.id, name.encode(), h5py.h5t.py_create(fill.dtype), space, dcpl=dcpl)


class TrajectoryWriter:
    """Streams samples into ``trajectory.h5`` so that the file is readable at every moment.

    The file is created (whole, with no samples) here; :meth:`append` copies a row into
    its buffer (so the row's arrays may change afterwards) and writes ``flush_every`` rows
    at a time; :meth:`close` gives the file its exact lengths
    and final status. How a kill at any moment is survived: see the module docstring.
    Memory does not grow with the run: only the rows not yet flushed are held.
    """

    def __init__(self, path: str | Path, built, flush_every: int = 250):
        self.path = Path(path)
        self.built = built
        self.flush_every = int(flush_every)
        system = built.system
        self.capacity = planned_samples(built)
        self._shapes = sample_shapes(system, built.controller)
        odd = sorted((set(self._shapes) ^ set(DATASETS)) - set(COMPOSITE_DATASETS))
        if odd:
            raise ValueError(f"DATASETS and sample_shapes disagree on {odd}")
        task = system.task
        self._wrench_columns = np.array(
            [6 * i + r for i in range(system.n_robots) for r in task.rows], dtype=np.int64
        )
        self._buffer: _Block | None = None  # rows not yet written (about flush_every)
        self._rows = 0  # rows in the file (its n_samples)
        self._fd: int | None = None
        self._offsets: dict[str, int] = {}
        self._create()

    # -- the file before the first sample ---------------------------------------------------
    def _create(self) -> None:
        tmp = self.path.with_name(f".{self.path.name}.part")
        with (
            _write_errors(tmp),
            h5py.File(tmp, "w", alignment_threshold=1, alignment_interval=8) as f,
        ):
            self._write_attributes(f)
            for name, shape in self._shapes.items():
                _allocated(f, name, (self.capacity, *shape), np.nan)
            _allocated(f, "n_samples", (), 0)
        os.replace(tmp, self.path)
        with h5py.File(self.path, "r") as f:  # where each dataset's rows lie in the file
            self._offsets = {name: f[name].id.get_offset() for name in (*self._shapes, "n_samples")}
        self._fd = os.open(self.path, os.O_RDWR)

    def _write_attributes(self, f: h5py.File) -> None:
        system = self.built.system
        names = [r.name for r in system.robots]
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["robot_names"] = names
        f.attrs["joint_names"] = [f"{r.name}/{j}" for r in system.robots for j in r.joint_names]
        f.attrs["n_i"] = [r.nv for r in system.robots]
        f.attrs["task_dim"] = system.task.dim
        f.attrs["task"] = system.task.name
        f.attrs["control_period"] = self.built.control_period
        w = self.built.controller.weighting
        f.attrs["weighting"] = w.kind
        f.attrs["weighting_rate"] = w.rate
        f.attrs["squeeze"] = self.built.scenario.controller.squeeze
        change = self.built.scenario.load.change
        f.attrs["load_change_time"] = -1.0 if change is None else change.time
        f.attrs["base_placements"] = np.array([_xyzquat(r.base) for r in system.robots])
        f.attrs["grasp_placements"] = np.array(
            [_xyzquat(g) for g in system.transform_grasp_to_load]
        )
        f.attrs["planned_samples"] = self.capacity
        f.attrs["complete"] = False
        f.attrs["failure"] = UNFINISHED
        from coopadapt import __version__

        f.attrs["coopadapt_version"] = __version__
        f.attrs["conditions"] = json.dumps(run_conditions(self.built))
        f.create_dataset("P_r_true", data=np.concatenate([r.parameters for r in system.robots]))

    # -- samples ----------------------------------------------------------------------------
    def append(self, row: dict) -> None:
        """Buffer one row (copied at once); write the buffer every ``flush_every`` rows."""
        if self.samples >= self.capacity:
            raise ValueError(f"{self.path} was planned for {self.capacity} samples, no more")
        if self._buffer is None:
            self._buffer = _Block(row, self._shapes, self.flush_every)
        self._buffer.append(row)
        if self._buffer.count >= self.flush_every:
            self.flush()

    def _blocks(self) -> Iterator[tuple[str, np.ndarray]]:
        """Each dataset's buffered rows (NaN where the rows lack it), wrenches in 6 rows a grasp."""
        block = self._buffer
        count = block.count
        for name, shape in self._shapes.items():
            rows = block.rows(name)
            if rows is None:
                yield name, np.full((count, *shape), np.nan)
            elif name in _WRENCHES and rows.shape[1] == self._wrench_columns.size != shape[0]:
                full = np.zeros((count, *shape))
                full[:, self._wrench_columns] = rows
                yield name, full
            else:
                yield name, rows.reshape(count, *shape)

    def flush(self) -> None:
        """Write the buffered rows, then the new ``n_samples``.

        Writing the same rows again is harmless, so a flush cut short (by an exception) is
        simply done again by the next one; until ``n_samples`` is written the rows do not
        count.
        """
        if self._buffer is None or not self._buffer.count or self._fd is None:
            return
        count = self._buffer.count
        for name, block in self._blocks():
            row_bytes = 8 * int(np.prod(self._shapes[name]))
            _write_all(self._fd, block, self._offsets[name] + self._rows * row_bytes)
        _write_all(self._fd, np.array([self._rows + count], "<i8"), self._offsets["n_samples"])
        self._rows += count
        self._buffer = None

    @property
    def samples(self) -> int:
        """Rows recorded so far (flushed or not)."""
        return self._rows + (0 if self._buffer is None else self._buffer.count)

    # -- the end ----------------------------------------------------------------------------
    def close(self, failure: str | None = None, complete: bool = False) -> None:
        """Write what is left, give the file its exact lengths and its status.

        ``failure`` is the diagnosis of a run that stopped early (``"interrupted"``, a
        divergence); ``complete`` says that the run reached its end. A SIGINT arriving
        meanwhile waits until the file is closed (see :mod:`coopadapt.interrupts`).
        """
        if self._fd is None:
            return
        with shielded():
            try:
                self.flush()
                tmp = self.path.with_name(f".{self.path.name}.closing")
                with _write_errors(tmp):
                    self._write_final(tmp, failure, complete)
            finally:
                os.close(self._fd)
                self._fd = None
            os.replace(tmp, self.path)

    def _write_final(self, tmp: Path, failure: str | None, complete: bool) -> None:
        """The file of exact lengths at ``tmp``: HDF5 builds it, the rows are copied as bytes.

        Its datasets are contiguous and allocated at creation, like the first file's, so the
        rows of each (``n_samples`` of them, contiguous at the start of its storage in the
        first file) go over in one kernel-side copy, neither decoded nor re-encoded.
        """
        rows = self._rows
        with (
            h5py.File(self.path, "r") as src,
            h5py.File(tmp, "w", rdcc_nbytes=0) as dst,  # no cache: a failed write raises here
        ):
            for key, value in src.attrs.items():
                dst.attrs[key] = value
            dst.attrs["complete"] = bool(complete)
            dst.attrs["failure"] = failure or ""
            dst.create_dataset("P_r_true", data=src["P_r_true"][()])
            dst.create_dataset("n_samples", data=np.int64(rows))
            for name, shape in self._shapes.items():
                _allocated(dst, name, (rows, *shape), None)
            offsets = {name: dst[name].id.get_offset() for name in self._shapes}
        fd = os.open(tmp, os.O_WRONLY)
        try:
            for name, shape in self._shapes.items():
                if offsets[name] is not None:  # None: no bytes (no rows)
                    size = rows * 8 * int(np.prod(shape))
                    _copy_bytes(self._fd, self._offsets[name], fd, offsets[name], size)
        finally:
            os.close(fd)

    def discard(self) -> None:
        """Close without finishing (the folder that holds the file is being removed)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


@contextmanager
def _write_errors(path: Path) -> Iterator[None]:
    """HDF5's failed writes (h5py raises them as ValueError or RuntimeError) as ``OSError``.

    The errno HDF5 puts in its message (28: no space left, 27: file too large) is kept;
    the partial file is removed.
    """
    try:
        yield
    except (OSError, ValueError, RuntimeError) as err:
        Path(path).unlink(missing_ok=True)
        found = re.search(r"errno = (\d+)", str(err))
        if isinstance(err, OSError) and err.errno is not None or found is None:
            raise
        code = int(found.group(1))
        raise OSError(code, os.strerror(code), str(path)) from err


class _Block:
    """Rows not yet written, packed as they come: one row of numbers and one of arrays each.

    The datasets the block holds are those of its first row. A row's arrays go into its
    row of ``arrays`` in one ``concatenate``, while they are still in the cache (packing
    them at the flush instead reads every row's arrays back from memory: about 7 us a row
    against 2 for the default scenario).
    """

    def __init__(self, first: dict, shapes: dict[str, tuple[int, ...]], size: int):
        self.names = [name for name, shape in shapes.items() if shape and name in first]
        self.number_names = [name for name, shape in shapes.items() if not shape and name in first]
        self.sizes = [int(np.size(first[name])) for name in self.names]
        self.ends = np.cumsum(self.sizes, dtype=np.int64).tolist()
        self.arrays = np.empty((size, self.ends[-1] if self.ends else 0))
        self.numbers = np.empty((size, len(self.number_names)))
        self._arrays_of, self._numbers_of = _picker(self.names), _picker(self.number_names)
        self.count = 0

    def append(self, row: dict) -> None:
        """Copy one row in (the block grows if it is full: a flush failed)."""
        i = self.count
        if i == self.arrays.shape[0]:
            self.arrays = np.concatenate([self.arrays, np.empty_like(self.arrays)])
            self.numbers = np.concatenate([self.numbers, np.empty_like(self.numbers)])
        np.concatenate(self._arrays_of(row), out=self.arrays[i])
        self.numbers[i] = self._numbers_of(row)
        self.count = i + 1

    def rows(self, name: str) -> np.ndarray | None:
        """The block's rows of one dataset, ``(count, size)``; None if it does not hold it."""
        if name in self.number_names:
            return self.numbers[: self.count, self.number_names.index(name), None]
        if name not in self.names:
            return None
        j = self.names.index(name)
        return self.arrays[: self.count, self.ends[j] - self.sizes[j] : self.ends[j]]


def _picker(names: list[str]):
    """``row -> tuple`` of the values of ``names`` (``operator.itemgetter``, always a tuple)."""
    if len(names) > 1:
        return operator.itemgetter(*names)
    return lambda row: tuple(row[name] for name in names)


def _write_all(fd: int, array: np.ndarray, offset: int) -> None:
    """``pwrite`` every byte of a C-contiguous array at ``offset`` (retrying short writes)."""
    view = memoryview(np.ascontiguousarray(array)).cast("B")
    while view:
        written = os.pwrite(fd, view, offset)
        view, offset = view[written:], offset + written


def _copy_bytes(src: int, src_offset: int, dst: int, dst_offset: int, size: int) -> None:
    """Copy ``size`` bytes between two files (``copy_file_range``, else read and write)."""
    try:
        while size:
            done = os.copy_file_range(src, dst, size, src_offset, dst_offset)
            if not done:
                raise OSError(errno.EIO, "short copy", "trajectory.h5")
            size, src_offset, dst_offset = size - done, src_offset + done, dst_offset + done
    except OSError as err:
        if err.errno not in (errno.EXDEV, errno.ENOSYS, errno.EOPNOTSUPP, errno.EINVAL):
            raise
        while size:  # a file system or kernel without the system call
            block = os.pread(src, min(size, 1 << 24), src_offset)
            if not block:
                raise OSError(errno.EIO, "short read", "trajectory.h5") from err
            _write_all(dst, np.frombuffer(block, np.uint8), dst_offset)
            size, src_offset, dst_offset = (
                size - len(block),
                src_offset + len(block),
                dst_offset + len(block),
            )
