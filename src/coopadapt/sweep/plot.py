"""The sweep's summary.png: a metric against the first numeric axis.

Axes and legends name quantities in words with their units (:data:`LABELS`, else the key
made readable), and a table-valued axis (``controller.weighting = {kind = ...}``) is shown
as ``capped (rate 1, w_max 10)``, not as JSON.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from coopadapt.results.folder import write_atomic

__all__ = ["write_summary_plot", "LABELS", "readable_key", "readable_value"]

LABELS = {  # scenario keys and summary metrics, in words with units
    "load.mass": "true load mass (kg)",
    "load.estimate.mass": "initial load-mass estimate (kg)",
    "controller.weighting": "weighting",
    "controller.weighting.kind": "weighting",
    "controller.weighting.rate": r"weighting rate $\lambda$ (1/s)",
    "controller.gamma": r"$\Lambda$ gain $\gamma$ (1/s)",
    "controller.k_r": r"$K_r$ (N m s/rad)",
    "controller.k_o": r"$K_o$ (N s/m)",
    "controller.k_f": "$k_f$",
    "controller.squeeze": "squeeze (N)",
    "simulation.control_rate": "control rate (Hz)",
    "simulation.duration": "duration (s)",
    "mean_error_second_half": "mean tracking error, second half (m, rad)",
    "final_error": "final tracking error (m, rad)",
    "peak_error": "peak tracking error (m, rad)",
    "final_position_error_m": "final position error (m)",
    "final_internal_force_error_N": "final internal-force error (N)",
    "final_load_mass_estimate_kg": "final load-mass estimate (kg)",
    "peak_torque": "peak torque (N m)",
    "max_grasp_residual": "largest grasp residual (m, rad)",
}
_UNITS = {"_N": " (N)", "_kg": " (kg)", "_m": " (m)", "_s": " (s)"}


def readable_key(key: str) -> str:
    """A scenario key or metric in words, with its unit where known."""
    key = key.removeprefix("param:")
    if key in LABELS:
        return LABELS[key]
    unit = next((u for suffix, u in _UNITS.items() if key.endswith(suffix)), "")
    stem = key.rsplit(".", 1)[-1]
    for suffix in _UNITS:
        stem = stem.removesuffix(suffix)
    return stem.replace("_", " ") + unit


def readable_value(value) -> str:
    """An axis value as text: a table's ``kind`` first, then its other entries."""
    if isinstance(value, str) and value.startswith("{"):
        try:
            value = json.loads(value)
        except json.JSONDecodeError:
            return value
    if isinstance(value, dict):
        rest = ", ".join(
            f"{k} {v:g}" if isinstance(v, float | int) else f"{k} {v}"
            for k, v in value.items()
            if k != "kind"
        )
        kind = str(value.get("kind", ""))
        return f"{kind} ({rest})" if kind and rest else kind or rest
    return f"{value:g}" if isinstance(value, float) else str(value)


def write_summary_plot(out_dir: Path, spec: dict, rows: list[dict]) -> Path | None:
    """A metric against the first numeric axis, one line per value of the second axis.

    Cases that failed are marked with a cross; with no finished case (every one failed),
    or no numeric axis, there is nothing to draw and no summary.png (None).
    """
    import pandas as pd
    from matplotlib.figure import Figure  # not pyplot: no global backend, no open figure

    frame = pd.DataFrame(rows)
    metric = spec["metrics"][0]
    if frame.empty or metric not in frame or not frame[metric].notna().any():
        (Path(out_dir) / "summary.png").unlink(missing_ok=True)  # none from an earlier run
        return None
    frame[metric] = pd.to_numeric(frame[metric], errors="coerce")
    axes = [f"param:{a['key']}" for a in spec["axes"]]
    numeric = [a for a in axes if a in frame and pd.api.types.is_numeric_dtype(frame[a])]
    if not numeric:
        (Path(out_dir) / "summary.png").unlink(missing_ok=True)
        return None
    x = numeric[0]
    group = next((a for a in axes if a != x and a in frame), None)
    fig = Figure(figsize=(7, 4.5))
    ax = fig.subplots()
    groups = [(None, frame)] if group is None else list(frame.groupby(group))
    for label, part in groups:
        part = part.sort_values(x)
        ok = part["status"] == "ok"
        line = ax.plot(
            part[x][ok],
            part[metric][ok],
            "o-",
            label=readable_value(label) if group else readable_key(metric),
        )[0]
        bad = part[~ok]
        if not bad.empty:
            ax.plot(
                bad[x],
                np.full(len(bad), np.nanmax(frame[metric])),
                "x",
                color=line.get_color(),
                ms=10,
                label=f"failed ({readable_value(label)})",
            )
    ax.set_xlabel(readable_key(x))
    ax.set_ylabel(readable_key(metric))
    if (frame[metric].dropna() > 0).all():
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, title=readable_key(group) if group else None)
    ax.set_title(spec.get("name", "sweep"))
    fig.tight_layout()
    return write_atomic(Path(out_dir) / "summary.png", lambda tmp: fig.savefig(tmp, dpi=100))
