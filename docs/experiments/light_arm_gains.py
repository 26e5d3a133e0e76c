"""Why the UR and TIAGo example scenarios use gentler gains than the default Panda one.

``scenarios/two_ur5.toml`` is run (a) 1 s with the default gains (k_r = 10, k_o = 50 on
every row, weighting capped at 10) at 500 Hz and at 2 kHz, and with only the angular rows
of k_o lowered to 5; (b) 12 s with its own gentler gains (k_r = 3, k_o = 40 / 4) and the
weighting capped at 10, then at 3 (its setting). Prints whether each run diverged, its
final tracking error, the largest joint velocity error ``|s_r|`` late in the run (after
3 s, or in its second half) and Theorem 1's verdict.

Run from the repository root:  .venv/bin/python docs/experiments/light_arm_gains.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import coopadapt as ca

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_GAINS = {"k_r": 10.0, "k_o": 50.0, "weighting": {"kind": "capped", "w_max": 10.0}}


def _run(label: str, base, duration: float, rate: float, controller: dict) -> None:
    scenario = base.with_updates(
        {
            "controller": controller,  # merged key by key into the file's [controller]
            "simulation": {"duration": duration, "control_rate": rate},
            "outputs.report": False,
        }
    )
    result = ca.simulate(scenario)
    late = result["t"] >= min(3.0, 0.5 * result["t"][-1])
    s_r = np.linalg.norm(result["s_r"], axis=1)
    verdict = result.claims["theorem1"].status
    outcome = "ran" if result.failure is None else f"diverged at {result['t'][-1]:.3f} s"
    print(
        f"| {label} | {outcome} | {result.summary['final_error']:.3g} | "
        f"{s_r[late].max():.3g} | {verdict} |"
    )


def main() -> None:
    """Run the cases and print a Markdown table."""
    base = ca.load_scenario(ROOT / "scenarios" / "two_ur5.toml")
    print("| run | outcome | final error (m, rad) | max |s_r| late (rad/s) | Theorem 1 |")
    print("|---|---|---|---|---|")
    _run("default gains, 500 Hz, 1 s", base, 1.0, 500.0, DEFAULT_GAINS)
    _run("default gains, 2 kHz, 1 s", base, 1.0, 2000.0, DEFAULT_GAINS)
    angular = DEFAULT_GAINS | {"k_o": [50.0, 50.0, 50.0, 5.0, 5.0, 5.0]}
    _run("default gains, angular k_o 5, 500 Hz, 1 s", base, 1.0, 500.0, angular)
    capped_10 = {"weighting": {"kind": "capped", "rate": 0.5, "w_max": 10.0}}
    _run("its gains, w_max 10, 12 s", base, 12.0, 500.0, capped_10)
    _run("its gains, w_max 3, 12 s", base, 12.0, 500.0, {})


if __name__ == "__main__":
    main()
