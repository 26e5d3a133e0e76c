"""Reading ``trajectory.h5``: its datasets on demand, and the status of the run it holds.

:class:`TrajectoryData` is a mapping ``name -> array`` over an open file that reads a
dataset only when asked (memory does not grow with the length of the run) and keeps only
the rows that hold samples, so a file left by a killed run (see
:mod:`coopadapt.results.trajectory_file`) reads like any other; ``data["attrs"]`` holds
the attributes. :func:`trajectory_status` says, without reading the samples, whether a
run is complete, stopped early (diverged, interrupted) or was never closed (killed).
Format 1 files (no ``format_version``) are read too.
"""

from __future__ import annotations

import copy
import weakref
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from coopadapt.errors import CoopAdaptError
from coopadapt.results.trajectory_file import DATASETS, INTERRUPTED, UNFINISHED

__all__ = ["TrajectoryData", "TrajectoryStatus", "read_trajectory", "trajectory_status"]


def _open(path: Path) -> h5py.File:
    if not path.is_file():
        raise CoopAdaptError(f"no trajectory file at {str(path)!r}; give a run's output folder")
    try:
        return h5py.File(path, "r")
    except OSError as err:
        raise CoopAdaptError(f"{str(path)!r} is not a readable HDF5 file: {err}") from err


def _sample_count(f: h5py.File) -> int:
    if "n_samples" in f:
        return int(f["n_samples"][()])
    return int(f["t"].shape[0]) if "t" in f else 0  # format 1: the datasets' length


def _plain(value):
    return value.tolist() if isinstance(value, np.ndarray) else value


class TrajectoryData(Mapping):
    """The datasets of a ``trajectory.h5`` by name, read on access; ``["attrs"]``: attributes.

    Per-sample datasets (:data:`~coopadapt.results.DATASETS`) give their first
    :attr:`n_samples` rows. The file stays open while this object lives (or until
    :meth:`close`); ``keep`` is any object to keep alive as long (a temporary folder).
    """

    def __init__(self, path: str | Path, *, keep=None, stride: int = 1):
        self.path = Path(path)
        self._file = _open(self.path)
        self._keep = keep
        self._stride = int(stride)
        self.n_samples = _sample_count(self._file)
        self.attrs = {key: _plain(value) for key, value in self._file.attrs.items()}
        self._names = [name for name in self._file if name != "n_samples"]
        weakref.finalize(self, self._file.close)

    def __getitem__(self, name: str):
        if name == "attrs":
            return self.attrs
        if name not in self._names:
            raise KeyError(name)
        dataset = self._file[name]
        if name not in DATASETS:
            return dataset[()]
        n, step = self.n_samples, self._stride
        if step == 1 or n == 0:
            return dataset[:n]
        rows = dataset[:n:step]
        if (n - 1) % step:  # always end with the last sample
            rows = np.concatenate([rows, dataset[n - 1 : n]])
        return rows

    def __iter__(self) -> Iterator[str]:
        yield from self._names
        yield "attrs"

    def __len__(self) -> int:
        return len(self._names) + 1

    def to_dict(self) -> dict[str, object]:
        """Every dataset read into memory, and a copy of the attributes: a plain dict to edit."""
        return {
            name: (copy.deepcopy(self.attrs) if name == "attrs" else self[name]) for name in self
        }

    def decimated(self, max_samples: int) -> TrajectoryData:
        """The same file read at every k-th sample (and the last), at most about ``max_samples``."""
        stride = max(1, -(-self.n_samples // max(1, int(max_samples))))
        return TrajectoryData(self.path, keep=self._keep, stride=stride)

    def close(self) -> None:
        """Close the file (reading afterwards fails)."""
        self._file.close()

    def __enter__(self) -> TrajectoryData:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_trajectory(path: str | Path) -> TrajectoryData:
    """The datasets and attributes of a ``trajectory.h5``, read on access (a mapping)."""
    return TrajectoryData(path)


@dataclass(frozen=True)
class TrajectoryStatus:
    """What a ``trajectory.h5`` says about its run, without reading the samples."""

    samples: int  # rows holding samples
    planned_samples: int | None  # rows of a run to its end (None in format 1)
    last_time: float | None  # time of the last sample (s), None without samples
    complete: bool  # the run reached its end
    failure: str  # "" or the reason it stopped (see trajectory_file)
    format_version: int

    @property
    def state(self) -> str:
        """``complete``, ``diverged``, ``interrupted`` or ``unfinished`` (never closed)."""
        if self.complete:
            return "complete"
        if self.failure == UNFINISHED:
            return "unfinished"
        if self.failure == INTERRUPTED:
            return "interrupted"
        return "diverged" if self.failure else "unfinished"

    def describe(self) -> str:
        """One line: the run's state and how many samples the file holds."""
        held = (
            "no samples"
            if not self.samples
            else f"{self.samples} samples up to t = {self.last_time:.4g} s"
        )
        planned = f" of {self.planned_samples} planned" if self.planned_samples else ""
        if self.state == "complete":
            return f"complete run: {held}"
        reason = {
            "interrupted": "interrupted",
            "unfinished": "never closed (still running, or killed)",
            "diverged": self.failure,
        }[self.state]
        return f"partial run ({reason}): {held}{planned}"


def trajectory_status(path: str | Path) -> TrajectoryStatus:
    """The :class:`TrajectoryStatus` of the run a ``trajectory.h5`` holds."""
    path = Path(path)
    with _open(path) as f:
        n = _sample_count(f)
        planned = f.attrs.get("planned_samples")
        return TrajectoryStatus(
            samples=n,
            planned_samples=None if planned is None else int(planned),
            last_time=float(f["t"][n - 1]) if n else None,
            complete=bool(f.attrs.get("complete", False)),
            failure=str(f.attrs.get("failure", "")),
            format_version=int(f.attrs.get("format_version", 1)),
        )
