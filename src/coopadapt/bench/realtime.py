"""The 1 kHz loop figures: the controller against the exact plant in another process.

* ``realtime_1khz``: the default scenario controlled at 1 kHz by
  :func:`coopadapt.realtime.run_simulated` (the runner and the simulated robot each pinned
  to a CPU of their own), over 10^5 periods (2000 with ``--quick``): the controller's
  latency percentiles ``p50_us``, ``p99_us``, ``p999_us``, ``max_us`` (from reading a sample
  to writing its torque), ``missed_fraction`` (samples whose torque was written after their
  deadline, or never), ``cycles``, the response times from the period's start
  (``response_*_us``), the robot's own step times and tick lateness (``robot``), the
  settings used, the goal (p99.9 <= 300 us, misses <= 0.1 %), ``host_steal_s``, the CPU
  time the virtual machine's host took from it during the run
  (:class:`coopadapt.bench.stats.HostSteal`), and ``other_tasks_s`` with
  ``other_tasks_top``, the CPU time the machine's other tasks used meanwhile, in all and
  the largest by name (:class:`coopadapt.bench.stats.OtherTasks`). docs/realtime.md
  defines each figure.
"""

from __future__ import annotations

from coopadapt.bench.stats import HostSteal, OtherTasks
from coopadapt.realtime import LoopReport, at_rate, run_simulated
from coopadapt.scenario import DEFAULT_SCENARIO, Scenario, load_scenario

__all__ = ["measure", "run_measured", "describe", "SETTINGS", "GOAL"]

CYCLES = {False: 100_000, True: 2_000}  # full, quick
#: how the bench runs the loop (run_simulated's options): the robot spins the whole 1 ms
#: period (it never sleeps), the runner the last 0.8 ms before each deadline
SETTINGS = {"spin_s": 8e-4, "robot_spin_s": 1e-3, "priority": None}
#: issue 18's goal for two Pandas
GOAL = {"p999_us": 300.0, "missed_fraction": 1e-3}


def run_measured(scenario: Scenario, cycles: int, **options) -> tuple[LoopReport, dict]:
    """:func:`run_simulated` with ``options``: its report, and its figures with what else ran.

    What else ran: the host's steal (``host_steal_s``) and the machine's other tasks
    (``other_tasks_s``, ``other_tasks_top``), over the whole :func:`run_simulated` call
    (the build, the robot process's start and the loop). ``settings``: the ``options``
    given (the robot's spin as it ran is in ``robot.spin_s``).
    """
    with HostSteal() as steal, OtherTasks() as others:
        report = run_simulated(scenario, cycles, **options)
    return report, report.figures() | {
        "host_steal_s": steal.seconds,
        "other_tasks_s": others.seconds,
        "other_tasks_top": others.top,
        "settings": dict(options),
    }


def measure(quick: bool = False) -> dict:
    """The ``realtime_1khz`` figures above, as a dict."""
    scenario = at_rate(load_scenario(DEFAULT_SCENARIO), 1000.0)
    _, figures = run_measured(scenario, CYCLES[quick], **SETTINGS)
    return {"realtime_1khz": figures | {"goal": GOAL}}  # figures["settings"]: SETTINGS


def describe(result: dict) -> list[str]:
    """The 1 kHz loop figures as table lines."""
    f = result.get("realtime_1khz")
    if f is None:
        return []
    met = f["p999_us"] <= GOAL["p999_us"] and f["missed_fraction"] <= GOAL["missed_fraction"]
    robot = f["robot"]
    steal, others = f.get("host_steal_s"), f.get("other_tasks_s")
    meanwhile = []
    if steal is not None:
        meanwhile.append(f"the host took {1e3 * steal:.0f} ms of CPU meanwhile")
    if others is not None:
        top = ", ".join(f"{name} {1e3 * s:.0f} ms" for name, s in f.get("other_tasks_top", []))
        top = f" ({top})" if top else ""
        meanwhile.append(f"the machine's other tasks used {1e3 * others:.0f} ms{top}")
    host = "".join(f"; {part}" for part in meanwhile)
    return [
        f"1 kHz loop ({f['cycles']} periods)    latency p50 {f['p50_us']:.0f} us, p99 "
        f"{f['p99_us']:.0f}, p99.9 {f['p999_us']:.0f}, max {f['max_us']:.0f}; missed "
        f"{100 * f['missed_fraction']:.3f} % ({f['late']} late, {f['skipped']} skipped); "
        f"goal p99.9 <= 300 us, missed <= 0.1 %: {'met' if met else 'not met'}",
        f"  plant process (us)           step p50 {robot.get('plant_p50_us', float('nan')):.0f}"
        f", p99.9 {robot.get('plant_p999_us', float('nan')):.0f}; tick late p99.9 "
        f"{robot.get('tick_late_p999_us', float('nan')):.0f}; torques held "
        f"{robot.get('held', 0)} of {robot.get('ticks', 0)} ticks{host}",
    ]
