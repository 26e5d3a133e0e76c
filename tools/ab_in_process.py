"""The default loop's period, this working tree against a commit, alternated in one process.

Not run by pytest. Timing two versions in turn from separate processes, seconds apart, does
not resolve a few per cent on this project's VM: its speed drifts by 30 % within minutes
with no steal time shown (``/proc/stat``), and two runs of one version side by side on the
two vCPUs differ by up to 40 %. This tool loads both versions into one process instead: the
commit's ``src/coopadapt`` is extracted (``git archive``) into a temporary folder and renamed
``coopadapt_ab`` (every ``coopadapt`` module name in its sources), so the two packages, their
kernels and their caches are apart. It builds the default scenario with each, shortened to
``DURATION`` seconds (0.4 s: 201 periods), warms both, then runs them in turn, ``ROUNDS``
times (30), the order swapped every round, and prints each one's median period and the
median and quartiles of the per-round ratio (this tree over the commit). Two copies of one
version read 1.010 (quartiles 0.987-1.056) and 1.002 (0.973-1.033) in two trials on
2026-12-24.

    .venv/bin/python tools/ab_in_process.py <commit> [ROUNDS] [DURATION]

The period here is the whole of ``Built.run`` over the periods, the recording included.
"""

from __future__ import annotations

import io
import re
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import coopadapt.scenario as here

ROOT = Path(__file__).resolve().parents[1]
NAME = "coopadapt_ab"


def extract(commit: str, into: Path) -> None:
    """The commit's package, renamed ``coopadapt_ab``, under ``into``."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, "src/coopadapt"],
        check=True,
        capture_output=True,
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    package = into / NAME
    (into / "src" / "coopadapt").rename(package)
    word = re.compile(r"\bcoopadapt\b")
    for path in package.rglob("*.py"):
        path.write_text(word.sub(NAME, path.read_text()))


def periods_us(built, periods: int) -> float:
    """One run's wall time per period (us)."""
    start = time.perf_counter()
    built.run()
    return (time.perf_counter() - start) / periods * 1e6


def main(commit: str, rounds: int, duration: float) -> None:
    """Print the two medians and the ratio's median and quartiles."""
    with tempfile.TemporaryDirectory() as folder:
        extract(commit, Path(folder))
        sys.path.insert(0, folder)
        import coopadapt_ab.scenario as there  # noqa: PLC0415 (extracted just now)

        builds = []
        for module in (here, there):
            scenario = module.load_scenario(module.DEFAULT_SCENARIO)
            built = module.build(scenario.with_updates({"simulation.duration": duration}))
            built.warm_up()
            built.run()
            builds.append(built)
        periods = round(duration * scenario.simulation.control_rate) + 1
        ours, theirs, ratios = [], [], []
        for r in range(rounds):
            if r % 2 == 0:
                a = periods_us(builds[0], periods)
                b = periods_us(builds[1], periods)
            else:
                b = periods_us(builds[1], periods)
                a = periods_us(builds[0], periods)
            ours.append(a)
            theirs.append(b)
            ratios.append(a / b)
    low, _, high = statistics.quantiles(ratios, n=4)
    print(
        f"this tree {statistics.median(ours):.1f} us a period, {commit} "
        f"{statistics.median(theirs):.1f} us (medians of {rounds}); this tree / {commit}: "
        f"{statistics.median(ratios):.4f} (quartiles {low:.4f}-{high:.4f})"
    )


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args:
        sys.exit(__doc__)
    main(
        args[0],
        int(args[1]) if len(args) > 1 else 30,
        float(args[2]) if len(args) > 2 else 0.4,
    )
