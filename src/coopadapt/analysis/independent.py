"""What the claims are judged on, recomputed in plain NumPy from the recorded truth.

The third boundary of the design: a claim must not be judged on a quantity the controller
computed for itself, or a bug in the controller grades its own homework. These functions
rebuild, from ``trajectory.h5`` alone (the load pose ``x``, the grasp placements, the plant's
own constraint wrenches ``F_e_true``, the recorded references and the run's conditions):

* the grasp matrix G and the internal wrenches ``F_I = (I - G^+ G) F_e`` (Eq. 44) with
  ``G^+`` from :func:`numpy.linalg.pinv`, the rotation from the quaternion by its formula;
* the desired internal wrenches ``F_Id``: the load-frame request rotated to world axes and
  projected the same way;
* the weighting ``w(t)`` and ``lambda(t)`` from its law (Eq. 36);
* the dissipation rate ``w^2 (s_r^T K_r s_r + s_o^T K_o s_o)`` of Eq. (58), with
  ``s_r = qdot - v_r`` and ``s_o = xdot - v_o`` from the recorded velocities and references,
  and the composite law's ``1/2 eps^T R eps`` from its recorded prediction errors;
* the first-order sampling budget of a run, the scale of what a zero-order hold and an
  explicit estimate update may add to V (:func:`sampling_budget`).

None of this imports the controller, the kernels or Pinocchio.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "rotation_from_quaternion",
    "grasp_matrix",
    "internal_wrenches",
    "desired_internal_wrenches",
    "weighting_law",
    "dissipation_rate",
    "prediction_dissipation_rate",
    "cumulative_integral",
    "sampling_budget",
]


def rotation_from_quaternion(quaternion: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of unit quaternions (N, 4) ``[x, y, z, w]``."""
    q = np.asarray(quaternion, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def grasp_matrix(rotation: np.ndarray, grasp_points: np.ndarray, rows) -> np.ndarray:
    """G (m, m k) at one load rotation: ``F_o = G F_e`` for wrenches about the grasp points.

    ``grasp_points`` (k, 3) in load axes, so ``r_i = R p_i``; block i is
    ``T_i = [[I, 0], [S(r_i), I]]`` restricted to the task ``rows``.
    """
    rows = list(rows)
    blocks = []
    for p in np.asarray(grasp_points, dtype=float):
        r = rotation @ p
        t6 = np.eye(6)
        t6[3:, :3] = [[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]]
        blocks.append(t6[np.ix_(rows, rows)])
    return np.hstack(blocks)


def _task_columns(rows, k: int) -> np.ndarray:
    return np.concatenate([6 * i + np.asarray(list(rows)) for i in range(k)])


def internal_wrenches(
    wrenches6: np.ndarray, pose: np.ndarray, grasp_points: np.ndarray, rows
) -> np.ndarray:
    """``F_I = (I - G^+ G) F_e`` per sample, (N, 6 k), zero outside the task rows.

    ``wrenches6`` (N, 6 k): the grasp wrenches embedded six rows a grasp (as recorded);
    ``pose`` (N, 7): the load pose ``[p, quaternion x, y, z, w]``.
    """
    wrenches6 = np.asarray(wrenches6, dtype=float)
    k = wrenches6.shape[1] // 6
    cols = _task_columns(rows, k)
    rotations = rotation_from_quaternion(np.asarray(pose)[:, 3:])
    out = np.zeros_like(wrenches6)
    for j, rotation in enumerate(rotations):
        g = grasp_matrix(rotation, grasp_points, rows)
        f = wrenches6[j, cols]
        out[j, cols] = f - np.linalg.pinv(g) @ (g @ f)
    return out


def desired_internal_wrenches(
    requested_load_axes: np.ndarray, pose: np.ndarray, grasp_points: np.ndarray, rows
) -> np.ndarray:
    """``F_Id`` per sample, (N, 6 k), from the requested wrenches (task rows, load axes).

    ``requested_load_axes`` (m k,): ``[f; eta]`` per grasp; each is rotated to world axes
    and the whole projected onto the null space of G.
    """
    rows = list(rows)
    m = len(rows)
    requested = np.asarray(requested_load_axes, dtype=float).reshape(-1, m)
    k = requested.shape[0]
    full = np.zeros((k, 6))
    full[:, rows] = requested
    rotations = rotation_from_quaternion(np.asarray(pose)[:, 3:])
    world = np.zeros((len(rotations), 6 * k))
    for j, rotation in enumerate(rotations):
        for i in range(k):
            world[j, 6 * i : 6 * i + 3] = rotation @ full[i, :3]
            world[j, 6 * i + 3 : 6 * i + 6] = rotation @ full[i, 3:]
    return internal_wrenches(world, pose, grasp_points, rows)


def weighting_law(
    t: np.ndarray, kind: str, rate: float, w_max: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(w(t), lambda(t))`` of Eq. (36): exponential, constant or capped (see the docs)."""
    t = np.asarray(t, dtype=float)
    if kind == "constant":
        return np.ones_like(t), np.zeros_like(t)
    exponent = rate * t
    w = np.exp(np.minimum(exponent, 709.0))
    lam = np.full_like(t, rate)
    if kind == "capped":
        capped = exponent >= np.log(w_max)
        w = np.where(capped, w_max, w)
        lam = np.where(capped, 0.0, lam)
    return w, lam


def dissipation_rate(
    w: np.ndarray, s_r: np.ndarray, s_o: np.ndarray, k_r: np.ndarray, k_o: np.ndarray
) -> np.ndarray:
    """``rho_r^T K_r rho_r + rho_o^T K_o rho_o`` with ``rho = w s``, per sample (W)."""
    w = np.asarray(w, dtype=float)
    return w**2 * (
        np.sum(np.asarray(s_r) ** 2 * np.asarray(k_r), axis=1)
        + np.sum(np.asarray(s_o) ** 2 * np.asarray(k_o), axis=1)
    )


def prediction_dissipation_rate(eps: np.ndarray, weights) -> np.ndarray:
    """The composite law's ``1/2 eps^T R eps`` per sample (W), R the diagonal ``weights``."""
    return 0.5 * np.sum(np.asarray(eps) ** 2 * np.asarray(weights, dtype=float), axis=1)


def cumulative_integral(t: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """The trapezoidal integral of ``rate`` from ``t[0]`` to each ``t`` (J from W)."""
    t, rate = np.asarray(t, dtype=float), np.asarray(rate, dtype=float)
    steps = 0.5 * np.diff(t) * (rate[1:] + rate[:-1])
    return np.concatenate([[0.0], np.cumsum(steps)])


def sampling_budget(
    w: np.ndarray,
    s_r: np.ndarray,
    tau: np.ndarray,
    estimates: tuple[np.ndarray, ...],
    weights: tuple[np.ndarray, ...],
) -> float:
    """The run's first-order sampling budget (J): what the sampled loop may add to V.

    The continuous-time proof of Theorem 1 assumes the torque of each instant; the loop
    holds ``tau_k`` over a period, so V's rate differs by ``w^2 s_r^T (tau_k - tau(t))``,
    about ``1/2 w_k^2 |s_r,k^T (tau_k+1 - tau_k)|`` over period k; the explicit update of the
    estimates adds ``1/2 dPhat^T Gamma dPhat`` per period. Both sums are first order in the
    period. ``estimates`` (N, p_j) and ``weights`` (Gamma diagonals, p_j) per parameter group.
    """
    w, s_r, tau = np.asarray(w), np.asarray(s_r), np.asarray(tau)
    hold = 0.5 * np.sum(w[:-1] ** 2 * np.abs(np.sum(s_r[:-1] * np.diff(tau, axis=0), axis=1)))
    update = sum(
        0.5 * float(np.sum(np.asarray(g) * np.diff(np.asarray(p), axis=0) ** 2))
        for p, g in zip(estimates, weights, strict=True)
    )
    return float(hold + update)
