"""Which claim applies to a run, and its verdict: the rules of the table in the package doc.

:func:`judge_claims` reads a run's data (``trajectory.h5`` read back, or the writer's
in-memory copy) and gives each claim its status: ``holds`` / ``fails`` where the run meets
the claim's assumptions, ``known_not_to_hold`` where the docs explain why the paper's claim
does not hold here (with the section), ``not_applicable`` with the violated assumption.
With ``literal=True`` every claim that can be computed is judged as the paper states it,
whatever the run's conditions.
"""

from __future__ import annotations

import numpy as np

from coopadapt.analysis import independent
from coopadapt.analysis.claims import (
    Claim,
    corollary1_rate,
    held_since,
    proposition5_posture,
    theorem1_balance,
    theorem2_internal_force,
)
from coopadapt.analysis.conditions import parameters_exact, read_conditions, violated_assumptions

__all__ = ["judge_claims", "final_internal_force_error", "CLAIM_NAMES", "DOCS"]

CLAIM_NAMES = ("theorem1", "corollary1", "theorem2", "proposition5")

DOCS = {
    "assumptions": "docs/verdicts.md#when-a-claim-does-not-apply",
    "theorem2": "docs/findings.md#theorem-2-holds-with-exact-parameters-only",
    "k_f": "docs/findings.md#the-internal-force-loop-needs-k_f--1-when-sampled",
    "exponential": "docs/findings.md#the-exponential-weighting-diverges-in-a-sampled-loop-"
    "the-capped-one-does-not",
    "proposition5": "docs/findings.md#proposition-5-holds-with-wrong-parameters-the-posture-"
    "settles-slowly",
    "baselines": "docs/comparison.md#what-the-verdicts-say-of-the-baselines",
}

_ROWS_BY_DIM = {6: (0, 1, 2, 3, 4, 5), 3: (0, 1, 5), 2: (0, 1)}


def _has_lyapunov(cond: dict | None) -> bool:
    """Whether the run's controller has the paper's Lyapunov function (older files: yes)."""
    return cond is None or cond.get("has_lyapunov", True)


def _no_lyapunov(name: str, cond: dict) -> Claim:
    return _not_applicable(name, f"{cond['variant']} has no Lyapunov function")


def _not_applicable(name: str, reason: str, figure: float = float("nan")) -> Claim:
    return Claim(name, "not_applicable", figure, None, f"not applicable: {reason}", reason,
                 DOCS["assumptions"])  # fmt: skip


def _signals(data: dict, cond: dict | None, rows) -> dict:
    """The judged signals, rebuilt from the recorded truth where the file allows."""
    t = np.asarray(data["t"])
    out = {}
    if cond is not None:
        out["w"], _ = independent.weighting_law(t, **cond["weighting"])
    else:
        out["w"] = np.asarray(data["w"])
    if "v_r" in data and "v_o" in data:
        out["s_r"] = np.asarray(data["qd"]) - np.asarray(data["v_r"])
        out["s_o"] = np.asarray(data["xd"])[:, list(rows)] - np.asarray(data["v_o"])
    else:
        out["s_r"], out["s_o"] = np.asarray(data["s_r"]), np.asarray(data["s_o"])
    if "V" in data and _has_lyapunov(cond):
        if cond is not None and "v_r" in data:
            rate = independent.dissipation_rate(
                out["w"], out["s_r"], out["s_o"], cond["k_r"], cond["k_o"]
            )
            composite = cond.get("composite")
            if composite is not None and "eps" in data:  # the composite law's extended balance
                rate = rate + independent.prediction_dissipation_rate(
                    data["eps"], composite["prediction_weights"]
                )
            out["V_balance"] = np.asarray(data["V"]) + independent.cumulative_integral(t, rate)
        else:
            out["V_balance"] = np.asarray(data["V_balance"])
    last = slice(-1, None)
    grasp_points = np.asarray(data["attrs"]["grasp_placements"])[:, :3]
    pose = np.asarray(data["x"])[last]
    if "F_e_true" in data:
        out["F_I"] = independent.internal_wrenches(
            np.asarray(data["F_e_true"])[last], pose, grasp_points, rows
        )
    else:
        out["F_I"] = np.asarray(data["F_I"])[last]
    if cond is not None:
        out["F_I_des"] = independent.desired_internal_wrenches(
            cond["internal_force_load"], pose, grasp_points, rows
        )
    else:
        out["F_I_des"] = np.asarray(data["F_I_des"])[last]
    return out


_GROUPS = (("P_r_hat", "P_r_true", "adaptation_robot"), ("P_o_hat", "P_o_true", "adaptation_load"))


def _gamma(cond: dict, key: str) -> np.ndarray:
    """Gamma's diagonal: 1 / rate where the rate is positive, else 0 (left out of V)."""
    rate = np.asarray(cond[key], dtype=float)
    return np.where(rate > 0.0, 1.0 / np.where(rate > 0.0, rate, 1.0), 0.0)


def _parameter_energy(data: dict, cond: dict) -> np.ndarray:
    """``1/2 Pt^T Gamma Pt`` per sample (J)."""
    out = 0.0
    for hat, truth, rate in _GROUPS:
        error = np.asarray(data[hat]) - np.asarray(data[truth])
        out = out + 0.5 * np.sum(_gamma(cond, rate) * error**2, axis=1)
    return out


def _budget(data: dict, cond: dict | None, sig: dict, until: float | None) -> float:
    """The run's sampling budget (J) up to ``until``, granted to exact-parameter runs only.

    With exact parameters V is the sampling error itself, so its own scale says nothing; with
    wrong ones the parameter term dominates V and 2e-2 of max V is the measured scale. The
    budget grows with the torque's changes, which a broken law inflates too (a sign-flipped
    adaptation law on figure1_ppp.toml: V rose to 1e4 J with a budget of 1e8 J), so it is
    not granted where the estimates start wrong, nor to a diverged run.
    """
    if cond is None or _failed_run(data) or not all(parameters_exact(data)):
        return 0.0
    t = np.asarray(data["t"])
    keep = slice(None) if until is None else t < until
    return independent.sampling_budget(
        sig["w"][keep],
        sig["s_r"][keep],
        np.asarray(data["tau"])[keep],
        tuple(np.asarray(data[hat])[keep] for hat, _, _ in _GROUPS),
        tuple(_gamma(cond, rate) for _, _, rate in _GROUPS),
    )


def _failed_run(data: dict) -> str | None:
    failure = data.get("attrs", {}).get("failure") or None
    return None if failure == "interrupted" else failure


def _theorem1(data, cond, sig, violated, literal) -> Claim:
    if not _has_lyapunov(cond):
        return _no_lyapunov("theorem1", cond)
    if "V" not in data:
        return _not_applicable("theorem1", "V was not recorded in this run")
    change = violated.get("payload_change")
    until = None
    if change is not None:
        until = (cond or {}).get("load_change_time")
        if until is None:
            until = float(data["attrs"]["load_change_time"])
    t = np.asarray(data["t"])
    budget = _budget(data, cond, sig, until)
    extended = (cond or {}).get("composite") is not None
    integrand = "(rho^T K rho + 1/2 eps^T R eps)" if extended else "rho^T K rho"
    claim = theorem1_balance(t, np.asarray(data["V"]), sig["V_balance"], until, budget, integrand)
    if until is not None and claim.status != "not_applicable":
        claim = claim._replace(detail=claim.detail + " (judged before the payload change)")
    if literal or claim.status == "not_applicable":
        return claim
    others = [v for k, v in violated.items() if k != "payload_change"]
    if others:
        return claim.relabel("not_applicable", "; ".join(others), DOCS["assumptions"])
    if (
        claim.status == "fails"
        and _failed_run(data)
        and (cond or {}).get("weighting", {}).get("kind") == "exponential"
    ):
        return claim.relabel(
            "known_not_to_hold",
            "the exponential weighting's adaptation gain grows as exp(2 lambda t) and the "
            "sampled loop diverged",
            DOCS["exponential"],
        )
    return claim


def _exponential_until(data, cond) -> tuple[float | None, str]:
    """The rate if ``w(t) = exp(lambda t)`` over the whole run, else None and why not."""
    t_end = float(np.asarray(data["t"])[-1])
    if cond is None:
        kind = str(data["attrs"].get("weighting", "constant"))
        rate = float(data["attrs"].get("weighting_rate", 0.0))
        w_max = float("inf")
    else:
        kind, rate, w_max = (cond["weighting"][k] for k in ("kind", "rate", "w_max"))
    if kind == "constant":
        return None, "the weighting is constant (w = 1), not exp(lambda t)"
    if rate <= 0.0:
        return None, f"the {kind} weighting has lambda = {rate:g} 1/s: w is constant"
    if kind == "capped" and rate * t_end >= np.log(w_max):
        return None, (
            f"the capped weighting reached w_max = {w_max:g} at t = {np.log(w_max) / rate:.3g} "
            "s: w(t) = exp(lambda t) only before"
        )
    return rate, ""


def _corollary1(data, cond, sig, violated, literal) -> Claim:
    if not _has_lyapunov(cond):
        return _no_lyapunov("corollary1", cond)
    rate, why = _exponential_until(data, cond)
    if rate is None:
        return _not_applicable("corollary1", why)
    if "V" not in data:
        return _not_applicable("corollary1", "V was not recorded in this run")
    v = np.asarray(data["V"])
    if "V_parameters" in data:  # the composite law's Gamma(t), recorded by the loop
        kinetic = v - np.asarray(data["V_parameters"])
    else:
        kinetic = v - _parameter_energy(data, cond) if cond is not None else v
    budget = _budget(data, cond, sig, None)
    claim = corollary1_rate(np.asarray(data["t"]), kinetic, v, sig["s_r"], sig["s_o"], rate, budget)
    if literal:
        return claim
    if violated:
        return claim.relabel("not_applicable", "; ".join(violated.values()), DOCS["assumptions"])
    exponential = (cond or {}).get("weighting", {}).get("kind") == "exponential"
    if claim.status == "fails" and _failed_run(data) and exponential:
        return claim.relabel(
            "known_not_to_hold",
            "the sampled loop diverged: the adaptation gain grows as exp(2 lambda t)",
            DOCS["exponential"],
        )
    return claim


def _theorem2(data, cond, sig, violated, literal) -> Claim:
    claim = theorem2_internal_force(sig["F_I"], sig["F_I_des"])
    if literal:
        return claim
    baseline = bool((cond or {}).get("baseline"))
    if baseline:  # its parameters are nominal by design: frozen estimates are its law
        violated = {code: why for code, why in violated.items() if code != "frozen_estimates"}
    if violated:
        return claim.relabel("not_applicable", "; ".join(violated.values()), DOCS["assumptions"])
    if claim.status != "fails":
        return claim
    k_f = max((cond or {}).get("k_f", [0.0]), default=0.0)
    if k_f >= 1.0:
        return claim.relabel(
            "known_not_to_hold",
            f"K_f = {k_f:g} >= 1: the sampled internal-force loop e_f(k+1) = -K_f e_f(k) + d "
            "is not stable",
            DOCS["k_f"],
        )
    exact_r, exact_o = parameters_exact(data)
    if not (exact_r and exact_o) and baseline:
        return claim.relabel(
            "known_not_to_hold",
            f"{cond['variant']}'s nominal parameters are wrong: its model's torque error along "
            "the internal-force directions causes no motion and only the K_f feedback acts on "
            "it",
            DOCS["baselines"],
        )
    if not (exact_r and exact_o) and not _settles_squeeze(cond):
        return claim.relabel(
            "known_not_to_hold",
            "the parameter estimates are wrong: torque errors along the internal-force "
            "directions cause no motion, so the adaptation never removes them",
            DOCS["theorem2"],
        )
    return claim


def _settles_squeeze(cond: dict | None) -> bool:
    """Whether Theorem 2 should hold with wrong parameters: the controller settles e_f.

    The composite law (its estimates converge along the path) or an internal-force integral.
    """
    if cond is None:
        return False
    return cond.get("composite") is not None or max(cond.get("k_i", [0.0]), default=0.0) > 0.0


def _proposition5(data, cond, violated, literal) -> Claim:
    if (cond or {}).get("baseline"):
        return _not_applicable(
            "proposition5",
            f"{cond['variant']} is not the paper's law (Proposition 5 is about its self-motion "
            "reference v_r = J^+ v_o - k_H P_J grad H)",
        )
    attrs = data["attrs"]
    n_i, m = np.asarray(attrs["n_i"]), int(attrs["task_dim"])
    redundant = n_i > m
    if not redundant.any():
        return _not_applicable(
            "proposition5", f"no robot is redundant (n_i = task dimension {m} for every robot)"
        )
    if cond is not None:
        controlled = np.array(
            [
                c is not None and kh > 0.0
                for c, kh in zip(cond["costs"], cond["null_space_gain"], strict=True)
            ]
        )
        redundant &= controlled
        if not redundant.any():
            return _not_applicable(
                "proposition5",
                "no redundant robot descends a redundancy cost (a cost and k_H > 0)",
            )
    t = np.asarray(data["t"])
    null_grad = np.asarray(data["null_grad"])[:, redundant]
    since = held_since(t, np.asarray(data["x_des"]))
    if t[-1] - since < 0.25 * (t[-1] - t[0]):
        return _not_applicable(
            "proposition5",
            "x_d was not held still over the last quarter of the run (Proposition 5 is a "
            f"claim for a fixed x_d); final max ||P_J grad H|| {float(null_grad[-1].max()):.3g}",
        )
    claim = proposition5_posture(null_grad)
    if literal:
        return claim
    if violated:
        return claim.relabel("not_applicable", "; ".join(violated.values()), DOCS["assumptions"])
    exact_r, exact_o = parameters_exact(data)
    if claim.status == "fails" and not (exact_r and exact_o):
        return claim.relabel(
            "known_not_to_hold",
            "the parameter estimates are wrong: the self-motion loop holds the posture off the "
            "minimiser until the adaptation removes the torque error",
            DOCS["proposition5"],
        )
    return claim


def judge_claims(data: dict, literal: bool = False) -> dict[str, Claim]:
    """Every claim's verdict on a run's data; ``literal``: the paper's claims as stated."""
    t = np.asarray(data.get("t", ()))
    if t.size < 2:
        reason = "the run recorded fewer than two samples"
        return {name: _not_applicable(name, reason) for name in CLAIM_NAMES}
    cond = read_conditions(data)
    rows = cond["task_rows"] if cond else _ROWS_BY_DIM[int(data["attrs"]["task_dim"])]
    violated = violated_assumptions(data, cond)
    sig = _signals(data, cond, rows)
    return {
        "theorem1": _theorem1(data, cond, sig, violated, literal),
        "corollary1": _corollary1(data, cond, sig, violated, literal),
        "theorem2": _theorem2(data, cond, sig, violated, literal),
        "proposition5": _proposition5(data, cond, violated, literal),
    }


def final_internal_force_error(data: dict) -> float:
    """``||F_Id - F_I||`` at the last sample (N), from the plant's constraint wrenches."""
    cond = read_conditions(data)
    rows = cond["task_rows"] if cond else _ROWS_BY_DIM[int(data["attrs"]["task_dim"])]
    sig = _signals(data, cond, rows)
    return float(np.linalg.norm(sig["F_I_des"][-1] - sig["F_I"][-1]))
