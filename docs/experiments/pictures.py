"""The pictures of docs/figures and the README, from the example scenarios.

Runs each example scenario into ``runs/pictures/<name>/`` (report.png, animation.mp4 with
the robots' meshes, internal-force arrows on), prints how long each animation took to
render, and writes ``docs/figures/default_report.png``, ``docs/figures/frame_pandas.png``,
``docs/figures/frame_three_arms.png`` and ``docs/figures/figure1_ppp.png``.

Run from the repository root:  .venv/bin/python docs/experiments/pictures.py
(about 3 minutes on 2 cores; ``--quick``: each scenario for 0.5 s into
``runs/pictures-quick/``, docs/figures untouched). The sweep figure comes from
``coopadapt sweep scenarios/sweeps/mass_vs_weighting.toml --out runs/mass_vs_weighting``
(its ``summary.png``, copied to ``docs/figures/sweep_mass_vs_weighting.png``).
"""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

from PIL import Image

import coopadapt as ca
from coopadapt.report import write_run_pictures
from coopadapt.report.figure1 import write_figure1
from coopadapt.scenario import build, load_scenario
from coopadapt.viz import RunScene
from coopadapt.viz.animation import render_still

ROOT = Path(__file__).resolve().parents[2]
FIGURES = ROOT / "docs" / "figures"
RUNS = ROOT / "runs" / "pictures"
SCENARIOS = [
    "default",
    "planar_4r",
    "figure1_ppp",
    "three_arms_plate",
    "baxter_box",
    "payload_change",
]


def main() -> None:
    """Run the examples, render them, write the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="0.5 s runs; docs/ untouched")
    args = parser.parse_args()
    figures = ROOT / "runs" / "pictures-quick" / "figures" if args.quick else FIGURES
    runs = ROOT / "runs" / "pictures-quick" if args.quick else RUNS
    figures.mkdir(parents=True, exist_ok=True)
    for name in SCENARIOS:
        scenario = load_scenario(ROOT / "scenarios" / f"{name}.toml")
        if args.quick:
            scenario = scenario.with_updates({"simulation.duration": 0.5})
        out = runs / name
        result = ca.simulate(scenario, out, force=True, report=True, animate=False)
        built = build(scenario)
        start = time.perf_counter()
        write_run_pictures(
            out, built, result.data, result.summary, report=False, animate=True, forces=True
        )
        print(
            f"{name}: animation.mp4 rendered in {time.perf_counter() - start:.1f} s "
            f"({scenario.simulation.duration:g} s simulated, 20 frames/s)"
        )
        scene = RunScene.from_run(scenario, built.system.robots, result.data)
        if name == "default":
            shutil.copy(out / "report.png", figures / "default_report.png")
            still = min(5.0, scenario.simulation.duration)
            Image.fromarray(render_still(scene, still, forces=True)).save(
                figures / "frame_pandas.png"
            )
        if name == "three_arms_plate":
            still = min(2.5, scenario.simulation.duration)
            Image.fromarray(render_still(scene, still)).save(figures / "frame_three_arms.png")
        if name == "figure1_ppp":
            write_figure1(
                figures / "figure1_ppp.png",
                scenario,
                built.system.robots,
                result.data,
                scene.colours,
            )
    for path in sorted(figures.glob("*.png")):
        print(f"{path.relative_to(ROOT)}: {path.stat().st_size / 1000:.0f} kB")


if __name__ == "__main__":
    main()
