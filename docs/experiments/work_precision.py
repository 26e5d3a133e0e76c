"""The work-precision figure: load-path error against cost, coopadapt's plant and MuJoCo.

Draws ``docs/figures/work_precision.png`` (log-log: error of the load's path in m against
wall time per simulated second, one line per simulator setting) from the ``work_precision``
points of a bench JSON (``coopadapt bench --out bench.json``), or, without ``--json``,
measures them first (:func:`coopadapt.bench.work_precision.measure`, about 15 s) and also
writes them to ``--write`` when given. What the points are: docs/performance.md.

Run from the repository root:
    .venv/bin/python docs/experiments/work_precision.py --json bench.json
    .venv/bin/python docs/experiments/work_precision.py --write runs/work_precision.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from coopadapt.bench import work_precision  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
FIGURE = ROOT / "docs" / "figures" / "work_precision.png"
STYLE = {  # label -> (colour, marker, line style)
    "coopadapt (rigid chain, RK4)": ("black", "o", "-"),
    "MuJoCo RK4, weld tc = 2 dt": ("tab:blue", "s", "-"),
    "MuJoCo RK4, weld tc = dt/2 (refsafe off)": ("tab:cyan", "D", "-"),
    "MuJoCo RK4, weld tc = 2 dt, default solimp": ("tab:purple", "v", ":"),
    "MuJoCo Euler, weld tc = 2 dt": ("tab:orange", "^", "--"),
    "MuJoCo implicitfast, weld tc = 2 dt": ("tab:red", "x", "--"),
}


def draw(result: dict, path: Path) -> None:
    """The figure of a bench result's ``work_precision`` points."""
    points = result["work_precision"]
    ref = result["work_precision_reference"]
    fig, ax = plt.subplots(figsize=(10.0, 5.0), dpi=110)
    labels = list(dict.fromkeys(p["label"] for p in points))
    for label in labels:
        line = sorted((p for p in points if p["label"] == label), key=lambda p: p["us_per_sim_s"])
        colour, marker, style = STYLE.get(label, ("grey", ".", "-"))
        cost_ms = [p["us_per_sim_s"] / 1e3 for p in line]
        error = [p["error_m"] for p in line]
        ax.plot(cost_ms, error, style, color=colour, marker=marker, label=label)
        low = [p["us_per_sim_s"] / 1e3 * (1 - p["us_per_sim_s_spread"] / 2) for p in line]
        high = [p["us_per_sim_s"] / 1e3 * (1 + p["us_per_sim_s_spread"] / 2) for p in line]
        ax.hlines(error, low, high, color=colour, linewidth=0.8, alpha=0.6)
        for p, x, y in zip(line, cost_ms, error, strict=True):
            ax.annotate(
                f"{p['step_s'] * 1e3:.3g}",
                (x, y),
                textcoords="offset points",
                xytext=(4, 3),
                fontsize=6,
                color=colour,
            )
    ax.axhspan(1e-9, 1e-6, color="0.92", zorder=0, label="accuracies judged (1e-9 .. 1e-6 m)")
    ax.axhline(ref["self_convergence_m"], color="0.5", linewidth=0.8, linestyle="-.")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.annotate(
        "reference's self-convergence",
        (ax.get_xlim()[0], ref["self_convergence_m"]),
        textcoords="offset points",
        xytext=(4, 3),
        fontsize=7,
        color="0.4",
    )
    ax.set_xlabel("cost: wall time per simulated second (ms/s), median of repeats")
    ax.set_ylabel("max load position error over the run (m)")
    ax.set_title(
        f"Two Pandas and the box, default run's torques, {ref['horizon_s']:.1f} s\n"
        f"reference: coopadapt at {ref['step_s'] * 1e6:.2f} us; labels: step dt (ms)",
        fontsize=9,
    )
    ax.grid(True, which="both", linewidth=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main() -> None:
    """Read or measure the points, draw the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="a bench JSON with work_precision points")
    parser.add_argument("--write", type=Path, help="write the measured points here (JSON)")
    parser.add_argument("--out", type=Path, default=FIGURE, help="the figure (PNG)")
    args = parser.parse_args()
    if args.json:
        result = json.loads(args.json.read_text())
    else:
        result = work_precision.measure(quick=False)
        if args.write:
            args.write.parent.mkdir(parents=True, exist_ok=True)
            args.write.write_text(json.dumps(result, indent=2) + "\n")
    if not result.get("work_precision"):
        raise SystemExit("no work_precision points (is mujoco installed?)")
    draw(result, args.out)
    print("\n".join(work_precision.describe(result)))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
