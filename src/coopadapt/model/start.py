"""A start configuration when none is given: inside the limits, away from singularities.

:func:`find_start` begins at the joints' mid-range (zero for unbounded joints, nudged by a
seeded 0.05 rad so that a symmetric singular posture is left), then at seeded random
configurations, and from each climbs the manipulability
``log det(J_e J_e^T)`` (task rows) by damped gradient steps, projected into the null space
of the reaching task when there is one:

* ``target`` (a grasp pose): the grasp frame must reach it exactly (inverse kinematics
  :func:`coopadapt.model.system.solve_grasp_ik` polishes the result);
* ``point`` (a world position): only the grasp point must reach it, the orientation is free;
* neither: the best-conditioned posture near mid-range.

The joints stay a margin inside their limits (so the joint-limit cost is finite), and the
result is accepted when the smallest singular value of J_e is at least
:data:`START_SIGMA` (ten times :data:`~coopadapt.model.system.SINGULAR_THRESHOLD`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coopadapt.errors import KinematicsError
from coopadapt.model.robot import Robot
from coopadapt.model.system import SINGULAR_THRESHOLD, pose_error_world, solve_grasp_ik

__all__ = ["Start", "find_start", "START_SIGMA", "NoStartError"]

START_SIGMA = 10.0 * SINGULAR_THRESHOLD
LIMIT_MARGIN = 0.05  # fraction of each bounded joint's range kept free at both ends
_REACH_TOLERANCE = 1e-9  # m (and rad): a target counts as reached below this
_MAX_STEP = 0.1  # rad or m per iteration
_ASCENT_RATE = 0.05
_FD_STEP = 1e-6
_EPSILON = 1e-8  # regularises log det at a singularity
_JITTER = 0.05  # rad or m: the mid-range start is moved this much (seeded) off symmetric points


class NoStartError(KinematicsError):
    """No configuration reaches the target with a well-conditioned Jacobian."""

    def __init__(self, robot: str, what: str, attempts: int):
        self.robot = robot
        self.attempts = attempts
        super().__init__(
            f"robot {robot!r}: no start found in {attempts} tries ({what}); move its base or "
            "the load's start pose, or give its initial_guess"
        )


@dataclass(frozen=True)
class Start:
    """A chosen start: joint positions, the conditioning there, and how it was found."""

    q: np.ndarray  # (n,) rad or m
    sigma_min: float  # smallest singular value of J_e (task rows) at q
    attempt: int  # 0: from (nudged) mid-range, i > 0: the i-th seeded random start
    grasp_position: np.ndarray  # (3,) world position of the grasp frame at q (m)


def _inner_limits(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = robot.lower_limits, robot.upper_limits
    bounded = robot.bounded
    span = np.where(bounded, hi - lo, 0.0)
    inner_lo = np.where(bounded, lo + LIMIT_MARGIN * span, -np.inf)
    inner_hi = np.where(bounded, hi - LIMIT_MARGIN * span, np.inf)
    return inner_lo, inner_hi


def _log_manipulability(robot: Robot, data: pin.Data, q: np.ndarray) -> float:
    """``log det(J_e J_e^T + eps I)``: smooth through singularities."""
    jac = robot.grasp_jacobian(data, q)
    return float(np.linalg.slogdet(jac @ jac.T + _EPSILON * np.eye(jac.shape[0]))[1])


def _manipulability_gradient(robot: Robot, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Central differences of log det(J_e J_e^T), (n,)."""
    grad = np.empty(robot.nv)
    for k in range(robot.nv):
        step = np.zeros(robot.nv)
        step[k] = _FD_STEP
        up = _log_manipulability(robot, data, q + step)
        down = _log_manipulability(robot, data, q - step)
        grad[k] = (up - down) / (2.0 * _FD_STEP)
    return grad


def _climb(robot, data, q, residual, iterations):
    """Damped reaching steps plus manipulability ascent in their null space."""
    lo, hi = _inner_limits(robot)
    q = np.clip(q, lo, hi)
    for _ in range(iterations):
        jac6 = pin.computeFrameJacobian(
            robot.model, data, q, robot.grasp_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        error, rows = residual(q)
        if rows:
            jac = jac6[list(rows)]  # (r, n)
            norm = np.linalg.norm(error)
            gram = jac @ jac.T + min(1e-2, norm**2 + 1e-8) * np.eye(len(rows))
            reach = jac.T @ np.linalg.solve(gram, error)
            null = np.eye(robot.nv) - np.linalg.pinv(jac) @ jac
        else:
            norm, reach, null = 0.0, np.zeros(robot.nv), np.eye(robot.nv)
        ascent = _ASCENT_RATE * null @ _manipulability_gradient(robot, data, q)
        step = reach + ascent
        size = np.linalg.norm(step)
        if size > _MAX_STEP:
            step *= _MAX_STEP / size
        if norm <= _REACH_TOLERANCE and np.linalg.norm(ascent) < 1e-5:
            break
        q = np.clip(q + step, lo, hi)
    return q


def find_start(
    robot: Robot,
    *,
    target: pin.SE3 | None = None,
    point: np.ndarray | None = None,
    seed: int = 0,
    attempts: int = 8,
    iterations: int = 150,
) -> Start:
    """A well-conditioned start configuration within the limits (see the module notes).

    Raises
    ------
    NoStartError
        If no try reaches the target with ``sigma_min >= START_SIGMA``.
    """
    data = robot.create_data()
    task_rows = robot.task.rows
    point_rows = tuple(r for r in task_rows if r < 3)
    if target is not None:

        def residual(q):
            return robot.task.select(pose_error_world(target, robot.grasp_pose(data, q))), task_rows

        what = "the grasp pose on the load is out of reach or singular"
    elif point is not None:
        goal = np.asarray(point, dtype=float)

        def residual(q):
            error = goal - robot.grasp_pose(data, q).translation
            return error[list(point_rows)], point_rows

        what = f"the load at {np.round(goal, 3).tolist()} m is out of reach"
    else:

        def residual(q):
            return np.zeros(0), ()

        what = "every posture tried is near a singularity"
    rng = np.random.default_rng(seed)
    lo, hi = _inner_limits(robot)
    sample_lo = np.where(np.isfinite(lo), lo, -np.pi)
    sample_hi = np.where(np.isfinite(hi), hi, np.pi)
    for attempt in range(attempts):
        if attempt == 0:  # mid-range, nudged off the symmetric (often singular) point
            q0 = robot.neutral() + _JITTER * rng.standard_normal(robot.nv)
        else:
            q0 = rng.uniform(sample_lo, sample_hi)
        q = _climb(robot, data, q0, residual, iterations)
        if target is not None:
            try:
                q = solve_grasp_ik(robot, data, target, q, singular_threshold=START_SIGMA)
            except KinematicsError:
                continue
        error, _ = residual(q)
        if error.size and np.linalg.norm(error) > 1e3 * _REACH_TOLERANCE:
            continue
        bounded = robot.bounded
        inside = (q > robot.lower_limits) & (q < robot.upper_limits)
        if not np.all(inside[bounded]):
            continue
        sigma = float(np.linalg.svd(robot.grasp_jacobian(data, q), compute_uv=False).min())
        if sigma >= START_SIGMA:
            position = robot.grasp_pose(data, q).translation.copy()
            return Start(q, sigma, attempt, position)
    raise NoStartError(robot.name, what, attempts)
