"""The paper's exponential weighting in a sampled 1 kHz loop, against the constant and capped ones.

Two planar 4R arms carry a 2.5 kg box along a circle (5 cm radius, 4 s period) with robot
parameters off by up to 30 % and a 1 kg guess for the load, control at 1 kHz (zero-order
hold), 12 s. Prints when each run diverged (if it did) and its tracking error, and writes
``docs/figures/weighting_1khz.png``.

Run from the repository root:  python docs/experiments/weighting_at_1khz.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

from coopadapt.control import Gains, QuadraticCost, Weighting  # noqa: E402
from coopadapt.trajectory import Circle  # noqa: E402
from systems import run_loop, two_planar_arms, wrong_estimates  # noqa: E402

RUNS = {
    "exponential (paper), lambda = 1/s": Weighting("exponential", 1.0),
    "capped, lambda = 1/s, w_max = 10": Weighting("capped", 1.0, 10.0),
    "constant (Slotine-Li)": Weighting("constant"),
}


def main(duration: float = 12.0, period: float = 1e-3) -> None:
    system, q, pose = two_planar_arms(4)
    costs = [QuadraticCost(q[s]) for s in system.slices]
    gains = Gains(
        gamma=3.0,
        k_r=10.0,
        k_o=50.0,
        adaptation_robot=0.02,
        adaptation_load=0.5,
        null_space_gain=3.0,
    )
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    print(
        f"{'weighting':38s} {'diverged at (s)':>16s} {'max |e| 5 s..end (m, rad)':>26s}"
        f" {'wall (s)':>9s}"
    )
    for label, weighting in RUNS.items():
        start = time.time()
        log, _ = run_loop(
            system,
            q,
            pose,
            trajectory=Circle(pose, 0.05, 4.0, ramp=1.0),
            duration=duration,
            period=period,
            estimates=wrong_estimates(system),
            gains=gains,
            costs=costs,
            weighting=weighting,
        )
        t = log.array("t")
        e = np.linalg.norm(log.array("e"), axis=1)
        late = e[t >= 5.0].max() if (t >= 5.0).any() else float("nan")
        diverged = f"{t[-1]:.3f}" if log.failure else "-"
        print(f"{label:38s} {diverged:>16s} {late:26.3g} {time.time() - start:9.1f}")
        axes[0].semilogy(t, np.maximum(e, 1e-12), label=label)
        axes[1].semilogy(t, log.array("w"), label=label)
        axes[2].semilogy(t, np.maximum(log.array("V"), 1e-12), label=label)
    axes[0].set_ylabel("|e| (m, rad)")
    axes[1].set_ylabel("weight w")
    axes[2].set_ylabel("V (J)")
    axes[2].set_xlabel("t (s)")
    axes[0].legend(fontsize=8)
    axes[0].set_title("Two planar 4R arms, 1 kHz zero-order hold, wrong parameters")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    out = ROOT / "docs" / "figures" / "weighting_1khz.png"
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
