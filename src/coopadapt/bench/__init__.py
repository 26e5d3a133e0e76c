"""``coopadapt bench``: timings of the controller, the plant and a whole run, on this machine.

Everything is measured in one bench run, side by side, so the ratios mean something (the
step figures in fresh processes, the 1 kHz loop against a second process). The figures come
in sections, one module each, run in this order; each module's docstring lists
its keys in the JSON (``coopadapt bench --out FILE.json``):

* :mod:`coopadapt.bench.machine`: the CPU, the Python build and a speed probe of the host,
  with the libraries' versions;
* :mod:`coopadapt.bench.steps`: one controller step, one plant step, the Pinocchio floor,
  by number of robots and of joints;
* :mod:`coopadapt.bench.loop`: the default scenario's real-time factor and where a control
  period's time goes;
* :mod:`coopadapt.bench.mujoco_peer`: MuJoCo stepping the same chain;
* :mod:`coopadapt.bench.work_precision`: accuracy against cost, coopadapt and MuJoCo
  replaying the same torques on the same chain;
* :mod:`coopadapt.bench.realtime`: the controller at 1 kHz against the plant in another process;
* :mod:`coopadapt.bench.sweep`: a sweep on 1 and 2 workers (``--sweep FILE`` only).

Shared pieces: :mod:`coopadapt.bench.stats` (percentiles, medians with their spread) and
:mod:`coopadapt.bench.systems` (k Pandas around one box).
"""

from __future__ import annotations

import json
from pathlib import Path

from coopadapt.bench import loop, machine, mujoco_peer, realtime, steps, sweep, work_precision
from coopadapt.bench.sweep import sweep_scaling

__all__ = ["SECTIONS", "run_benchmarks", "format_table", "write_json", "sweep_scaling"]

#: the bench's sections in the order they run: modules with ``measure(quick) -> dict`` and
#: ``describe(result) -> list[str]``
SECTIONS = (machine, steps, loop, mujoco_peer, work_precision, realtime)


def run_benchmarks(quick: bool = False) -> dict:
    """Every section's figures in one dict, the machine's first."""
    out: dict = {}
    for section in SECTIONS:
        out |= section.measure(quick)
    if out["mujoco_step_us"]["us"]:
        out["plant_over_mujoco"] = out["plant_step_us"]["p50"] / out["mujoco_step_us"]["us"]
    return out


def format_table(result: dict) -> str:
    """The benchmark figures as a short table, section by section."""
    lines = []
    for section in (*SECTIONS, sweep):
        lines += section.describe(result)
    return "\n".join(lines)


def write_json(result: dict, path: Path) -> None:
    """Write the figures as JSON."""
    Path(path).write_text(json.dumps(result, indent=2) + "\n")
