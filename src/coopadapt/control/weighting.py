"""The weighting w(t) of the errors, Eq. (36), and its rate lambda(t) = wdot / w.

With rho = w s the reference accelerations are ``a = vdot_ref + lambda(t) (v_ref - qdot)``
(Eqs. 41-42) and the update laws ``Pdot = -Gamma^-1 Y^T s w^2`` (Eqs. 45-46); the Lyapunov
argument of Theorem 1 holds for any such w.

* ``exponential`` (the paper): ``w = exp(lambda t)``; the adaptation gain grows as
  ``exp(2 lambda t)``, which a sampled loop cannot follow for long (see the docs).
* ``constant`` (Slotine-Li): ``w = 1``, ``lambda = 0``.
* ``capped``: ``w = min(exp(lambda t), w_max)``, ``lambda = 0`` once capped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coopadapt.errors import ParameterError

__all__ = ["Weighting", "WEIGHTING_KINDS"]

WEIGHTING_KINDS = ("exponential", "constant", "capped")


@dataclass(frozen=True)
class Weighting:
    """A weighting law: ``kind``, ``rate`` lambda (1/s) and the cap ``w_max`` for ``capped``."""

    kind: str = "capped"
    rate: float = 0.5
    w_max: float = 10.0

    def __post_init__(self):
        if self.kind not in WEIGHTING_KINDS:
            raise ParameterError("weighting kind", self.kind, f"one of {list(WEIGHTING_KINDS)}")
        if not (np.isfinite(self.rate) and self.rate >= 0.0):
            raise ParameterError("weighting rate", self.rate, "a non-negative number (1/s)")
        if not (np.isfinite(self.w_max) and self.w_max >= 1.0):
            raise ParameterError("weighting w_max", self.w_max, "a number >= 1")
        object.__setattr__(self, "_log_w_max", math.log(self.w_max))

    def __call__(self, t: float) -> tuple[float, float]:
        """``(w(t), lambda(t))``."""
        if self.kind == "constant":
            return 1.0, 0.0
        exponent = self.rate * t
        if self.kind == "capped" and exponent >= self._log_w_max:
            return self.w_max, 0.0
        return (math.exp(exponent) if exponent < 709.0 else math.inf), self.rate
