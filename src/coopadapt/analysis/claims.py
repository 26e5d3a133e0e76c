"""The numeric checks of the paper's claims, each on arrays, each giving a :class:`Claim`.

These functions say only whether the recorded numbers satisfy a claim (``holds`` or
``fails``, with the figure and its tolerance); whether the claim applies to the run at all
is decided in :mod:`coopadapt.analysis.verdicts`. Each tolerance is derived from a measured
margin, written beside it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "Claim",
    "STATUSES",
    "decay_rate",
    "held_since",
    "theorem1_balance",
    "corollary1_rate",
    "theorem2_internal_force",
    "proposition5_posture",
    "THEOREM1_TOLERANCE",
    "THEOREM1_ENERGY_FLOOR",
    "THEOREM1_BUDGET_FRACTION",
    "theorem1_tolerance",
    "THEOREM2_TOLERANCE",
    "THEOREM2_FORCE_FLOOR",
    "PROPOSITION5_TOLERANCE",
]

STATUSES = ("holds", "fails", "known_not_to_hold", "not_applicable")

# Theorem 1: the balance mismatch is first order in the control period (tests/test_controller
# measures the ratio at T and T/2: 2.05). Its tolerance (J) is the largest of three:
# - THEOREM1_TOLERANCE of max V: over the shipped scenarios where the theorem applies the
#   largest mismatch is 6.5e-3 of max V (figure1_ppp.toml, stiff gains at 500 Hz): factor 3;
# - THEOREM1_BUDGET_FRACTION of the run's own first-order sampling budget (see
#   coopadapt.analysis.independent.sampling_budget): measured 1.7e-3 to 5.1e-3 of it on 10
#   runs (the five spatial and planar shipped scenarios with exact and wrong parameters),
#   which covers exact parameters where V itself is the sampling error (V rises from 0 to
#   4.7e-7 J on the planar arms and the mismatch is 8 max V; 2.9 % of max V on
#   figure1_ppp.toml and 6.3 % on baxter_box.toml); factor 4. A sign-flipped adaptation law
#   measures 0.038 to 112 of it with exact parameters (and 1.1 to 2 of max V). Granted to
#   exact-parameter runs only (coopadapt.analysis.verdicts: a broken law inflates it);
# - THEOREM1_ENERGY_FLOOR, for a run where nothing moves.
THEOREM1_TOLERANCE = 2e-2
THEOREM1_BUDGET_FRACTION = 2e-2
THEOREM1_ENERGY_FLOOR = 1e-9  # J
# Theorem 2: final ||e_f|| relative to max(1 N, ||F_Id||). With exact parameters the shipped
# scenarios end at 1.3e-4 to 7.6e-3 of it (figure1_ppp.toml, no squeeze: 7.6e-3 N): factor
# 6.6; with wrong parameters 0.1 to 0.6 (known not to hold); a flipped squeeze gives 2.
THEOREM2_TOLERANCE = 5e-2
THEOREM2_FORCE_FLOOR = 1.0  # N
# Proposition 5: the final ||P_J grad H|| relative to its peak over the run. The shipped
# held-pose scenarios end at 2.5e-3 (figure1_ppp.toml) and 2.0e-3 (baxter_box.toml); 1e-2
# leaves a factor 4. A posture that does not settle stays at O(1).
PROPOSITION5_TOLERANCE = 1e-2


class Claim(NamedTuple):
    """A claim of the paper judged on one run (the contract of ``summary.json``).

    ``status`` is one of :data:`STATUSES`; ``reason`` says why a claim does not apply or is
    known not to hold here, ``doc`` where the docs explain it.
    """

    name: str
    status: str
    figure: float
    tolerance: float | None
    detail: str
    reason: str | None = None
    doc: str | None = None

    @property
    def passed(self) -> bool | None:
        """True for holds, False for fails, None otherwise (for older readers)."""
        return {"holds": True, "fails": False}.get(self.status)

    def relabel(self, status: str, reason: str, doc: str | None = None) -> Claim:
        """The same figure under another status, with the reason (and the doc section)."""
        return self._replace(status=status, reason=reason, doc=doc)

    def as_dict(self) -> dict:
        """JSON-ready form: status, passed, figure, tolerance, detail, reason, doc."""
        return {
            "status": self.status,
            "passed": self.passed,
            "figure": float(self.figure),
            "tolerance": None if self.tolerance is None else float(self.tolerance),
            "detail": self.detail,
            "reason": self.reason,
            "doc": self.doc,
        }


def _verdict(ok: bool) -> str:
    return "holds" if ok else "fails"


def decay_rate(t: np.ndarray, values: np.ndarray, start: float, stop: float) -> float:
    """Least-squares slope of ``-log(values)`` on [start, stop]: the exponential decay rate."""
    sel = (t >= start) & (t <= stop) & (values > 0.0)
    if sel.sum() < 3:
        return float("nan")
    slope = np.polyfit(t[sel], np.log(values[sel]), 1)[0]
    return float(-slope)


def held_since(t: np.ndarray, x_des: np.ndarray) -> float:
    """The time from which the desired pose stays still (to 1e-9 m and quaternion units)."""
    moving = np.nonzero(np.abs(x_des - x_des[-1]).max(axis=1) > 1e-9)[0]
    return float(t[moving[-1] + 1]) if moving.size else float(t[0])


def theorem1_tolerance(v: np.ndarray, budget: float) -> float:
    """The Theorem-1 tolerance (J) for a run with these V and this sampling budget (J)."""
    return max(
        THEOREM1_TOLERANCE * float(np.max(np.abs(v))),
        THEOREM1_BUDGET_FRACTION * budget,
        THEOREM1_ENERGY_FLOOR,
    )


def theorem1_balance(
    t: np.ndarray,
    v: np.ndarray,
    v_balance: np.ndarray,
    until: float | None = None,
    budget: float = 0.0,
    dissipation: str = "rho^T K rho",
) -> Claim:
    """Theorem 1 (Eq. 58): ``V + int rho^T K rho`` stays equal to V(0).

    The figure is ``max |V + int - V(0)|`` (J), the tolerance :func:`theorem1_tolerance`
    with the run's first-order sampling ``budget`` (J). ``until`` (s) ends the check (a
    payload change: V jumps there). ``dissipation`` names the integrand in the detail (the
    composite law's extended balance adds ``1/2 eps^T R eps``).
    """
    if until is not None:
        keep = t < until
        t, v, v_balance = t[keep], v[keep], v_balance[keep]
    if t.size < 2:
        return Claim("theorem1", "not_applicable", float("nan"), None,
                     "fewer than two samples", "fewer than two samples to judge")  # fmt: skip
    v0, v_end = float(v[0]), float(v[-1])
    mismatch = float(np.max(np.abs(v_balance - v0)))
    tolerance = theorem1_tolerance(v, budget)
    trend = "rose" if v_end > v0 else "fell" if v_end < v0 else "stayed"
    scale = (
        f"the largest of {THEOREM1_TOLERANCE:g} max V and {THEOREM1_BUDGET_FRACTION:g} of the "
        f"sampling budget {budget:.3g} J"
        if budget > 0.0
        else f"{THEOREM1_TOLERANCE:g} max V"
    )
    return Claim(
        "theorem1",
        _verdict(bool(mismatch <= tolerance)),
        mismatch,
        tolerance,
        f"max |V + int {dissipation} - V(0)| = {mismatch:.3g} J against {tolerance:.3g} J "
        f"({scale}); V {trend} from {v0:.4g} J to {v_end:.4g} J by t = {float(t[-1]):.4g} s",
    )


def corollary1_rate(
    t: np.ndarray,
    v_kinetic: np.ndarray,
    v: np.ndarray,
    s_r: np.ndarray,
    s_o: np.ndarray,
    rate: float,
    budget: float = 0.0,
) -> Claim:
    """Corollary 1: with ``w = exp(lambda t)``, ``s_r`` and ``s_o`` decay as ``exp(-lambda t)``.

    What the proof gives is ``1/2 rho^T D rho <= V(0)`` with ``rho = w s``, i.e.
    ``||s(t)||_D <= sqrt(2 V(0)) exp(-lambda t)``. The figure is the largest kinetic part of V
    (``v_kinetic``: V less its parameter terms, with the true D and M, J); it holds up to
    ``V(0)`` plus the Theorem-1 tolerance (the sampling mismatch). The fitted decay rate of
    ``||s||`` over the second half is reported beside it.
    """
    figure = float(np.max(v_kinetic))
    limit = float(v[0]) + theorem1_tolerance(v, budget)
    norms = np.sqrt(np.sum(s_r**2, axis=1) + np.sum(s_o**2, axis=1))
    fitted = decay_rate(t, norms, 0.5 * t[-1], t[-1])
    return Claim(
        "corollary1",
        _verdict(bool(np.isfinite(figure) and figure <= limit)),
        figure,
        limit,
        f"max 1/2 (w s)^T D (w s) = {figure:.3g} J against V(0) + the Theorem-1 tolerance = "
        f"{limit:.3g} J: ||s|| <= sqrt(2 V(0)) exp(-lambda t) with lambda = {rate:g} 1/s; "
        f"fitted decay rate of ||s|| over the second half {fitted:.3g} 1/s",
    )


def theorem2_internal_force(f_internal: np.ndarray, f_internal_desired: np.ndarray) -> Claim:
    """Theorem 2: the internal-force error ``e_f = F_Id - F_I`` goes to zero.

    The figure is the final ``||e_f||`` (N) relative to ``max(1 N, ||F_Id||)``.
    """
    final = float(np.linalg.norm(f_internal_desired[-1] - f_internal[-1]))
    scale = max(THEOREM2_FORCE_FLOOR, float(np.linalg.norm(f_internal_desired[-1])))
    ratio = final / scale
    return Claim(
        "theorem2",
        _verdict(ratio < THEOREM2_TOLERANCE),
        ratio,
        THEOREM2_TOLERANCE,
        f"final ||e_f|| = {final:.3g} N, {ratio:.3g} of max(1 N, ||F_Id|| = "
        f"{float(np.linalg.norm(f_internal_desired[-1])):.3g} N) (tolerance "
        f"{THEOREM2_TOLERANCE:g})",
    )


def proposition5_posture(null_grad: np.ndarray) -> Claim:
    """Proposition 5: the posture settles where ``P_J grad H = 0`` on the self-motion manifold.

    ``null_grad`` (N, k'): ``||P_J grad H_i||`` of the robots the claim is about. The figure
    is the largest final value relative to its peak over the run.
    """
    null_grad = np.asarray(null_grad, dtype=float)
    final, peak = null_grad[-1], null_grad.max(axis=0)
    ratios = np.where(peak > 0.0, final / np.where(peak > 0.0, peak, 1.0), 0.0)
    figure = float(ratios.max())
    worst = int(np.argmax(ratios))
    return Claim(
        "proposition5",
        _verdict(figure < PROPOSITION5_TOLERANCE),
        figure,
        PROPOSITION5_TOLERANCE,
        f"final ||P_J grad H|| = {float(final[worst]):.3g}, {figure:.3g} of its peak "
        f"{float(peak[worst]):.3g} (tolerance {PROPOSITION5_TOLERANCE:g})",
    )
