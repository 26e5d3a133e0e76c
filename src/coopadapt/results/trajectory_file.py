"""``trajectory.h5``: the schema, the writer that appends rows as a run goes, the reader.

``trajectory.h5`` holds one row per control sample (N rows), written as the run goes (so an
interrupted run leaves a valid, readable file with the rows so far):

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
P_r_true            (p,)         true robot parameters
V, V_balance        (N,)         Lyapunov function (53) and V + int(rho^T K rho) (J)
w                   (N,)         weighting w(t)
H, null_grad        (N, k)       redundancy cost H_i and ||P_J grad H_i||
grasp_residual      (N,)         largest grasp pose error (m, rad)
s_r, s_o            (N, n), (N, m) joint and load velocity errors qdot - v_r, xdot - v_o
=================== ============ ==========================================================

Attributes: ``robot_names``, ``joint_names`` (one string per joint, prefixed by the robot
name), ``n_i``, ``task_dim``, ``task``, ``control_period``, ``weighting``, ``weighting_rate``,
``base_placements`` and ``grasp_placements`` (k, 7: position and quaternion x, y, z, w),
``coopadapt_version``, ``complete`` (False until the run ended normally), ``failure`` and
``conditions`` (JSON: the gains, weighting, costs, desired internal wrenches, faults, sensors
and remedies of the run, :func:`coopadapt.analysis.run_conditions`; what ``verify`` reads to
decide which claims apply). Files older than ``F_e_true``, ``v_r``, ``v_o`` and
``conditions`` still read; the claims then fall back to the controller's own signals.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pinocchio as pin

from coopadapt.analysis import run_conditions
from coopadapt.errors import CoopAdaptError

__all__ = ["TrajectoryWriter", "read_trajectory", "DATASETS"]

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
)


def _xyzquat(placement: pin.SE3) -> np.ndarray:
    return pin.SE3ToXYZQUAT(placement).copy()


class TrajectoryWriter:
    """Appends recorded rows to ``trajectory.h5``, flushing every ``flush_every`` rows."""

    def __init__(self, path: Path | None, built, flush_every: int = 500):
        self.path = None if path is None else Path(path)
        self.built = built
        self.task = built.system.task
        self.flush_every = flush_every
        self._buffer: list[dict] = []
        if self.path is None:  # in memory only: the same schema, nothing on disk
            self._file = h5py.File(f"mem-{id(self)}.h5", "w", driver="core", backing_store=False)
        else:
            self._file = h5py.File(self.path, "w")
        self._rows = 0
        self._datasets: dict = {}
        self._write_attributes()

    def _write_attributes(self):
        system = self.built.system
        f = self._file
        names = [r.name for r in system.robots]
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
        f.attrs["base_placements"] = np.array(
            [_xyzquat(r.model.jointPlacements[1]) for r in system.robots]
        )
        f.attrs["grasp_placements"] = np.array(
            [_xyzquat(g) for g in system.transform_grasp_to_load]
        )
        f.attrs["complete"] = False
        f.attrs["failure"] = ""
        from coopadapt import __version__

        f.attrs["coopadapt_version"] = __version__
        f.attrs["conditions"] = json.dumps(run_conditions(self.built))
        f.create_dataset("P_r_true", data=np.concatenate([r.parameters for r in system.robots]))

    def append(self, row: dict) -> None:
        """Buffer one row; write the buffer out every ``flush_every`` rows."""
        self._buffer.append(row)
        if len(self._buffer) >= self.flush_every:
            self.flush()

    def _block(self, name: str) -> np.ndarray:
        """One dataset's buffered rows as an array, wrenches embedded in 6 rows a grasp."""
        block = np.asarray([row[name] for row in self._buffer], dtype=float)
        if name in ("F_e", "F_e_true", "F_I", "F_I_des") and not self.task.is_full:
            k = block.shape[1] // self.task.dim
            full = np.zeros((block.shape[0], k, 6))
            full[:, :, list(self.task.rows)] = block.reshape(-1, k, self.task.dim)
            block = full.reshape(block.shape[0], 6 * k)
        return block

    def flush(self) -> None:
        """Write the buffered rows and flush the file to disk."""
        if not self._buffer:
            return
        n_new = len(self._buffer)
        for name in DATASETS:
            if name not in self._buffer[0]:
                continue
            block = self._block(name)
            ds = self._datasets.get(name)  # h5py's lookup by name costs about 1 ms
            if ds is None:
                self._datasets[name] = self._file.create_dataset(
                    name,
                    data=block,
                    maxshape=(None, *block.shape[1:]),
                    chunks=(256, *block.shape[1:]),
                    compression="lzf",  # fast; gzip cost more than the simulation
                )
            else:
                ds.resize(self._rows + n_new, axis=0)
                ds[self._rows :] = block
        self._rows += n_new
        self._buffer.clear()
        self._file.flush()

    def close(self, failure: str | None = None, complete: bool = False) -> dict | None:
        """Write what is left, mark the file complete or not, close it; return its contents."""
        if self._file is None:
            return None
        self.flush()
        self._file.attrs["complete"] = complete
        self._file.attrs["failure"] = failure or ""
        contents = _contents(self._file)
        self._file.close()
        self._file = None
        return contents


def _contents(f: h5py.File) -> dict[str, object]:
    data = {name: f[name][()] for name in f}
    data["attrs"] = {
        k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in f.attrs.items()
    }
    return data


def read_trajectory(path: str | Path) -> dict[str, object]:
    """Every dataset and attribute of a ``trajectory.h5`` (datasets as arrays)."""
    path = Path(path)
    if not path.is_file():
        raise CoopAdaptError(f"no trajectory file at {str(path)!r}; give a run's output folder")
    try:
        with h5py.File(path, "r") as f:
            data = _contents(f)
    except OSError as err:
        raise CoopAdaptError(f"{str(path)!r} is not a readable HDF5 file: {err}") from err
    return data
