"""The layouts of the closed-chain kernels' arrays (:mod:`coopadapt.kernels.kkt_factors`).

Three arrays carry everything a chain's kernels need besides Pinocchio's terms, so that a
call passes few arguments (Numba's dispatch costs about 60 ns an argument):

* the integer index (:func:`pack_index`, :data:`INDEX_FIELDS`), one vector: the task rows,
  the grasps' task columns, the robots' joint ranges, the joints that move each grasp, the
  grasp frames' parent joints;
* the float table (:func:`pack_constants`, :data:`CONSTANT_FIELDS`), 2-D: gravity, the A4
  bound, the load's frame, grasp points, inertia and parameters, the grasp frames'
  placements in their joints, the inverse of the load's inertia;
* the work array (:func:`work_shape`, :data:`WORK_FIELDS`), 2-D: the factors of a state,
  then the kernels' temporaries.

In the 2-D arrays each field is a block of rows, its columns from the first: a slice is
free in a compiled kernel where a reshape costs about 20 ns. The ``*_views`` functions give
the fields as views, in their tuples' order; they are inlined where they are called.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "INDEX_FIELDS",
    "CONSTANT_FIELDS",
    "WORK_FIELDS",
    "pack_index",
    "pack_constants",
    "index_views",
    "constant_views",
    "row_starts",
    "work_shape",
    "pose_row",
    "work_views",
]

#: the integer array's fields, after its three sizes ``[n, m, k]``: the task rows (m), the
#: task rows of every grasp in a 6k-vector (m k), each robot's first joint and the end (k + 1),
#: 1 where a joint supports its robot's grasp frame (n), each grasp frame's parent joint (k)
INDEX_FIELDS = ("rows", "task_columns", "starts", "supports", "grasp_joints")
#: the float table's fields, each a block of rows from the first column: the A4 bound on
#: lambda_min(J_i J_i^T) and gravity (one row: 1 + 3), the load frame in grasp 0's frame
#: (4, 4), the grasp points in the load frame (3, k), the load's spatial inertia in its own
#: axes (6, 6), its parameters P_o (one row: 10), each grasp frame's placement in its
#: parent joint (k, 12: rotation, row-major, then translation) and the inverse of the load's
#: spatial inertia in its own axes (6, 6)
CONSTANT_FIELDS = (
    "singular_bound",
    "gravity",
    "load_to_grasp0",
    "grasp_points",
    "load_mass_body",
    "load_parameters",
    "grasp_in_joint",
    "load_mass_inverse_body",
)
#: the work array's fields, in order (their shapes: :func:`work_views`), then the temporaries
WORK_FIELDS = ("low_d", "w", "low_m", "b", "low_s", "r_c", "bias", "load_bias", "pose")


def pack_index(rows, task_columns, starts, supports, grasp_joints) -> np.ndarray:
    """The integer array of :data:`INDEX_FIELDS`, after the sizes ``[n, m, k]``."""
    rows, task_columns = np.asarray(rows), np.asarray(task_columns)
    starts, supports = np.asarray(starts), np.asarray(supports)
    sizes = [supports.size, rows.size, starts.size - 1]
    parts = [sizes, rows, task_columns, starts, supports.astype(np.int64), grasp_joints]
    return np.concatenate([np.asarray(p, dtype=np.int64).ravel() for p in parts])


def pack_constants(
    singular_bound,
    gravity,
    load_to_grasp0,
    grasp_points,
    load_mass_body,
    load_parameters,
    grasp_in_joint,
    load_mass_inverse_body,
) -> np.ndarray:
    """The float table of :data:`CONSTANT_FIELDS` (21 + k, max(12, k))."""
    grasp_points = np.asarray(grasp_points, dtype=np.float64)
    k = grasp_points.shape[1]
    table = np.zeros((21 + k, max(12, k)))
    table[0, :4] = [singular_bound, *gravity]
    table[1:5, :4] = load_to_grasp0
    table[5:8, :k] = grasp_points
    table[8:14, :6] = load_mass_body
    table[14, :10] = load_parameters
    table[15 : 15 + k, :12] = grasp_in_joint
    table[15 + k : 21 + k, :6] = load_mass_inverse_body
    return table


@njit(cache=True, inline="always")
def index_views(index):
    """The fields of :func:`pack_index`'s array, as views in :data:`INDEX_FIELDS`' order."""
    n, m, k = index[0], index[1], index[2]
    o1 = 3 + m
    o2 = o1 + m * k
    o3 = o2 + k + 1
    o4 = o3 + n
    return index[3:o1], index[o1:o2], index[o2:o3], index[o3:o4], index[o4 : o4 + k]


@njit(cache=True, inline="always")
def constant_views(constants, k):
    """The fields of :func:`pack_constants`' table, as views in :data:`CONSTANT_FIELDS`' order."""
    return (
        constants[0, 0],
        constants[0, 1:4],
        constants[1:5, :4],
        constants[5:8, :k],
        constants[8:14, :6],
        constants[14, :10],
        constants[15 : 15 + k, :12],
        constants[15 + k : 21 + k, :6],
    )


@njit(cache=True, inline="always")
def row_starts(n, m, k):
    """The first row of each block of the work array (:func:`work_views`' order), and the rows."""
    mk = m * k
    r1 = n  # low_d
    r2 = r1 + n  # w
    r3 = r2 + m  # low_m
    r4 = r3 + m  # b
    r5 = r4 + mk  # low_s
    # r_c, bias, load_bias, pose, drift6, grasp_twist0, load_bias6, twist6, y, z: a row
    r6 = r5 + 10
    r7 = r6 + 6  # jac6
    r8 = r7 + m  # gram
    r9 = r8 + m  # load_mass
    r10 = r9 + 6  # load_mass6
    r11 = r10 + 6  # grasp6
    r12 = r11 + k  # offsets
    return (0, r1, r2, r3, r4, r5, r6, r7, r8, r9, r10, r11, r12, r12 + 3)  # rotation


def work_shape(n: int, m: int, k: int) -> tuple[int, int]:
    """The work array's shape for n joints, m task rows and k robots."""
    return row_starts(n, m, k)[-1], max(n, m * k, 12 + m, 6 * k)


def pose_row(n: int, m: int, k: int) -> int:
    """The work array's row holding the pose (its first 12 + m columns)."""
    return row_starts(n, m, k)[5] + 3


@njit(cache=True, inline="always")
def work_views(work, n, m, k):
    """The work array's blocks: :data:`WORK_FIELDS`, then the kernels' temporaries.

    The temporaries: ``jac6`` (6, n), ``drift6`` (6), ``gram`` (m, m), ``load_mass`` (m, m),
    ``grasp_twist0`` (6), ``load_mass6`` (6, 6), ``load_bias6`` (6), ``grasp6`` (6, 6k),
    ``twist6`` (6), ``offsets`` (k, 3), ``rotation``
    (3, 3), ``y`` (n), ``z`` (m).
    """
    at = row_starts(n, m, k)
    mk = m * k
    row = at[5]  # the one-row blocks
    return (
        work[at[0] : at[1], :n],
        work[at[1] : at[2], :m],
        work[at[2] : at[3], :m],
        work[at[3] : at[4], :mk],
        work[at[4] : at[5], :mk],
        work[row, :mk],
        work[row + 1, :n],
        work[row + 2, :m],
        work[row + 3, : 12 + m],
        work[at[6] : at[7], :n],
        work[row + 4, :6],
        work[at[7] : at[8], :m],
        work[at[8] : at[9], :m],
        work[row + 5, :6],
        work[at[9] : at[10], :6],
        work[row + 6, :6],
        work[at[10] : at[11], : 6 * k],
        work[row + 7, :6],
        work[at[11] : at[12], :3],
        work[at[12] : at[13], :3],
        work[row + 8, :n],
        work[row + 9, :m],
    )
