"""Words on the report: the faults of a scenario, the torque limits, the claims' verdicts."""

from __future__ import annotations

import textwrap

import numpy as np

__all__ = ["fault_names", "torque_limits", "claim_lines", "claim_status"]

CLAIM_LINE_CHARACTERS = 150  # what fits in a line of the page, after the name and status

_STATUS = {
    "holds": "HOLDS",
    "fails": "FAILS",
    "known_not_to_hold": "known not to hold",
    "not_applicable": "n/a",
}


def fault_names(scenario) -> list[str]:
    """The faults and disturbances a scenario switches on, in words (empty: none)."""
    out = []
    f = scenario.faults
    if f.torque_limits is not False:
        which = "URDF limits" if f.torque_limits is True else "given limits"
        scale = "" if f.torque_limit_scale == 1.0 else f" x {f.torque_limit_scale:g}"
        out.append(f"torque limits ({which}{scale})")
    if f.measurement_delay:
        out.append(f"measurement delay of {f.measurement_delay} control period(s)")
    if f.viscous_friction or f.coulomb_friction:
        out.append(
            f"joint friction ({f.viscous_friction:g} N m s/rad viscous, "
            f"{f.coulomb_friction:g} N m Coulomb)"
        )
    if any(f.external_wrench):
        at = f" at {f.external_wrench_frequency:g} Hz" if f.external_wrench_frequency else ""
        out.append(f"external wrench on the load{at}")
    s = scenario.sensors
    noisy = [
        s.joint_position_std,
        s.joint_velocity_std,
        s.wrench_std,
        s.load_pose_std,
        s.load_twist_std,
    ]
    if any(noisy):
        out.append("sensor noise")
    if s.joint_velocity_bias or s.wrench_bias:
        out.append("sensor bias")
    if scenario.load.change is not None:
        c = scenario.load.change
        out.append(f"payload becomes {c.mass:g} kg at t = {c.time:g} s")
    return out


def torque_limits(scenario, robots) -> np.ndarray | None:
    """The plant's torque limits (N m or N, one a joint, (n,)), or None when off."""
    f = scenario.faults
    if f.torque_limits is True:
        return np.concatenate([r.effort_limits for r in robots]) * f.torque_limit_scale
    if isinstance(f.torque_limits, list):
        return np.asarray(f.torque_limits, dtype=float) * f.torque_limit_scale
    return None


def claim_status(claim: dict) -> str:
    """A claim's status (contract 1), also from the older form that has only ``passed``."""
    if "status" in claim:
        return claim["status"]
    return {True: "holds", False: "fails", None: "not_applicable"}[claim.get("passed")]


def claim_lines(summary: dict) -> list[tuple[str, str]]:
    """One (status word, line of text) per claim in ``summary["claims"]``."""
    out = []
    for name, claim in summary.get("claims", {}).items():
        status = claim_status(claim)
        text = claim.get("detail", "")
        reason = claim.get("reason")
        if reason and reason not in text and status in ("known_not_to_hold", "not_applicable"):
            text = f"{text}; why: {reason}" if text else reason
        text = textwrap.shorten(text, CLAIM_LINE_CHARACTERS, placeholder=" ...")  # one line
        out.append((status, f"{name:13s} {_STATUS.get(status, status):17s} {text}"))
    return out
