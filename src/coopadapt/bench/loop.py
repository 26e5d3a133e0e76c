"""The loop figures: the default scenario's real-time factor and where a period's time goes.

* ``rtf_default``: simulated seconds per wall second of the default scenario, report excluded
  (the median of three runs, all in ``rtf_default_runs``);
* ``default_us_per_period``: where each control period's time goes (sensors, controller,
  record, plant) in the median run.
"""

from __future__ import annotations

import time

from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario

__all__ = ["measure", "describe"]


def measure(quick: bool = False) -> dict:
    """The loop figures above, as a dict."""
    scenario = load_scenario(DEFAULT_SCENARIO)
    if quick:
        scenario = scenario.with_updates({"simulation.duration": 1.0})
    runs = []  # (wall, timings) of repeated runs: this machine's timings vary by some 10 %
    for _ in range(1 if quick else 3):
        built = build(scenario)
        timings: dict[str, float] = {}
        start = time.perf_counter()
        built.run(timings=timings)
        runs.append((time.perf_counter() - start, timings))
    runs.sort(key=lambda run: run[0])
    wall, timings = runs[len(runs) // 2]  # the median run
    duration = scenario.simulation.duration
    periods = round(duration * scenario.simulation.control_rate) + 1
    return {
        "rtf_default": duration / wall,
        "rtf_default_runs": [duration / w for w, _ in runs],
        "default_wall_s": wall,
        "default_duration_s": duration,
        "default_us_per_period": {
            part: seconds / periods * 1e6 for part, seconds in timings.items()
        }
        | {"total": wall / periods * 1e6},
    }


def describe(result: dict) -> list[str]:
    """The loop figures as table lines."""
    return [
        f"default scenario               {result['default_duration_s']:.1f} s simulated in "
        f"{result['default_wall_s']:.2f} s: real-time factor {result['rtf_default']:.2f} (median; "
        + ", ".join(f"{r:.2f}" for r in result["rtf_default_runs"])
        + ")",
        "  per control period (us)      "
        + "  ".join(f"{k} {v:.0f}" for k, v in result["default_us_per_period"].items()),
    ]
