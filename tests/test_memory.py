"""Memory does not grow with the duration of a run: samples stream to the file.

The measurement of peak RSS (10 s against 100 s of the default scenario) is a command in
README's "Results folder" section, not a test: this is its fast regression guard.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

_SCRIPT = """
import json, sys
import coopadapt as ca
from coopadapt.scenario import load_scenario

def peak():  # the process's peak resident set (VmHWM), bytes
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM"):
            return int(line.split()[1]) * 1024

data = load_scenario(sys.argv[1]).resolved()
data["simulation"]["duration"] = 0.02
ca.simulate(data)  # kernels loaded, caches filled
growth = {}
for duration in (0.3, 3.0):
    data["simulation"]["duration"] = duration
    open("/proc/self/clear_refs", "w").write("5")  # resets VmHWM to the current RSS
    start = peak()
    result = ca.simulate(data)
    assert result.summary["samples"] == round(duration * 500) + 1
    growth[duration] = peak() - start
print(json.dumps(growth))
"""


@pytest.mark.skipif(not Path("/proc/self/clear_refs").exists(), reason="needs Linux /proc")
def test_peak_memory_of_a_run_does_not_grow_with_its_duration():
    # Measured (growth of the peak RSS during the run, planar 4R scenario, a fresh
    # process): 1.5 MB for 0.3 s and 1.6-1.7 MB for 3 s; main before streaming kept every
    # row and read the file back: 1.6 MB and 17.3 MB. 5 MB between the two catches a third
    # of main's growth and is well above the noise seen (0.3 MB).
    proc = subprocess.run(
        [sys.executable, "-c", _SCRIPT, str(ROOT / "scenarios" / "planar_4r.toml")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    growth = json.loads(proc.stdout)
    assert growth["3.0"] - growth["0.3"] < 5e6, growth
