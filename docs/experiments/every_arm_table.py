"""Every arm of example-robot-data in the standard cooperative scenario: a Markdown table.

The cases are those of ``scenarios/sweeps/every_arm.toml`` (the cases of
``tests/test_every_arm.py``): each arm as a facing pair holding a 2 kg box, lifting it 2 cm
in 0.3 s with wrong estimates, both arms of the dual-arm robots, and the models that must
be refused; then two example scenarios shortened to 0.3 s. Each case runs through
:func:`coopadapt.simulate`; prints one row a case: the models, their joints, the degree of
redundancy for the 6-D task, the outcome (ran to the end, diverged, or the one-line
refusal), the final tracking error and a command that shows the robot as coopadapt loads
it. (``coopadapt sweep scenarios/sweeps/every_arm.toml --out runs/every_arm`` runs the
same cases on Dask into a table.)

Run from the repository root:  .venv/bin/python docs/experiments/every_arm_table.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import coopadapt as ca
from coopadapt.sweep import expand_cases, load_sweep

ROOT = Path(__file__).resolve().parents[2]
SWEEP = ROOT / "scenarios" / "sweeps" / "every_arm.toml"
EXAMPLES = ("tiago_arm_and_panda.toml", "two_ur5.toml")


def _short(model: str) -> str:
    return Path(model).stem + " URDF" if model.endswith(".urdf") else model


def _label(robots: list[dict]) -> str:
    models = [_short(r["model"]) for r in robots]
    return f"{models[0]} pair" if len(set(models)) == 1 else " and ".join(models)


def _cases():
    """(label, scenario, command) of every case: the sweep's, then the two examples."""
    for case in expand_cases(load_sweep(SWEEP)):
        robots = case["scenario"]["robots"]
        yield _label(robots), case["scenario"], f"`coopadapt robots {robots[0]['model']}`"
    for name in EXAMPLES:
        scenario = ca.load_scenario(ROOT / "scenarios" / name).with_updates(
            {"simulation.duration": 0.3, "outputs.report": False}  # the start of its path
        )
        yield name, scenario, f"`coopadapt run scenarios/{name}`"


def main() -> None:
    """Run every case and print the table."""
    print("| case | joints | redundancy (6-D task) | outcome | final error (m, rad) | command |")
    print("|---|---|---|---|---|---|")
    for label, scenario, command in _cases():
        try:
            result = ca.simulate(scenario)
        except ca.CoopAdaptError as err:
            text = str(err).split(": ", 1)[1]
            print(f"| {label} | | | refused: {text} | | {command} |")
            continue
        n = [int(k) for k in result.attrs["n_i"]]
        spare = ", ".join(str(k - 6) for k in n)
        outcome = "ran to the end" if result.failure is None else f"diverged: {result.failure}"
        error = float(np.linalg.norm(result["e"][-1]))
        joints = ", ".join(str(k) for k in n)
        print(f"| {label} | {joints} | {spare} | {outcome} | {error:.3g} | {command} |")


if __name__ == "__main__":
    main()
