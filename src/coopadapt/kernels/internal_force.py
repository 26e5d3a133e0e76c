"""The internal-force integrator's step, compiled (see :mod:`coopadapt.control.internal_force`)."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["integral_step"]


@njit(cache=True)
def integral_step(task_columns, rotation, desired, measured, integral, period):
    """``z + T X^T (F_Id - F_I)``: the integral of the internal-force error, in load axes.

    ``desired`` and ``measured`` are F_Id and F_I (m k,), task rows per grasp in world
    axes; ``X^T`` turns each grasp's ``[f; eta]`` into load axes (``R^T f``, ``R^T eta``);
    ``integral`` z (m k,) likewise in load axes; ``task_columns`` the task rows of the
    6-row-a-grasp layout. Returns a new array.
    """
    k = task_columns[-1] // 6 + 1
    error6 = np.zeros(6 * k)
    error6[task_columns] = desired - measured
    load6 = np.zeros(6 * k)
    for i in range(k):
        for half in range(2):
            at = 6 * i + 3 * half
            for r in range(3):
                load6[at + r] = (
                    rotation[0, r] * error6[at]
                    + rotation[1, r] * error6[at + 1]
                    + rotation[2, r] * error6[at + 2]
                )
    return integral + period * load6[task_columns]
