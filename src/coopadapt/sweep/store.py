"""A sweep folder's case files (``cases/<id>.json``) and the table rebuilt from them."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass


__all__ = ["write_atomic", "collect", "write_table"]


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def collect(out_dir: Path) -> list[dict]:
    """Every finished case row of a sweep folder."""
    rows = []
    for path in sorted((Path(out_dir) / "cases").glob("*.json")):
        rows.append(json.loads(path.read_text()))
    return rows


def write_table(out_dir: Path) -> Path:
    """Rebuild results.parquet from the case files."""
    import pandas as pd

    frame = pd.DataFrame(collect(out_dir))
    path = Path(out_dir) / "results.parquet"
    frame.to_parquet(path, index=False)
    return path
