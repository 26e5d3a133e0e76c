"""summary.json: the headline figures of a run and the verdicts of the paper's claims."""

from __future__ import annotations

import numpy as np

from coopadapt import analysis

__all__ = ["judge", "summarize"]


def judge(data: dict) -> dict[str, analysis.Claim]:
    """The paper's claims on a run's data (from memory or from ``read_trajectory``)."""
    t = np.asarray(data["t"])
    claims = {}
    attrs = data.get("attrs", {})
    if "V" in data and len(t) > 1:
        change = float(attrs.get("load_change_time", -1.0))
        claims["theorem1"] = analysis.theorem1_balance(
            t,
            np.asarray(data["V"]),
            np.asarray(data["V_balance"]),
            until=change if change >= 0.0 else None,
        )
    claims["corollary1"] = analysis.corollary1_rate(
        t,
        np.asarray(data["s_r"]),
        np.asarray(data["s_o"]),
        float(attrs.get("weighting_rate", 0)),
        str(attrs.get("weighting", "constant")),
    )
    claims["theorem2"] = analysis.theorem2_internal_force(
        np.asarray(data["F_I"]), np.asarray(data["F_I_des"])
    )
    claims["proposition5"] = analysis.proposition5_posture(
        np.asarray(data["null_grad"]), t, np.asarray(data["x_des"])
    )
    return claims


def summarize(data: dict, wall_time: float | None = None) -> dict:
    """summary.json: errors, rates and the claims, as plain data (``data``: name -> array)."""
    t = np.asarray(data["t"])
    attrs = data.get("attrs", {})
    if t.size == 0:  # stopped before its first sample: nothing to measure or judge
        return {
            "samples": 0,
            "duration_s": 0.0,
            "complete": False,
            "failure": attrs.get("failure", "") or None,
            "claims": {},
        }
    e = np.asarray(data["e"])
    norm = np.linalg.norm(e, axis=1)
    task_dim = int(attrs.get("task_dim", e.shape[1]))
    pos = np.linalg.norm(e[:, : 3 if task_dim == 6 else 2], axis=1)  # the translation rows
    f_err = np.linalg.norm(np.asarray(data["F_I_des"]) - np.asarray(data["F_I"]), axis=1)
    half = t >= 0.5 * t[-1]
    claims = judge(data)
    summary = {
        "samples": int(t.size),
        "duration_s": float(t[-1]),
        "complete": bool(attrs.get("complete", True)),
        "failure": attrs.get("failure", "") or None,
        "final_error": float(norm[-1]),
        "peak_error": float(norm.max()),
        "final_position_error_m": float(pos[-1]),
        "mean_error_second_half": float(norm[half].mean()),
        "error_decay_rate_per_s": analysis.decay_rate(t, norm, 0.0, t[-1]),
        "final_internal_force_error_N": float(f_err[-1]),
        "peak_torque": float(np.abs(np.asarray(data["tau"])).max()),
        "final_load_mass_estimate_kg": float(np.asarray(data["P_o_hat"])[-1, 0]),
        "load_mass_kg": float(np.asarray(data["P_o_true"])[-1, 0]),
        "max_grasp_residual": float(np.max(data["grasp_residual"])),
        "claims": {name: c.as_dict() for name, c in claims.items()},
    }
    if wall_time is not None:
        summary["wall_time_s"] = float(wall_time)
        summary["real_time_factor"] = float(t[-1] / wall_time) if wall_time > 0 else None
    return summary
