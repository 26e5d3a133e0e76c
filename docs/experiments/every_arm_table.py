"""Every arm of example-robot-data in the standard cooperative scenario: a Markdown table.

The cases are those of ``tests/test_every_arm.py`` (defined in ``tests/arms.py``): each arm
as a facing pair holding a 2 kg box, lifting it 2 cm in 0.3 s with wrong estimates, both
arms of the dual-arm robots, two example scenarios, and the models that must be refused.
Prints one row a case: the models, their joints, the degree of redundancy for the 6-D
task, the outcome (ran to the end, diverged, or the one-line refusal), the final tracking
error and a command that shows the robot as coopadapt loads it.

Run from the repository root:  python docs/experiments/every_arm_table.py
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

import numpy as np  # noqa: E402

import coopadapt as ca  # noqa: E402
from arms import ARM_CASES  # noqa: E402


def _command(case) -> str:
    if case.id.endswith(".toml"):
        return f"`coopadapt run scenarios/{case.id}`"
    return f"`coopadapt robots {case.scenario['robots'][0]['model']}`"


def main() -> None:
    """Run every case and print the table."""
    print("| case | joints | redundancy (6-D task) | outcome | final error (m, rad) | command |")
    print("|---|---|---|---|---|---|")
    for case in ARM_CASES:
        try:
            result = ca.simulate(case.scenario)
        except ca.CoopAdaptError as err:
            text = str(err).split(": ", 1)[1]
            print(f"| {case.id} | | | refused: {text} | | {_command(case)} |")
            continue
        n = [int(k) for k in result.data["attrs"]["n_i"]]
        spare = ", ".join(str(k - 6) for k in n)
        outcome = "ran to the end" if result.failure is None else f"diverged: {result.failure}"
        error = float(np.linalg.norm(result["e"][-1]))
        joints = ", ".join(str(k) for k in n)
        print(f"| {case.id} | {joints} | {spare} | {outcome} | {error:.3g} | {_command(case)} |")


if __name__ == "__main__":
    main()
