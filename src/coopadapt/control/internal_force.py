"""Integral action on the internal-force error, in the null space of G (beyond the paper).

The paper's internal-force term (Eq. 44) is ``tau_f = F_Id + K_f e_f`` with ``e_f = F_Id -
F_I``; with wrong parameters ``e_f`` settles at a residual (docs/findings.md). Integral
action removes a residual that varies slowly:

    tau_f = F_Id + K_f e_f(k) + K_i X z(k),    z(k + 1) = z(k) + T X^T e_f(k),    z(0) = 0

with ``X = diag(R, R)`` per grasp: z integrates the error in load axes, where the null space
of G does not turn with the load (``G(R) = X G(I) X^T``), so z stays in it; the kernel
projects ``K_i X z`` onto the null space of G again against round-off. It does no work on
the load's motion (``G tau_f = 0``), so Theorem 1's balance is unchanged.

The sampled loop. The wrist sensors are read at the start of a period, under the torque of
the period before, and the grasps are rigid, so the internal wrench follows the command at
once: ``F_I(k + 1) = F_Id + K_f e_f(k) + K_i z(k) + d(k)``, d the internal wrench of the
torque model's error. Then ``e_f(k + 1) = -K_f e_f(k) - K_i z(k) - d(k)`` and with
``z(k + 1) = z(k) + T e_f(k)`` the characteristic polynomial of the loop is

    p(s) = s^2 + (K_f - 1) s + (K_i T - K_f).

Jury's test (``|p(0)| < 1``, ``p(1) > 0``, ``p(-1) > 0``) gives ``0 < K_i T < 1 + K_f`` (and
``K_f < 1``, the proportional bound of docs/findings.md): :func:`integral_gain_limit`. A
constant d is removed exactly (``e_f = 0`` at the fixed point). With ``K_f = 0.5`` and
``K_i T = 0.5625`` both roots are 0.25; the example scenarios use ``K_i T = 0.1``
(roots 0.93 and -0.43: a time constant of about 14 periods).
"""

from __future__ import annotations

import logging

import numpy as np

from coopadapt.errors import ParameterError
from coopadapt.kernels.internal_force import integral_step

__all__ = ["integral_gain_limit", "check_integral_gain", "integral_step"]

_log = logging.getLogger("coopadapt.control.internal_force")


def integral_gain_limit(k_f, period: float) -> float:
    """The largest stable K_i (1/s) of the sampled internal-force loop: ``(1 + K_f) / T``.

    ``k_f`` (scalar or diagonal) enters through its smallest entry, the tightest row.
    """
    return (1.0 + float(np.min(k_f))) / float(period)


def check_integral_gain(k_i, k_f, period: float | None) -> None:
    """Refuse an integral without a control period; warn where K_i T crosses ``1 + K_f``."""
    if period is None or not period > 0.0:
        raise ParameterError(
            "control period", period, "a positive number of seconds (the integral K_i needs T)"
        )
    limit = integral_gain_limit(k_f, period)
    largest = float(np.max(k_i))
    if largest >= limit:
        _log.warning(
            "controller.k_i = %.4g 1/s is beyond the sampled-loop limit (1 + K_f) / T = %.4g "
            "1/s at T = %.4g s: the internal-force error will oscillate and grow; lower k_i "
            "or raise the control rate",
            largest,
            limit,
            period,
        )
