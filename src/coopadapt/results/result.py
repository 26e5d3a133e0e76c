"""``Result``: what ``simulate`` returns, the recorded signals, the summary and the claims."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Result"]


@dataclass
class Result:
    """A finished (or stopped) run: the recorded signals, the claims and where it was written."""

    data: dict
    summary: dict
    out_dir: Path | None = None
    failure: str | None = None
    claims: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return np.asarray(self.data[name])

    def write_summary(self, path: Path) -> None:
        """Write summary.json."""
        Path(path).write_text(json.dumps(self.summary, indent=2, allow_nan=True) + "\n")
