"""The paper's claims, judged on a recorded run: the single place a verdict is computed.

``coopadapt verify``, ``summary.json`` and the tests all call :func:`judge_claims`, so the
verdict a user sees is the one the tests check. Each claim gets a status:

* ``holds`` / ``fails``: the run meets the claim's assumptions and the figure is within
  (beyond) its tolerance; ``verify`` exits 1 on a ``fails``;
* ``known_not_to_hold``: the run is in a regime where the docs explain why the paper's claim
  does not hold (``reason`` and ``doc`` say which), and the figure is beyond the tolerance;
* ``not_applicable``: the run violates an assumption of the claim (``reason`` names it).

What is judged is rebuilt from the plant's truth (:mod:`coopadapt.analysis.independent`):
the internal force from the plant's own constraint wrenches with an independent grasp
matrix, the dissipation from the recorded velocities, references and gains, the weighting
from its law. The rules (:mod:`coopadapt.analysis.verdicts`), for the run's conditions
(:mod:`coopadapt.analysis.conditions`, read from ``trajectory.h5`` alone):

=========== ============================================ ===================================
claim       figure                                       tolerance
=========== ============================================ ===================================
Theorem 1   max |V + int rho^T K rho - V(0)| (J), before a  the largest of 2e-2 max V and 2e-2
            payload change                               of the run's sampling budget (J)
Corollary 1 max 1/2 (w s)^T D (w s) (J)                  V(0) + the Theorem-1 tolerance
Theorem 2   final ||F_Id - F_I|| over max(1 N, ||F_Id||) 5e-2
Prop. 5     final ||P_J grad H|| over its peak (robots   1e-2
            with n_i > m, a cost and k_H > 0)
=========== ============================================ ===================================

=========== ============================================ ===================================
claim       not applicable when                          known not to hold when it fails and
=========== ============================================ ===================================
Theorem 1   a fault (delay; torque limits that clipped;  the weighting is exponential and
            friction; an external wrench), sensor noise  the sampled loop diverged
            or bias, a robust remedy, the computed-
            torque baseline, wrong estimates that do
            not adapt
Corollary 1 as Theorem 1, or a payload change, or w is   as Theorem 1
            not exp(lambda t) over the whole run
            (constant; capped and reaching w_max)
Theorem 2   as Theorem 1, or a payload change            K_f >= 1 (the sampled loop is
                                                         unstable); estimates wrong at t = 0
                                                         and the paper's law (not the
                                                         composite law, no integral k_i)
Prop. 5     as Theorem 2; no robot with n_i > m, a cost  the estimates were wrong at t = 0
            and k_H > 0; x_d not held still over the
            last quarter of the run
=========== ============================================ ===================================

The composite law's Theorem 1 is its extended balance ``V + int(rho^T K rho + 1/2 eps^T R
eps) = V(0)`` (docs/identification.md), with the same tolerance.

A claim that passes in a known regime is ``holds``. ``literal=True`` (``verify --literal``)
skips the last two columns except what makes a figure meaningless (no V, w not exponential
for Corollary 1, no redundant robot or a moving x_d for Proposition 5). docs/verdicts.md
explains each rule with the measured figures.
"""

from coopadapt.analysis.claims import (
    PROPOSITION5_TOLERANCE,
    STATUSES,
    THEOREM1_BUDGET_FRACTION,
    THEOREM1_ENERGY_FLOOR,
    THEOREM1_TOLERANCE,
    THEOREM2_TOLERANCE,
    Claim,
    corollary1_rate,
    decay_rate,
    held_since,
    proposition5_posture,
    theorem1_balance,
    theorem2_internal_force,
)
from coopadapt.analysis.conditions import (
    parameters_exact,
    read_conditions,
    run_conditions,
    violated_assumptions,
)
from coopadapt.analysis.verdicts import CLAIM_NAMES, DOCS, judge_claims

__all__ = [
    "Claim",
    "STATUSES",
    "CLAIM_NAMES",
    "DOCS",
    "judge_claims",
    "run_conditions",
    "read_conditions",
    "violated_assumptions",
    "parameters_exact",
    "decay_rate",
    "held_since",
    "theorem1_balance",
    "corollary1_rate",
    "theorem2_internal_force",
    "proposition5_posture",
    "THEOREM1_TOLERANCE",
    "THEOREM1_ENERGY_FLOOR",
    "THEOREM1_BUDGET_FRACTION",
    "THEOREM2_TOLERANCE",
    "PROPOSITION5_TOLERANCE",
]
