"""Small SO(3)/SE(3) helpers shared by the models, the plant and the controller.

Conventions used throughout coopadapt:

* A twist is ``[v; w]``: the linear velocity of a named point and the angular velocity,
  both in world axes (m/s, rad/s).
* A wrench is ``[f; eta]``: force and moment about a named point, world axes (N, N m).
* ``skew(a) @ b == np.cross(a, b)``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = [
    "cross",
    "skew",
    "se3",
]


def skew(a: np.ndarray) -> np.ndarray:
    """Return the cross-product matrix S(a), with S(a) b = a x b; the paper's Omega(r)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])  # (3, 3)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (``np.cross`` costs some 50 us a call on small arrays)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def se3(position=(0.0, 0.0, 0.0), rotation: np.ndarray | None = None, rpy=None) -> pin.SE3:
    """Build a placement from a position (m) and a rotation matrix or roll-pitch-yaw (rad)."""
    if rotation is None:
        rotation = pin.rpy.rpyToMatrix(*rpy) if rpy is not None else np.eye(3)
    return pin.SE3(np.asarray(rotation, dtype=float), np.asarray(position, dtype=float))
