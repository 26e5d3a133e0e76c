"""A warm Numba cache never runs stale code: an edit to a callee in another file recompiles.

Numba checks a cached kernel against its own file only; coopadapt's cache locators
(kernels/__init__.py) stamp every kernel with a hash of all kernels/*.py. The test copies
the package, runs a kernel in a fresh process (compiled and cached), runs it again (loaded
from the cache), edits the function it calls in another file, and runs it a third time.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import coopadapt

SCRIPT = """
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from coopadapt.kernels.lyapunov import lyapunov_value  # calls linalg.quadratic_form_upper
import coopadapt.kernels
assert coopadapt.kernels.__file__.startswith(sys.argv[1]), coopadapt.kernels.__file__
value, _ = lyapunov_value(
    1.0, np.ones(2), np.zeros(2), np.zeros(3), np.zeros(3), np.eye(2), np.eye(3), np.eye(6),
    np.array([0, 1, 5]), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1),
    np.zeros(1), np.ones(2), np.ones(3),
)
stats = lyapunov_value.stats
print(json.dumps({"value": value, "hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values())}))
"""


def _run(root: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}  # the in-tree cache
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(root)], capture_output=True, text=True, env=env
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_editing_a_callee_in_another_kernel_file_recompiles_the_cached_caller(tmp_path):
    package = Path(coopadapt.__file__).parent
    shutil.copytree(package, tmp_path / "coopadapt", ignore=shutil.ignore_patterns("__pycache__"))
    first = _run(tmp_path)
    assert first["value"] == 1.0 and first["misses"] == 1  # 1/2 rho^T D rho, D = I, rho = 1
    second = _run(tmp_path)
    assert second["value"] == 1.0 and second["hits"] == 1  # the cache is used
    linalg = tmp_path / "coopadapt" / "kernels" / "linalg.py"
    source = linalg.read_text()
    edited = source.replace(
        "        out += x[i] * (a[i, i] * x[i] + 2.0 * row)\n    return out\n",
        "        out += x[i] * (a[i, i] * x[i] + 2.0 * row)\n    return 3.0 * out\n",
    )
    assert edited != source
    linalg.write_text(edited)
    third = _run(tmp_path)
    assert third["value"] == 3.0, third  # stale code would still give 1.0
    assert third["misses"] == 1
