"""summary.json: the headline figures of a run and the verdicts of the paper's claims."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from coopadapt import analysis
from coopadapt.analysis.verdicts import final_internal_force_error

__all__ = ["judge", "summarize", "quiet_numerics", "SUMMARY_METRICS"]

#: the numeric keys of summary.json (what a sweep can tabulate); ``torque_limit_max`` is
#: None when the run has no torque limits, ``wall_time_s`` and ``real_time_factor`` are
#: written when the run was timed
SUMMARY_METRICS = (
    "samples",
    "duration_s",
    "final_error",
    "peak_error",
    "final_position_error_m",
    "mean_error_second_half",
    "error_decay_rate_per_s",
    "final_internal_force_error_N",
    "peak_torque",
    "peak_torque_commanded",
    "peak_torque_applied",
    "torque_limit_max",
    "torque_clipped_samples",
    "final_load_mass_estimate_kg",
    "load_mass_kg",
    "max_grasp_residual",
    "wall_time_s",
    "real_time_factor",
)


@contextmanager
def quiet_numerics() -> Iterator[None]:
    """NumPy's floating-point warnings off, for figures of a run that may have diverged.

    A diverged run's last samples hold overflowed or non-finite numbers; the summary, the
    claims and the pictures measure them as they are (the run's ``failure`` says why), so
    ``RuntimeWarning: overflow ...`` lines would only repeat it on stderr.
    """
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def judge(data: dict, literal: bool = False) -> dict[str, analysis.Claim]:
    """The paper's claims on a run's data (from memory or from ``read_trajectory``).

    See :func:`coopadapt.analysis.judge_claims`; ``literal``: the claims as the paper
    states them, whatever the run's conditions.
    """
    return analysis.judge_claims(data, literal=literal)


def _torques(data: dict) -> dict:
    """Peak commanded and applied torques, the limits and how often they clipped."""
    tau = np.abs(np.asarray(data["tau"]))
    applied = np.abs(np.asarray(data.get("tau_applied", data["tau"])))
    conditions = analysis.read_conditions(data) or {}
    limits = (conditions.get("faults") or {}).get("torque_limits")
    clipped = np.abs(np.asarray(data["tau"]) - np.asarray(data.get("tau_applied", data["tau"])))
    return {
        "peak_torque": float(tau.max()),  # commanded (kept for older readers)
        "peak_torque_commanded": float(tau.max()),
        "peak_torque_applied": float(applied.max()),
        "torque_limit_max": None if limits is None else float(np.max(limits)),
        "torque_clipped_samples": int(np.sum(clipped.max(axis=1) > 0.0)),
    }


def summarize(data: dict, wall_time: float | None = None, claims: dict | None = None) -> dict:
    """summary.json: errors, rates, torques and the claims (``data``: name -> array).

    ``claims``: the run's :func:`judge` already computed (else judged here).
    """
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
    half = t >= 0.5 * t[-1]
    claims = judge(data) if claims is None else claims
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
        "final_internal_force_error_N": final_internal_force_error(data),
        **_torques(data),
        "final_load_mass_estimate_kg": float(np.asarray(data["P_o_hat"])[-1, 0]),
        "load_mass_kg": float(np.asarray(data["P_o_true"])[-1, 0]),
        "max_grasp_residual": float(np.max(data["grasp_residual"])),
        "claims": {name: c.as_dict() for name, c in claims.items()},
    }
    if wall_time is not None:
        summary["wall_time_s"] = float(wall_time)
        summary["real_time_factor"] = float(t[-1] / wall_time) if wall_time > 0 else None
    return summary
