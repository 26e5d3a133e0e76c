"""The results folder: ``trajectory.h5`` (a versioned schema), ``summary.json`` and ``Result``.

=================== ================================================================
module              what it holds
=================== ================================================================
``trajectory_file`` the ``trajectory.h5`` schema (``DATASETS``, format 2), its writer
``trajectory_data`` its reader (datasets on demand) and the status of a run's file
``folder``          ``ResultsFolder``: a run's folder, written in full or not at all
``summary``         ``judge`` (the claims of a run) and ``summarize`` (summary.json)
``result``          ``Result``, what :func:`coopadapt.simulate` returns, and ``load_results``
=================== ================================================================
"""

from coopadapt.results.folder import ResultsFolder, ResultsFolderError, write_atomic
from coopadapt.results.result import Result, load_results
from coopadapt.results.summary import judge, summarize
from coopadapt.results.trajectory_data import (
    TrajectoryData,
    TrajectoryStatus,
    read_trajectory,
    trajectory_status,
)
from coopadapt.results.trajectory_file import DATASETS, FORMAT_VERSION, TrajectoryWriter

__all__ = [
    "TrajectoryWriter",
    "TrajectoryData",
    "TrajectoryStatus",
    "Result",
    "load_results",
    "ResultsFolder",
    "ResultsFolderError",
    "read_trajectory",
    "trajectory_status",
    "write_atomic",
    "judge",
    "summarize",
    "DATASETS",
    "FORMAT_VERSION",
]
