"""The named layouts of the controller kernels' flat arrays: their constants and signals.

:func:`coopadapt.kernels.control.control_signals` takes the controller's constants packed
in two arrays (:func:`control_constants`, unpacked into views by :func:`unpack_constants`),
because Numba's dispatch costs about 60 ns an argument, and returns its signals in one
array (:data:`CONTROL_FIELDS`, :func:`control_offsets`, :func:`control_layout`), because
each returned array costs about 0.35 us; :func:`~coopadapt.kernels.control.torques_and_rates`
takes its constants the same way (:func:`torque_constants`, :func:`unpack_torque_constants`)
and writes the torque and the robot estimate rates into that same array.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "CONTROL_FIELDS",
    "FLAGS",
    "control_offsets",
    "control_layout",
    "control_constants",
    "unpack_constants",
    "torque_constants",
    "unpack_torque_constants",
]


CONTROL_FIELDS = (
    "e", "e_rate", "v_o", "vdot_o", "s_o", "a_o6", "v_ff_o6",
    "v_r", "vdot_r", "s_r", "a_r", "half_sum", "half_difference", "null_gradient",
    "rate_o", "f_i", "f_id", "jt_wrench", "cost", "tau", "rate_r", "desired", "status",
)  # fmt: skip


@njit(cache=True)
def control_offsets(m, n, k, p):
    """Where each field of :data:`CONTROL_FIELDS` starts in the signals' array.

    ``p`` is the number of robot parameters. One more entry than fields: the last is the
    array's size.
    """
    mk = m * k
    sizes = (m, m, m, m, m, 6, 6, n, n, n, n, n, n, k, 10, mk, mk, n, k, n, p, 24, 1)
    out = np.empty(len(sizes) + 1, dtype=np.int64)
    out[0] = 0
    for i in range(len(sizes)):
        out[i + 1] = out[i] + sizes[i]
    return out


def control_layout(m: int, n: int, k: int, p: int) -> dict[str, slice]:
    """Where each signal lies in the flat array that :func:`~.control.control_signals` returns."""
    at = control_offsets(m, n, k, p)
    return {name: slice(at[i], at[i + 1]) for i, name in enumerate(CONTROL_FIELDS)}


FLAGS = ("has_rotation", "feedforward_measured", "use_integral")


def control_constants(
    p, rows, task_columns, starts, supports, flags, gamma, singular_bound, grasp_points,
    null_space_gains, gravity, k_o, load_rate_gains, k_f, k_i, internal_force_load,
    cost_modes, cost_weights, cost_centres,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The controller's constants for :func:`~.control.control_signals`: ``(index, values)``.

    ``index`` (int64) is ``[m, k, n, p, flags (3, see FLAGS), rows (m), task_columns (m k),
    starts (k + 1), supports (n, 0 or 1), cost_modes (k)]``, ``values`` (float) ``[gamma,
    singular_bound, grasp_points (3 k, row-major of (3, k)), null_space_gains (k), gravity
    (3), k_o (m), load_rate_gains (10), k_f (m k), k_i (m k), internal_force_load (6 k,
    row-major of (k, 6)), cost_weights (n n, the stacked M_h), cost_centres (n, q_c)]``:
    two arguments instead of eighteen, each of which costs Numba's dispatch. ``p`` is the
    number of robot parameters (the size of the signals' ``rate_r``). The cost arrays are
    those of :func:`~.quadratic_cost.quadratic_costs_into` (``cost_modes`` all 0: the
    caller evaluates the costs).
    """
    rows = np.asarray(rows, dtype=np.int64)
    m, k, n = rows.size, len(starts) - 1, len(supports)
    index = np.concatenate(
        [
            [m, k, n, p],
            np.asarray(flags, dtype=np.int64),
            rows,
            np.asarray(task_columns, dtype=np.int64),
            np.asarray(starts, dtype=np.int64),
            np.asarray(supports, dtype=np.int64),
            np.asarray(cost_modes, dtype=np.int64),
        ]
    ).astype(np.int64)
    values = np.concatenate(
        [
            [gamma, singular_bound],
            np.asarray(grasp_points, dtype=float).ravel(),
            null_space_gains,
            gravity,
            k_o,
            load_rate_gains,
            k_f,
            k_i,
            np.asarray(internal_force_load, dtype=float).ravel(),
            np.asarray(cost_weights, dtype=float).ravel(),
            cost_centres,
        ]
    ).astype(float)
    return index, values


@njit(cache=True)
def unpack_constants(index, values):
    """The views of :func:`control_constants`' two arrays, in its order."""
    m, k, n = index[0], index[1], index[2]
    mk = m * k
    at = 7
    rows = index[at : at + m]
    at += m
    task_columns = index[at : at + mk]
    at += mk
    starts = index[at : at + k + 1]
    at += k + 1
    supports = index[at : at + n]  # 0 or 1
    cost_modes = index[at + n : at + n + k]
    grasp_points = values[2 : 2 + 3 * k].reshape((3, k))
    at = 2 + 3 * k
    null_space_gains = values[at : at + k]
    gravity = values[at + k : at + k + 3]
    at += k + 3
    k_o = values[at : at + m]
    load_rate_gains = values[at + m : at + m + 10]
    at += m + 10
    k_f = values[at : at + mk]
    k_i = values[at + mk : at + 2 * mk]
    at += 2 * mk
    internal_force_load = values[at : at + 6 * k].reshape((k, 6))
    at += 6 * k
    cost_weights = values[at : at + n * n].reshape((n, n))
    cost_centres = values[at + n * n : at + n * n + n]
    return (
        index[3], rows, task_columns, starts, supports, index[4] != 0, index[5] != 0, index[6] != 0,
        values[0], values[1], grasp_points, null_space_gains, gravity, k_o, load_rate_gains,
        k_f, k_i, internal_force_load, cost_modes, cost_weights, cost_centres,
    )  # fmt: skip


def torque_constants(
    m, k, k_r, robot_rate_gains, row_starts, parameter_starts
) -> tuple[np.ndarray, np.ndarray]:
    """The constants of :func:`~.control.torques_and_rates`: ``(index, values)``.

    ``index`` (int64) is ``[m, k, n, p, blocks, row_starts (blocks + 1), parameter_starts
    (blocks + 1)]`` (the regressor's diagonal blocks), ``values`` (float) ``[k_r (n),
    robot_rate_gains (p)]``: two arguments instead of four, and the sizes that place the
    kernel's fields in the signals' array (:func:`control_offsets`).
    """
    n, p = len(k_r), len(robot_rate_gains)
    index = np.concatenate(
        [[m, k, n, p, len(row_starts) - 1], np.asarray(row_starts), np.asarray(parameter_starts)]
    ).astype(np.int64)
    values = np.concatenate([k_r, robot_rate_gains]).astype(float)
    return index, values


@njit(cache=True)
def unpack_torque_constants(index, values):
    """The views of :func:`torque_constants`' two arrays.

    ``(m, k, n, p, row_starts, parameter_starts, k_r, robot_rate_gains)``.
    """
    m, k, n, p, blocks = index[0], index[1], index[2], index[3], index[4]
    row_starts = index[5 : 6 + blocks]
    parameter_starts = index[6 + blocks : 7 + 2 * blocks]
    return m, k, n, p, row_starts, parameter_starts, values[:n], values[n : n + p]
