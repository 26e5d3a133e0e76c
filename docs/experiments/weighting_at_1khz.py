"""The paper's exponential weighting in a sampled 1 kHz loop, against the constant and capped ones.

Runs ``scenarios/weighting_1khz.toml`` (two planar 4R arms carry a 2.5 kg box along a
circle, 5 cm radius, 4 s period, robot parameters off by up to 30 % and a 1 kg guess for the
load, control at 1 kHz with a zero-order hold, 12 s) with three weightings, through
:meth:`Scenario.with_updates` and :func:`coopadapt.simulate`. Prints when each run diverged
(if it did) and its largest tracking error after 5 s, and writes
``docs/figures/weighting_1khz.png`` (``--quick``: 6 s runs, the figure in ``runs/``).

Run from the repository root:  .venv/bin/python docs/experiments/weighting_at_1khz.py
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import coopadapt as ca  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "weighting_1khz.toml"
RUNS = {
    "exponential (paper), lambda = 1/s": {"kind": "exponential", "rate": 1.0},
    "capped, lambda = 1/s, w_max = 10": {"kind": "capped", "rate": 1.0, "w_max": 10.0},
    "constant (Slotine-Li)": {"kind": "constant"},
}


def main() -> None:
    """Run the three weightings, print the table, draw the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="6 s runs; figure in runs/")
    args = parser.parse_args()
    base = ca.load_scenario(SCENARIO)
    if args.quick:
        base = base.with_updates({"simulation.duration": 6.0})
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    print(
        f"{'weighting':38s} {'diverged at (s)':>16s} {'max |e| 5 s..end (m, rad)':>26s}"
        f" {'wall (s)':>9s}"
    )
    for label, weighting in RUNS.items():
        start = time.time()
        result = ca.simulate(base.with_updates({"controller.weighting": weighting}))
        t = result["t"]
        e = np.linalg.norm(result["e"], axis=1)
        late = e[t >= 5.0].max() if (t >= 5.0).any() else float("nan")
        diverged = f"{t[-1]:.3f}" if result.failure else "-"
        print(f"{label:38s} {diverged:>16s} {late:26.3g} {time.time() - start:9.1f}")
        axes[0].semilogy(t, np.maximum(e, 1e-12), label=label)
        axes[1].semilogy(t, result["w"], label=label)
        axes[2].semilogy(t, np.maximum(result["V"], 1e-12), label=label)
    axes[0].set_ylabel("|e| (m, rad)")
    axes[1].set_ylabel("weight w")
    axes[2].set_ylabel("V (J)")
    axes[2].set_xlabel("t (s)")
    axes[0].legend(fontsize=8)
    axes[0].set_title("Two planar 4R arms, 1 kHz zero-order hold, wrong parameters")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    folder = ROOT / ("runs" if args.quick else "docs/figures")
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "weighting_1khz.png"
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
