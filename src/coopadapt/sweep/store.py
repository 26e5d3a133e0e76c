"""A sweep folder: ``cases/<id>.json`` (one finished case each) and what is rebuilt from them.

A case's id is a hash of its whole scenario (the base file's contents, the overrides and
the axis values; :func:`coopadapt.sweep.spec.case_id`), so a second run on the folder
skips exactly the cases that already ran with the same scenario. A case file that cannot
be read (cut short by a crash, edited by hand) counts as not run: the case runs again and
the file is replaced. Case files of other ids (an earlier definition of the sweep) stay in
``cases/`` and out of ``results.parquet`` and ``summary.png``.
"""

from __future__ import annotations

import json
from pathlib import Path

from coopadapt.results.folder import write_atomic

__all__ = ["read_case", "finished_cases", "collect", "write_table"]


def read_case(path: Path) -> dict | None:
    """The row in a case file, or None if it is not a readable row of the case it names."""
    try:
        row = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(row, dict) or row.get("case_id") != Path(path).stem:
        return None
    if not isinstance(row.get("status"), str):
        return None
    return row


def finished_cases(out_dir: Path, ids: list[str]) -> tuple[dict[str, dict], int]:
    """The readable rows of the cases ``ids``, and how many readable case files are others'."""
    wanted = set(ids)
    rows: dict[str, dict] = {}
    foreign = 0
    for path in sorted((Path(out_dir) / "cases").glob("*.json")):
        row = read_case(path)
        if row is None:
            continue
        if path.stem in wanted:
            rows[path.stem] = row
        else:
            foreign += 1
    return rows, foreign


def collect(out_dir: Path) -> list[dict]:
    """Every readable case row of a sweep folder (whatever sweep it came from)."""
    paths = sorted((Path(out_dir) / "cases").glob("*.json"))
    return [row for row in map(read_case, paths) if row is not None]


def write_table(out_dir: Path, rows: list[dict]) -> Path:
    """Write results.parquet: one row a case."""
    import pandas as pd

    path = Path(out_dir) / "results.parquet"
    write_atomic(path, lambda tmp: pd.DataFrame(rows).to_parquet(tmp, index=False))
    return path
