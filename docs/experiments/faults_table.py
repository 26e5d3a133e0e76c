"""What each fault does to tracking, internal force and estimates, with and without remedies.

Runs every scenario of ``scenarios/faults/`` twice: as it is (its robust-adaptation remedy
on) and with ``[controller.robust]`` reset to the paper's law; prints a Markdown table and
writes it to ``docs/faults.md``.

Run from the repository root:  .venv/bin/python docs/experiments/faults_table.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import coopadapt as ca

ROOT = Path(__file__).resolve().parents[2]
HEADER = (
    "| fault | remedy | diverged | mean error, 2nd half (m, rad) | final internal-force "
    "error (N) | final load mass estimate / truth (kg) | robot estimate change (relative) "
    "| peak applied torque (N m) |\n|---|---|---|---|---|---|---|---|"
)


def _row(name: str, label: str, result) -> str:
    s = result.summary
    p_r = result["P_r_hat"]
    drift = float(np.linalg.norm(p_r[-1] - p_r[0]) / np.linalg.norm(p_r[0]))
    torque = float(np.abs(result["tau_applied"]).max())
    diverged = f"yes: {round(s['duration_s'], 2)} s" if s["failure"] else "no"
    return (
        f"| {name} | {label} | {diverged} "
        f"| {s['mean_error_second_half']:.2e} | {s['final_internal_force_error_N']:.3g} "
        f"| {s['final_load_mass_estimate_kg']:.2f} / {s['load_mass_kg']:.2f} "
        f"| {drift:.3f} | {torque:.1f} |"
    )


def main() -> None:
    """Run every fault scenario with and without its remedy; write docs/faults.md."""
    rows = [HEADER]
    for path in sorted((ROOT / "scenarios" / "faults").glob("*.toml")):
        scenario = ca.load_scenario(path)
        remedy = ", ".join(
            f"{k} = {v}"
            for k, v in scenario.controller.robust.model_dump().items()
            if v not in ("none", 0.0) and k != "box_margin"
        )
        plain = scenario.with_updates(
            {"controller.robust": {"projection": "none", "sigma": 0.0, "dead_zone": 0.0}}
        )
        rows.append(_row(path.stem, "none (the paper's law)", ca.simulate(plain)))
        rows.append(_row(path.stem, remedy, ca.simulate(scenario)))
        print(rows[-2])
        print(rows[-1])
    text = (
        "# Faults and remedies\n\nProduced by `.venv/bin/python docs/experiments/faults_table.py` "
        "(two planar 4R arms, 5 cm circle, 6 s at 500 Hz; one scenario per fault in "
        "`scenarios/faults/`).\n\n" + "\n".join(rows) + "\n"
    )
    (ROOT / "docs" / "faults.md").write_text(text)
    print("wrote docs/faults.md")


if __name__ == "__main__":
    main()
