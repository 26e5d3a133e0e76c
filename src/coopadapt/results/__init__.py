"""The results folder: ``trajectory.h5`` (a stable schema), ``summary.json`` and ``Result``.

=================== ================================================================
module              what it holds
=================== ================================================================
``trajectory_file`` the ``trajectory.h5`` schema (``DATASETS``), its writer and reader
``summary``         ``judge`` (the claims of a run) and ``summarize`` (summary.json)
``result``          ``Result``, what :func:`coopadapt.simulate` returns
=================== ================================================================
"""

from coopadapt.results.result import Result
from coopadapt.results.summary import judge, summarize
from coopadapt.results.trajectory_file import DATASETS, TrajectoryWriter, read_trajectory

__all__ = ["TrajectoryWriter", "Result", "read_trajectory", "judge", "summarize", "DATASETS"]
