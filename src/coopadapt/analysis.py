"""The paper's claims, judged on a recorded run: the single place a verdict is computed.

``coopadapt verify`` and the tests both call these functions, so the verdict a user sees is
the one the tests check. Each returns a :class:`Claim` with the figure it was judged on.

=================== ============================================================ ==========
claim               what is measured                                             passes if
=================== ============================================================ ==========
Theorem 1           max |V(t) + int(rho^T K rho) - V(0)| / max V                 < 5 %
Corollary 1         decay rate of ||s|| fitted over the run's second half        >= 0.9 lambda
Theorem 2           final ||e_f|| / max(1 N, ||F_Id||)                            < 5 %
Proposition 5       final ||P_J grad H||, largest over the robots                < 1e-3
=================== ============================================================ ==========

Corollary 1 is judged only with the exponential weighting (otherwise it does not apply).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "Claim",
    "decay_rate",
    "theorem1_balance",
    "corollary1_rate",
    "theorem2_internal_force",
    "proposition5_posture",
    "THEOREM1_TOLERANCE",
    "THEOREM2_TOLERANCE",
    "PROPOSITION5_TOLERANCE",
]

THEOREM1_TOLERANCE = 0.05
COROLLARY1_FRACTION = 0.9
THEOREM2_TOLERANCE = 0.05
PROPOSITION5_TOLERANCE = 1e-3


class Claim(NamedTuple):
    """A claim of the paper judged on one run."""

    name: str
    passed: bool | None  # None: does not apply to this run
    figure: float
    detail: str

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {"passed": self.passed, "figure": float(self.figure), "detail": self.detail}


def decay_rate(t: np.ndarray, values: np.ndarray, start: float, stop: float) -> float:
    """Least-squares slope of ``-log(values)`` on [start, stop]: the exponential decay rate."""
    sel = (t >= start) & (t <= stop) & (values > 0.0)
    if sel.sum() < 3:
        return float("nan")
    slope = np.polyfit(t[sel], np.log(values[sel]), 1)[0]
    return float(-slope)


def theorem1_balance(
    t: np.ndarray, v: np.ndarray, v_balance: np.ndarray, until: float | None = None
) -> Claim:
    """Theorem 1 (Eq. 58): V plus the dissipated integral stays equal to V(0).

    The mismatch is relative to the largest V of the run. ``until`` (s) ends the check, for
    a run whose true parameters change (a payload change): V jumps there by construction.
    """
    if until is not None:
        keep = t < until
        t, v, v_balance = t[keep], v[keep], v_balance[keep]
    v0 = float(v[0])
    scale = float(np.max(np.abs(v)))
    if scale < 1e-12:
        return Claim(
            "theorem1", None, 0.0, "V stayed at zero: exact estimates at rest, nothing to check"
        )
    mismatch = float(np.max(np.abs(v_balance - v0)) / scale)
    return Claim(
        "theorem1",
        bool(mismatch < THEOREM1_TOLERANCE),
        mismatch,
        f"max |V + int rho^T K rho - V(0)| / max V = {mismatch:.3g} (tolerance "
        f"{THEOREM1_TOLERANCE:g}); V fell from {v0:.4g} to {float(v[-1]):.4g}",
    )


def corollary1_rate(
    t: np.ndarray, s_r: np.ndarray, s_o: np.ndarray, rate: float, weighting: str
) -> Claim:
    """Corollary 1: s_r and s_o decay at least as exp(-lambda t) (exponential weighting)."""
    norms = np.sqrt(np.sum(s_r**2, axis=1) + np.sum(s_o**2, axis=1))
    fitted = decay_rate(t, norms, 0.5 * t[-1], t[-1])
    if weighting != "exponential" or rate <= 0.0:
        return Claim(
            "corollary1",
            None,
            fitted,
            f"not applicable with {weighting} weighting; "
            f"fitted decay rate of ||s|| {fitted:.3g} 1/s",
        )
    ok = bool(np.isfinite(fitted) and fitted >= COROLLARY1_FRACTION * rate)
    return Claim(
        "corollary1",
        ok,
        fitted,
        f"decay rate of ||s|| over the second half {fitted:.3g} 1/s, lambda = {rate:g} 1/s",
    )


def theorem2_internal_force(f_internal: np.ndarray, f_internal_desired: np.ndarray) -> Claim:
    """Theorem 2: the internal-force error e_f = F_Id - F_I goes to zero."""
    final = float(np.linalg.norm(f_internal_desired[-1] - f_internal[-1]))
    scale = max(1.0, float(np.linalg.norm(f_internal_desired[-1])))
    ratio = final / scale
    return Claim(
        "theorem2",
        bool(ratio < THEOREM2_TOLERANCE),
        final,
        f"final ||e_f|| = {final:.3g} N ({ratio:.3g} of max(1 N, ||F_Id||), tolerance "
        f"{THEOREM2_TOLERANCE:g})",
    )


def proposition5_posture(
    null_grad: np.ndarray, t: np.ndarray | None = None, x_des: np.ndarray | None = None
) -> Claim:
    """Proposition 5: the posture settles where P_J grad H = 0 on the self-motion manifold.

    It is a claim for a fixed x_d: with ``t`` and ``x_des`` given, it is judged only if the
    desired pose was held still over at least the last quarter of the run.
    """
    final = float(np.max(null_grad[-1]))
    if t is not None and x_des is not None:
        moving = np.nonzero(np.abs(x_des - x_des[-1]).max(axis=1) > 1e-9)[0]
        held_since = t[moving[-1] + 1] if moving.size else t[0]
        if t[-1] - held_since < 0.25 * (t[-1] - t[0]):
            return Claim(
                "proposition5",
                None,
                final,
                "not applicable: x_d was not held still "
                f"over the last quarter of the run; final max ||P_J grad H|| {final:.3g}",
            )
    return Claim(
        "proposition5",
        bool(final < PROPOSITION5_TOLERANCE),
        final,
        f"final max ||P_J grad H|| = {final:.3g} (tolerance {PROPOSITION5_TOLERANCE:g})",
    )
