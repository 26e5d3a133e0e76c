"""The docs' experiments run from scenario or sweep files through the public API or the CLI.

Each of ``docs/experiments/*.py`` is read, not run (they take from seconds to minutes; the
report of issue 17 lists the runs): it must not import the test helpers, must say how to
run it in the form that works after the README's quick start, and every command the README
and docs/ give for an experiment must name a script that exists, in that same form.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = sorted((ROOT / "docs" / "experiments").glob("*.py"))
TEST_MODULES = {p.stem for p in (ROOT / "tests").glob("*.py")}
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
COMMAND = re.compile(r"([\w./]*)python3? (docs/experiments/[\w./-]+\.py)")


def _imports(tree: ast.Module) -> set[str]:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("path", [pytest.param(p, id=p.name) for p in EXPERIMENTS])
def test_an_experiment_uses_coopadapt_not_the_tests(path):
    text = path.read_text()
    tree = ast.parse(text)
    assert not _imports(tree) & TEST_MODULES, _imports(tree) & TEST_MODULES
    assert '"tests"' not in text and "'tests'" not in text  # no sys.path into tests/
    assert "coopadapt" in _imports(tree) or '"-m", "coopadapt"' in text  # the API or the CLI
    docstring = ast.get_docstring(tree)
    assert f".venv/bin/python docs/experiments/{path.name}" in docstring


def test_every_experiment_command_in_the_docs_works_after_the_quick_start():
    found = []
    for doc in DOCS:
        for prefix, script in COMMAND.findall(doc.read_text()):
            found.append(script)
            assert prefix == ".venv/bin/", f"{doc.name}: {prefix}python {script}"
            assert (ROOT / script).is_file(), f"{doc.name}: {script}"
    assert len(set(found)) >= 6, found  # the docs name most of the experiments
