"""The loop figures: the default scenario's real-time factor, its set-up, and a whole run.

* ``rtf_default``: simulated seconds per wall second of the default scenario's closed loop
  alone (built and warmed up beforehand, nothing recorded to a file): the median of three
  runs, all in ``rtf_default_runs``;
* ``default_us_per_period``: where each control period's time goes (sensors, controller,
  record, plant) in the median run;
* ``setup_s``: from the scenario file to the first control step in a process that has run
  a case before (kernels loaded, robot models cached): ``load_scenario``, ``build`` and
  the warm-up's two control periods, as :func:`coopadapt.simulate` runs them; the median
  and spread of repeats (:func:`coopadapt.bench.stats.median_spread`);
* ``setup_first_s``: the same in a fresh process, kernels cached on disk (URDF parsing and
  Numba's cache loads included, the imports not: those are ``import_s``), over fresh
  processes;
* ``rtf_end_to_end``: a 10 s default run through :func:`coopadapt.simulate` into a fresh
  folder, set-up included, ``trajectory.h5`` and ``summary.json`` written, the report
  pictures off (drawing them is a choice of the run, not of the simulation): simulated
  seconds per wall second of the whole call, median and spread.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from coopadapt.bench.stats import median_spread
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario

__all__ = ["measure", "describe"]

END_TO_END_DURATION = 10.0  # s, the default scenario's own duration

# a fresh interpreter: its imports, then the set-up, each timed (kernels cached on disk)
_FIRST_SETUP = """
import json, time
start = time.perf_counter()
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario
imported = time.perf_counter()
build(load_scenario(DEFAULT_SCENARIO)).warm_up()
print(json.dumps([imported - start, time.perf_counter() - imported]))
"""


def _setup_once() -> float:
    """Wall seconds from the scenario file to the first control step (warm-up included)."""
    start = time.perf_counter()
    build(load_scenario(DEFAULT_SCENARIO)).warm_up()
    return time.perf_counter() - start


def _first_setup() -> tuple[float, float]:
    """(imports, set-up) wall seconds in a fresh interpreter."""
    done = subprocess.run(
        [sys.executable, "-c", _FIRST_SETUP], capture_output=True, text=True, check=True
    )
    imported, setup = json.loads(done.stdout.strip().splitlines()[-1])
    return imported, setup


def _end_to_end(duration: float) -> float:
    """Wall seconds of one :func:`coopadapt.simulate` call into a fresh folder."""
    from coopadapt.api import simulate

    scenario = load_scenario(DEFAULT_SCENARIO).with_updates({"simulation.duration": duration})
    with tempfile.TemporaryDirectory(prefix="coopadapt-bench-") as work:
        start = time.perf_counter()
        simulate(scenario, Path(work) / "run", report=False, animate=False)
        return time.perf_counter() - start


def measure(quick: bool = False) -> dict:
    """The loop figures above, as a dict."""
    scenario = load_scenario(DEFAULT_SCENARIO)
    if quick:
        scenario = scenario.with_updates({"simulation.duration": 1.0})
    runs = []  # (wall, timings) of repeated runs: this machine's timings vary by some 10 %
    for _ in range(1 if quick else 3):
        built = build(scenario)
        built.warm_up()
        timings: dict[str, float] = {}
        start = time.perf_counter()
        built.run(timings=timings)
        runs.append((time.perf_counter() - start, timings))
    runs.sort(key=lambda run: run[0])
    wall, timings = runs[len(runs) // 2]  # the median run
    duration = scenario.simulation.duration
    periods = round(duration * scenario.simulation.control_rate) + 1
    setups = [_setup_once() for _ in range(3 if quick else 7)]
    firsts = [_first_setup() for _ in range(1 if quick else 3)]
    end_to_end = [_end_to_end(END_TO_END_DURATION) for _ in range(1 if quick else 3)]
    return {
        "rtf_default": duration / wall,
        "rtf_default_runs": [duration / w for w, _ in runs],
        "default_wall_s": wall,
        "default_duration_s": duration,
        "default_us_per_period": {
            part: seconds / periods * 1e6 for part, seconds in timings.items()
        }
        | {"total": wall / periods * 1e6},
        "setup_s": median_spread(setups),
        "setup_first_s": median_spread([setup for _, setup in firsts]),
        "import_s": median_spread([imported for imported, _ in firsts]),
        "rtf_end_to_end": median_spread([END_TO_END_DURATION / w for w in end_to_end]),
        "end_to_end_wall_s": median_spread(end_to_end),
    }


def _spread(figure: dict, unit: str = "", digits: int = 2) -> str:
    """``median unit (min-max, n runs)``."""
    return (
        f"{figure['median']:.{digits}f}{unit} ({figure['min']:.{digits}f}-"
        f"{figure['max']:.{digits}f}, {len(figure['runs'])} runs)"
    )


def describe(result: dict) -> list[str]:
    """The loop figures as table lines."""
    lines = [
        f"default scenario, loop only    {result['default_duration_s']:.1f} s simulated in "
        f"{result['default_wall_s']:.2f} s: real-time factor {result['rtf_default']:.2f} (median; "
        + ", ".join(f"{r:.2f}" for r in result["rtf_default_runs"])
        + ")",
        "  per control period (us)      "
        + "  ".join(f"{k} {v:.0f}" for k, v in result["default_us_per_period"].items()),
    ]
    if "setup_s" in result:  # absent from bench files written before these figures
        lines += [
            f"set-up, scenario to 1st step   {_spread(result['setup_s'], ' s', 3)}; "
            f"fresh process {_spread(result['setup_first_s'], ' s', 3)} "
            f"after imports of {result['import_s']['median']:.2f} s",
            f"default scenario, end to end   simulate() of {END_TO_END_DURATION:.0f} s, files "
            f"written, no pictures: real-time factor {_spread(result['rtf_end_to_end'])}",
        ]
    return lines
