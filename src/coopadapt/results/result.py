"""``Result``: what ``simulate`` returns, the recorded signals, the summary and the claims."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from coopadapt.results.folder import write_atomic

__all__ = ["Result", "summary_text"]


def summary_text(summary: dict) -> str:
    """The text of ``summary.json``."""
    return json.dumps(summary, indent=2, allow_nan=True) + "\n"


@dataclass
class Result:
    """A finished (or stopped) run: the recorded signals, the claims and where it was written.

    ``data`` maps each dataset of ``trajectory.h5`` to its array, read from the file when
    asked (:class:`~coopadapt.results.TrajectoryData`); ``result["e"]`` is
    ``np.asarray(result.data["e"])``.
    """

    data: Mapping
    summary: dict
    out_dir: Path | None = None
    failure: str | None = None
    claims: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return np.asarray(self.data[name])

    def write_summary(self, path: Path) -> None:
        """Write summary.json (whole or not at all)."""
        write_atomic(path, summary_text(self.summary))
