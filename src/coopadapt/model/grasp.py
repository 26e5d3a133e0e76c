"""Grasp geometry: the transforms T_i, the grasp matrix G, its inverse and internal forces.

Paper, Eqs. (8), (9), (14) and (16). With ``r_i`` the vector from the load reference point to
grasp point i (world axes, m),

    T_i = [[I, 0], [S(r_i), I]]      (6, 6)
    G   = [T_1 ... T_k]              (6, 6k),   F_o = G F_e,   G^T xdot = v_c,

so ``T_i`` moves a wrench from grasp point i to the load reference point, and ``T_i^T`` moves
a load twist to the grasp point. For a planar task the rows and columns are restricted to the
task's (see :mod:`coopadapt.model.task`); the result is exact because the planar subspaces are
invariant under ``T_i``.
"""

from __future__ import annotations

import numpy as np

from coopadapt.errors import ParameterError, ShapeError
from coopadapt.kernels.geometry import grasp_matrix6
from coopadapt.model.task import SPATIAL, TaskSpace
from coopadapt.spatial import skew

__all__ = [
    "grasp_transform",
    "grasp_matrix",
    "grasp_matrix_from_offsets",
    "grasp_matrix_pinv",
    "internal_force_projector",
]


def grasp_transform(offset_world: np.ndarray, task: TaskSpace = SPATIAL) -> np.ndarray:
    """Return T_i of Eq. (9) for grasp offset ``r_i`` (m, world axes), on the task rows."""
    offset_world = np.asarray(offset_world, dtype=float)
    if offset_world.shape != (3,):
        raise ShapeError("grasp offset", (3,), offset_world.shape)
    transform = np.eye(6)
    transform[3:, :3] = skew(offset_world)  # (6, 6)
    return task.select_square(transform)


def grasp_matrix(offsets_world: np.ndarray, task: TaskSpace = SPATIAL) -> np.ndarray:
    """Return G = [T_1 ... T_k] of Eq. (8), shape (m, m k), from offsets of shape (k, 3)."""
    offsets_world = np.asarray(offsets_world, dtype=float)
    if offsets_world.ndim != 2 or offsets_world.shape[1] != 3:
        raise ShapeError("grasp offsets", "(k, 3)", offsets_world.shape)
    columns = np.array([6 * i + r for i in range(offsets_world.shape[0]) for r in task.rows])
    return grasp_matrix_from_offsets(offsets_world, task, columns)  # (m, m k)


def grasp_matrix_from_offsets(
    offsets_world: np.ndarray, task: TaskSpace, task_columns: np.ndarray
) -> np.ndarray:
    """G for (k, 3) offsets, built in one pass; ``task_columns`` picks the task columns.

    :func:`grasp_matrix` checks its input and calls this; the controller and the plant call
    it directly with the task columns precomputed (no per-grasp matrices).
    """
    full = grasp_matrix6(np.asarray(offsets_world, dtype=float))  # (6, 6k)
    if task.is_full:
        return full
    return full[task.rows, :][:, task_columns]


def grasp_matrix_pinv(grasp: np.ndarray, weight: np.ndarray | None = None) -> np.ndarray:
    """Right inverse of the grasp matrix (Eq. 16), shape (m k, m).

    Without a weight this is the Moore-Penrose inverse ``G^+ = G^T (G G^T)^-1``. With a
    symmetric positive-definite ``weight`` W of shape (m k, m k) it is the weighted inverse
    ``W^-1 G^T (G W^-1 G^T)^-1``, which minimises ``F^T W F`` among the wrenches with
    ``G F = F_o``. Either way ``G G^+ = I``.
    """
    grasp = np.asarray(grasp, dtype=float)
    m, mk = grasp.shape
    if weight is None:
        weighted_gt = grasp.T  # (m k, m)
    else:
        weight = np.asarray(weight, dtype=float)
        if weight.shape != (mk, mk):
            raise ShapeError("grasp weight", (mk, mk), weight.shape)
        try:
            chol = np.linalg.cholesky(weight)
        except np.linalg.LinAlgError as err:
            raise ParameterError("grasp weight", "a matrix", "symmetric positive definite") from err
        weighted_gt = np.linalg.solve(chol.T, np.linalg.solve(chol, grasp.T))  # W^-1 G^T
    gram = grasp @ weighted_gt  # (m, m)
    return np.linalg.solve(gram, weighted_gt.T).T  # (m k, m)


def internal_force_projector(grasp: np.ndarray, grasp_pinv: np.ndarray) -> np.ndarray:
    """Projector ``I - G^+ G`` onto the internal (squeeze) wrenches, shape (m k, m k).

    Its image is the null space of G: ``G (I - G^+ G) F = 0`` for every F, so the projected
    wrench does not move the load (Eqs. 16-17).
    """
    return np.eye(grasp.shape[1]) - grasp_pinv @ grasp
