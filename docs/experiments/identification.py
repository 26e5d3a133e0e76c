"""The composite law's identification figures, and the internal-force integral's squeeze.

Runs the default two-Panda scenario and the three-arm plate with the paper's law, the
composite law (on their own paths, on paths that turn the load about all three axes, and
at a held pose) and the internal-force integral; prints the tables of
docs/identification.md and draws docs/figures/identification.png.

For each run: the final load mass error, each load parameter's error at the end over its
error at the start, the excitation (the eigenvalues of the information the run added,
``Gamma0^-1/2 (Gamma(T) - Gamma0) Gamma0^-1/2``: a direction with eigenvalue lambda has
its error cut about (1 + lambda) times by the prediction term), the robot parameters'
error (total, and in the directions the run excited to lambda >= 9), the final internal
force error over the squeeze and the Theorem-1 / Theorem-2 verdicts.

Run from the repository root (about 2 minutes):

    .venv/bin/python docs/experiments/identification.py
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import coopadapt as ca  # noqa: E402
from coopadapt.analysis import judge_claims  # noqa: E402
from coopadapt.control import ControllerState  # noqa: E402
from coopadapt.results import TrajectoryWriter  # noqa: E402
from coopadapt.results.trajectory_data import TrajectoryData  # noqa: E402
from coopadapt.scenario import build  # noqa: E402
from coopadapt.sim import SimulationLog  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
NAMES = ("m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")


def _held(path: Path):
    """The scenario with its path replaced by a held start pose (no excitation)."""
    scenario = ca.load_scenario(path)
    trajectory = scenario.trajectory.model_copy(update={"kind": "hold", "waypoints": []})
    return scenario.model_copy(update={"trajectory": trajectory})


CASES = (
    ("default, paper's law", "default.toml", None),
    ("default, paper's law + integral", "default_integral.toml", None),
    ("default, composite", "default_composite.toml", None),
    ("default, composite, held pose", "default_composite.toml", _held),
    ("default, composite, turning path", "default_composite_excited.toml", None),
    ("plate, paper's law", "three_arms_plate.toml", None),
    ("plate, composite", "three_arms_plate_composite.toml", None),
    ("plate, composite, turning path", "three_arms_plate_composite_excited.toml", None),
)


def _normalised(information: np.ndarray, initial: np.ndarray) -> np.ndarray:
    scale = 1.0 / np.sqrt(np.diag(initial))
    return scale[:, None] * (information - initial) * scale[None, :]


def run_case(label: str, file: str, modify, tmp: Path) -> dict:
    """One run through the library, its trajectory.h5 judged, and its figures."""
    path = ROOT / "scenarios" / file
    scenario = modify(path) if modify else ca.load_scenario(path)
    built = build(scenario)
    out = tmp / f"{len(list(tmp.iterdir()))}.h5"
    writer = TrajectoryWriter(out, built)
    log = built.run(on_sample=writer.append, log=SimulationLog(keep_rows=False))
    writer.close(log.failure, complete=log.failure is None)
    data = TrajectoryData(out)
    claims = judge_claims(data)
    p_o, truth_o = np.asarray(data["P_o_hat"]), np.asarray(data["P_o_true"])[0]
    p_r, truth_r = np.asarray(data["P_r_hat"]), np.asarray(data["P_r_true"])
    error0, error1 = np.abs(p_o[0] - truth_o), np.abs(p_o[-1] - truth_o)
    f_i = np.asarray(data["F_I_des"]) - np.asarray(data["F_I"])
    squeeze = float(np.linalg.norm(np.asarray(data["F_I_des"])[-1]))
    row = {
        "label": label,
        "command": f"coopadapt run scenarios/{file}" + (" (path held)" if modify else ""),
        "t": np.asarray(data["t"]),
        "load_errors": np.abs(p_o - truth_o) / np.where(error0 > 0, error0, 1.0),
        "mass_error_pct": 100.0 * (p_o[-1, 0] - truth_o[0]) / truth_o[0],
        "reduction": error1 / np.where(error0 > 0, error0, np.nan),
        "e_f": np.linalg.norm(f_i, axis=1) / squeeze,
        "robot_total": np.linalg.norm(p_r[-1] - truth_r) / np.linalg.norm(p_r[0] - truth_r),
        "theorem1": claims["theorem1"].status,
        "theorem2": claims["theorem2"].status,
        "failure": log.failure,
    }
    controller = built.controller
    if hasattr(controller, "information"):
        robots, load = controller.information(log.final_estimates)
        start_r, start_o = controller.information(ControllerState(p_r[0], p_o[0]))
        row["load_excitation"] = np.linalg.eigvalsh(_normalised(load, start_o))
        excited, total, kept = 0, 0.0, 0.0
        at = 0
        for info, info0 in zip(robots, start_r, strict=True):
            values, vectors = np.linalg.eigh(_normalised(info, info0))
            scale = np.sqrt(np.diag(info0))
            ps = slice(at, at + info.shape[0])
            at += info.shape[0]
            basis = vectors[:, values >= 9.0]
            excited += basis.shape[1]
            total += float(np.sum((basis.T @ (scale * (p_r[0, ps] - truth_r[ps]))) ** 2))
            kept += float(np.sum((basis.T @ (scale * (p_r[-1, ps] - truth_r[ps]))) ** 2))
        row["robot_excited"] = (excited, sum(i.shape[0] for i in robots), np.sqrt(kept / total))
    data.close()
    return row


def _tables(rows: list[dict]) -> str:
    lines = [
        "| run | load mass error (%) | worst load parameter, error end / start | "
        "excitation lambda_min (load) | robot error end / start: total; excited directions "
        "(n of p) | e_f / squeeze (end) | Theorem 1 | Theorem 2 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        worst = int(np.nanargmax(r["reduction"]))
        exc = r.get("load_excitation")
        robot = r.get("robot_excited")
        robot_text = f"{r['robot_total']:.3f}" + (
            f"; {robot[2]:.3f} ({robot[0]} of {robot[1]})" if robot else ""
        )
        lines.append(
            f"| {r['label']} | {r['mass_error_pct']:+.2f} | {r['reduction'][worst]:.3g} "
            f"({NAMES[worst]}) | {'-' if exc is None else f'{exc[0]:.3g}'} | {robot_text} "
            f"| {r['e_f'][-1]:.2e} | {r['theorem1']} | {r['theorem2']} |"
        )
    lines += ["", "| run | " + " | ".join(NAMES) + " |", "|---" * 11 + "|"]
    for r in rows:
        if r.get("load_excitation") is None:
            continue
        lines.append(f"| {r['label']} | " + " | ".join(f"{x:.2g}" for x in r["reduction"]) + " |")
    return "\n".join(lines)


def _figure(rows: list[dict], path: Path) -> None:
    by_label = {r["label"]: r for r in rows}
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), constrained_layout=True)
    panels = (
        ("default, composite", "the default path (lift and yaw)"),
        ("default, composite, turning path", "a path turning about x, y and z"),
        ("default, composite, held pose", "a held pose"),
    )
    for ax, (label, title) in zip(axes.flat, panels, strict=False):
        r = by_label[label]
        for j, name in enumerate(NAMES):
            if np.isnan(r["reduction"][j]):  # no error at t = 0 (estimate and truth zero)
                ax.plot([], [], label=f"{name} (exact at t = 0)", lw=1)
                continue
            ax.semilogy(r["t"], np.maximum(r["load_errors"][:, j], 1e-6), label=name, lw=1)
        ax.axhline(0.1, color="k", ls=":", lw=0.8)
        ax.set(title=f"two Pandas, composite law: {title}", xlabel="t (s)",
               ylabel="|load parameter error| / at t = 0", ylim=(1e-5, 3))  # fmt: skip
    axes[0, 0].legend(ncol=2, fontsize=7, loc="lower left")
    ax = axes[1, 1]
    for label in ("default, paper's law", "default, paper's law + integral",
                  "default, composite"):  # fmt: skip
        r = by_label[label]
        ax.semilogy(r["t"], np.maximum(r["e_f"], 1e-7), label=label.replace("default, ", ""))
    ax.axhline(0.01, color="k", ls=":", lw=0.8)
    ax.set(title="two Pandas, default path: internal-force error", xlabel="t (s)",
           ylabel="||F_Id - F_I|| / ||F_Id||")  # fmt: skip
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=80)


def limits() -> str:
    """The composite law where its assumptions bend: a payload change, sensor noise."""
    lines = []
    scenario = ca.load_scenario(ROOT / "scenarios" / "payload_change.toml")
    controller = scenario.controller.model_copy(
        update={"variant": "composite", "adaptation_robot": 0.02}
    )
    result = ca.simulate(scenario.model_copy(update={"controller": controller}), report=False)
    t, mass = result["t"], result["P_o_hat"][:, 0]
    at = [float(mass[np.searchsorted(t, x)]) for x in (3.9, 5.0, 8.0)]
    lines.append(
        "payload_change.toml, composite (adaptation_robot 0.02): load mass estimate "
        f"{at[0]:.4f} kg at 3.9 s (truth 1), {at[1]:.3f} kg at 5 s and {at[2]:.3f} kg at 8 s "
        "(truth 2 after 4 s)"
    )
    scenario = ca.load_scenario(ROOT / "scenarios" / "faults" / "noise.toml")
    controller = scenario.controller.model_copy(
        update={"variant": "composite", "robust": type(scenario.controller.robust)()}
    )
    result = ca.simulate(scenario.model_copy(update={"controller": controller}), report=False)
    error = np.abs(result["e"])
    lines.append(
        "faults/noise.toml, composite (no remedy): load mass estimate "
        f"{result['P_o_hat'][-1, 0]:.4f} kg (truth {result['P_o_true'][0, 0]:g}), mean "
        f"tracking error over the second half {error[error.shape[0] // 2 :].mean():.2e} m"
    )
    return "\n".join(lines)


def main() -> None:
    """Run every case, print the tables, draw the figure."""
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    with tempfile.TemporaryDirectory() as tmp:
        rows = []
        for label, file, modify in CASES:
            rows.append(run_case(label, file, modify, Path(tmp)))
            print(f"{label}: {rows[-1]['command']}", flush=True)
    print(_tables(rows))
    print(limits())
    _figure(rows, ROOT / "docs" / "figures" / "identification.png")


if __name__ == "__main__":
    main()
