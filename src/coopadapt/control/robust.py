"""Robust adaptation, beyond the paper: projection, sigma-modification and a dead zone.

The paper's update laws assume exact measurements and no disturbance; with noise, delay or
an unmodelled force the estimates can drift without bound while the tracking error stays
small (parameter drift). The standard remedies, each off by default:

* ``projection = "box"``: keep each estimate within ``Phat_0 +- margin (|Phat_0| + s)``
  (s: 0.1 kg for masses, 0.01 kg m for first moments, 1e-3 kg m^2 for inertias);
  ``"physical"``: keep each body physically consistent (mass >= 1e-6 kg, rotational inertia
  about the centre of mass positive semi-definite);
* ``sigma``: sigma-modification, ``Pdot += -sigma Gamma^-1 (Phat - Phat_0)`` (1/s);
* ``dead_zone``: no adaptation while ``||[s_r; s_o]|| < dead_zone`` (rad/s, m/s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coopadapt.errors import ParameterError

__all__ = ["Robust", "PROJECTIONS", "project_physical", "box_bounds"]

PROJECTIONS = ("none", "box", "physical")
_SCALE = np.array([0.1, 0.01, 0.01, 0.01, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3])


@dataclass(frozen=True)
class Robust:
    """Which robust-adaptation remedies are on; ``Robust()`` is none (the paper's law)."""

    projection: str = "none"
    box_margin: float = 1.0
    sigma: float = 0.0
    dead_zone: float = 0.0

    def __post_init__(self):
        if self.projection not in PROJECTIONS:
            raise ParameterError("projection", self.projection, f"one of {list(PROJECTIONS)}")
        for name in ("box_margin", "sigma", "dead_zone"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0.0):
                raise ParameterError(name, getattr(self, name), "a non-negative number")
        #: whether any remedy is on
        object.__setattr__(
            self, "active", self.projection != "none" or self.sigma > 0.0 or self.dead_zone > 0.0
        )


def box_bounds(reference: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the box around the reference estimates (10 per body)."""
    scale = np.tile(_SCALE, reference.size // 10)
    half = margin * (np.abs(reference) + scale)
    return reference - half, reference + half


def project_physical(parameters: np.ndarray) -> np.ndarray:
    """Each body's 10 parameters made physically consistent (see the module docstring)."""
    out = parameters.copy().reshape(-1, 10)
    for body in out:
        mass = max(body[0], 1e-6)
        com = body[1:4] / mass
        ixx, ixy, iyy, ixz, iyz, izz = body[4:]
        origin = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        s = np.array([[0, -com[2], com[1]], [com[2], 0, -com[0]], [-com[1], com[0], 0]])
        about_com = origin - mass * s.T @ s
        values, vectors = np.linalg.eigh(0.5 * (about_com + about_com.T))
        fixed = vectors @ np.diag(np.maximum(values, 0.0)) @ vectors.T + mass * s.T @ s
        body[0] = mass
        body[1:4] = mass * com
        body[4:] = [fixed[0, 0], fixed[0, 1], fixed[1, 1], fixed[0, 2], fixed[1, 2], fixed[2, 2]]
    return out.ravel()
