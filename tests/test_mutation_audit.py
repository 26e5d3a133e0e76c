"""The mutation audit's mutants still name lines of the code (tools/mutation_audit.py).

The audit is not run by pytest (an hour or more); this checks only that each mutant's
line occurs exactly once in its file, so that a refactoring that moves a line shows here
rather than as an audit that stops at that mutant.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _audit():
    spec = importlib.util.spec_from_file_location(
        "mutation_audit", ROOT / "tools" / "mutation_audit.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("mutation_audit", module)
    spec.loader.exec_module(module)
    return module


AUDIT = _audit()


@pytest.mark.parametrize("mutant", [pytest.param(m, id=m.name) for m in AUDIT.MUTANTS])
def test_each_mutant_replaces_one_line_that_exists(mutant):
    count = AUDIT.occurrences(ROOT, mutant)
    assert count == 1, f"{mutant.name}: {mutant.old!r} found {count} times in {mutant.path}"
    assert mutant.new != mutant.old
