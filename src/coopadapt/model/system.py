"""CooperativeSystem: k robots rigidly grasping one load frame, and the initial grasp closure.

The system is geometry only: the robots, where each grasp frame sits on the load
(``transform_grasp_to_load``: the placement of grasp frame i in the load frame) and the task
space. It knows no load inertia, so the plant and the controller can share it. Robot 0
defines the load pose: ``X_load = X_grasp_0 * transform_grasp_to_load[0]^-1``; the other grasps
close onto it (assumption A1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coopadapt.errors import (
    ModelError,
    ShapeError,
    SingularJacobianError,
    UnreachablePoseError,
)
from coopadapt.model.grasp import grasp_matrix_from_offsets
from coopadapt.model.robot import Robot
from coopadapt.model.task import TaskSpace
from coopadapt.spatial import cross

__all__ = [
    "CooperativeSystem",
    "check_redundancy",
    "StackedModel",
    "pose_error_world",
    "solve_grasp_ik",
    "singular_jacobian_error",
]

CLOSURE_TOLERANCE = 1e-12  # m and rad
SINGULAR_THRESHOLD = 1e-3  # smallest singular value of J_e below which A4 is taken to fail
SINGULAR_BOUND = SINGULAR_THRESHOLD**2  # the same on the eigenvalues of J_e J_e^T (kernels)


def check_redundancy(robot: Robot) -> int:
    """The degree of redundancy ``n_i - m`` of a robot for its task; refuse it when negative.

    Raises
    ------
    ModelError
        If some joint does not move the grasp frame (another branch of a tree: it would
        count as redundancy it is not), or if the robot has fewer joints than task rows: its
        grasp Jacobian cannot have full row rank (assumption A4), so it cannot follow the
        load.
    """
    idle = robot.idle_joints()
    if idle:
        raise ModelError(
            f"robot {robot.name!r}: joints {idle[:6]}{' ...' if len(idle) > 6 else ''} do not "
            f"move its grasp frame {robot.grasp_frame!r}; lock them (locked_joints) or name a "
            "chain (root and tip frames) that ends at the grasp"
        )
    task = robot.task
    spare = robot.nv - task.dim
    if spare < 0:
        raise ModelError(
            f"robot {robot.name!r} has {robot.nv} joints, fewer than the {task.dim} rows of the "
            f"{task.name} task, so its grasp cannot follow every motion of the load "
            f"(assumption A4); use an arm with at least {task.dim} joints (unlock joints, "
            "or for a planar arm give more lengths)"
        )
    return spare


def pose_error_world(target: pin.SE3, current: pin.SE3) -> np.ndarray:
    """``[p_target - p; log(R_target R^T)]`` in world axes (m, rad), (6,)."""
    return np.concatenate(
        [target.translation - current.translation, pin.log3(target.rotation @ current.rotation.T)]
    )


def singular_jacobian_error(system: CooperativeSystem, jac6: np.ndarray) -> SingularJacobianError:
    """The error naming the robot whose grasp Jacobian (task rows) is closest to singular.

    ``jac6`` holds every robot's world-aligned grasp Jacobian, six rows, its own columns.
    """
    task_rows = jac6[list(system.task.rows)]
    return SingularJacobianError.worst_of(
        [r.name for r in system.robots],
        [task_rows[:, s] for s in system.slices],
        SINGULAR_THRESHOLD,
    )


def solve_grasp_ik(
    robot: Robot,
    data: pin.Data,
    target: pin.SE3,
    q_guess: np.ndarray,
    *,
    tolerance: float = CLOSURE_TOLERANCE,
    max_iterations: int = 200,
    singular_threshold: float = SINGULAR_THRESHOLD,
) -> np.ndarray:
    """Joint positions that put the grasp frame at ``target`` (task rows), within the limits.

    Damped Gauss-Newton from ``q_guess`` with a backtracking line search, clipped to the joint
    limits; the minimum-norm step keeps the solution close to the guess along the
    self-motion manifold.

    Raises
    ------
    UnreachablePoseError
        If the residual stays above ``tolerance`` (assumption A2).
    SingularJacobianError
        If the grasp Jacobian is rank deficient at the solution (assumption A4).
    """
    lo, hi = robot.lower_limits, robot.upper_limits
    q = np.clip(np.asarray(q_guess, dtype=float), lo, hi)

    def residual(qq):
        return robot.task.select(pose_error_world(target, robot.grasp_pose(data, qq)))

    err = residual(q)
    norm = np.linalg.norm(err)
    for _ in range(max_iterations):
        if norm <= tolerance:
            break
        jac = robot.grasp_jacobian(data, q)  # (m, n)
        damping = min(1e-2, norm**2)
        step = jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(jac.shape[0]), err)
        alpha, improved = 1.0, False
        while alpha > 1e-6:
            trial = np.clip(q + alpha * step, lo, hi)
            trial_err = residual(trial)
            trial_norm = np.linalg.norm(trial_err)
            if trial_norm < norm:
                q, err, norm, improved = trial, trial_err, trial_norm, True
                break
            alpha *= 0.5
        if not improved:
            break
    if norm > tolerance:
        raise UnreachablePoseError(robot.name, norm, tolerance)
    sigma_min = np.linalg.svd(robot.grasp_jacobian(data, q), compute_uv=False).min()
    if sigma_min < singular_threshold:
        raise SingularJacobianError(robot.name, sigma_min, singular_threshold)
    return q


@dataclass(frozen=True, eq=False)
class StackedModel:
    """The robots of a system side by side in one Pinocchio model (joint order = stacked q).

    Joint and frame names carry a prefix ``r<i>_`` so that they stay unique (each robot's
    own frame names are unique already, see :mod:`coopadapt.model.frames`). ``weightless``
    is the same model without gravity (for the polarised regressor, see
    :meth:`coopadapt.model.robot.Robot.polarised_regressor`).
    """

    model: pin.Model
    weightless: pin.Model
    grasp_frame_ids: tuple[int, ...]
    supports: np.ndarray  # (n,) bool: whether joint column c moves its robot's grasp frame

    @classmethod
    def of(cls, robots: Sequence[Robot]) -> StackedModel:
        """Append the robots' models (each attached to the world) in order."""
        model = _prefixed(robots[0].model, "r0_")
        for i, robot in enumerate(robots[1:], start=1):
            model = pin.appendModel(model, _prefixed(robot.model, f"r{i}_"), 0, pin.SE3.Identity())
        model.gravity = robots[0].model.gravity
        frames = tuple(
            model.getFrameId(f"r{i}_" + r.model.frames[r.grasp_frame_id].name)
            for i, r in enumerate(robots)
        )
        weightless = pin.Model(model)
        weightless.gravity = pin.Motion.Zero()
        supports = np.zeros(model.nv, dtype=bool)
        for frame in frames:
            for joint in model.supports[model.frames[frame].parentJoint][1:]:
                start = model.idx_vs[joint]
                supports[start : start + model.nvs[joint]] = True
        return cls(model, weightless, frames, supports)


def _prefixed(model: pin.Model, prefix: str) -> pin.Model:
    out = pin.Model(model)
    for joint in range(1, out.njoints):
        out.names[joint] = prefix + out.names[joint]
    for index in range(1, len(out.frames)):
        frame = out.frames[index]
        frame.name = prefix + frame.name
        out.frames[index] = frame
    return out


@dataclass(frozen=True, eq=False)
class CooperativeSystem:
    """k robots, where each grasps the load, and the shared task space.

    Attributes
    ----------
    robots : tuple of Robot
        The arms; all share one task space and one gravity.
    transform_grasp_to_load : tuple of pinocchio.SE3
        Placement of each robot's grasp frame in the load frame (``loadMgrasp``).
    """

    robots: tuple[Robot, ...]
    transform_grasp_to_load: tuple[pin.SE3, ...]

    def __post_init__(self):
        robots = tuple(self.robots)
        grasps = tuple(self.transform_grasp_to_load)
        if not robots:
            raise ModelError("a cooperative system needs at least one robot")
        if len(grasps) != len(robots):
            raise ShapeError("transform_grasp_to_load", (len(robots),), (len(grasps),))
        tasks = {r.task.name for r in robots}
        if len(tasks) != 1:
            raise ModelError(f"all robots must share one task space, got {sorted(tasks)}")
        for robot in robots:
            check_redundancy(robot)
        gravities = np.array([r.gravity for r in robots])
        if np.ptp(gravities, axis=0).max() > 0.0:
            raise ModelError("all robots must share one gravity vector")
        object.__setattr__(self, "robots", robots)
        object.__setattr__(self, "transform_grasp_to_load", grasps)
        offsets = np.cumsum([0] + [r.nv for r in robots])
        object.__setattr__(
            self,
            "_slices",
            tuple(slice(a, b) for a, b in zip(offsets[:-1], offsets[1:], strict=True)),
        )
        # constants of the hot path
        object.__setattr__(self, "_gravity", robots[0].gravity)
        object.__setattr__(self, "transform_load_to_grasp0", grasps[0].inverse())
        #: the grasp points in load axes, (3, k) (m)
        object.__setattr__(self, "grasp_points", np.array([g.translation for g in grasps]).T)
        rows = robots[0].task.rows
        columns = np.array([6 * i + r for i in range(len(robots)) for r in rows])
        object.__setattr__(self, "task_columns", columns)

    @classmethod
    def from_configuration(
        cls, robots: Sequence[Robot], q: np.ndarray, load_pose: pin.SE3
    ) -> CooperativeSystem:
        """The system whose grasps are where the robots' grasp frames are at ``q``."""
        robots = tuple(robots)
        probe = cls(robots, tuple(pin.SE3.Identity() for _ in robots))
        datas = probe.create_data()
        grasps = tuple(
            load_pose.actInv(r.grasp_pose(d, q[s]))
            for r, d, s in zip(robots, datas, probe.slices, strict=True)
        )
        return cls(robots, grasps)

    # -- all robots as one model ----------------------------------------------------------
    def stacked_model(self) -> StackedModel:
        """All robots in one Pinocchio model, built once and cached (see :class:`StackedModel`).

        Independent subtrees of one model give block-diagonal D, regressors and Jacobian
        rows in a single Pinocchio pass for all robots, where a pass per robot would cost
        the interpreter overhead k times.
        """
        cached = self.__dict__.get("_stacked")
        if cached is None:
            cached = StackedModel.of(self.robots)
            object.__setattr__(self, "_stacked", cached)
        return cached

    # -- sizes --------------------------------------------------------------------------
    @property
    def task(self) -> TaskSpace:
        """The shared task space."""
        return self.robots[0].task

    @property
    def n_robots(self) -> int:
        """Number of robots k."""
        return len(self.robots)

    @property
    def nv(self) -> int:
        """Total number of joints, the sum of the n_i."""
        return self._slices[-1].stop

    @property
    def slices(self) -> tuple[slice, ...]:
        """Slice of each robot's joints in the stacked q."""
        return self._slices

    @property
    def gravity(self) -> np.ndarray:
        """World gravity (m/s^2)."""
        return self._gravity

    def create_data(self) -> tuple[pin.Data, ...]:
        """One Pinocchio data per robot."""
        return tuple(r.create_data() for r in self.robots)

    # -- load frame from robot 0 -----------------------------------------------------------
    def load_pose(self, datas, q: np.ndarray) -> pin.SE3:
        """World pose of the load frame, from robot 0's grasp pose."""
        robot = self.robots[0]
        return robot.grasp_pose(datas[0], q[self._slices[0]]) * self.transform_load_to_grasp0

    def grasp_offsets(self, load_rotation: np.ndarray) -> np.ndarray:
        """r_i: from the load frame origin to each grasp point, world axes (m), (k, 3)."""
        return (load_rotation @ self.grasp_points).T

    def grasp_matrix(self, load_rotation: np.ndarray) -> np.ndarray:
        """G of Eq. (8) at the given load orientation, (m, m k)."""
        return grasp_matrix_from_offsets(
            self.grasp_offsets(load_rotation), self.task, self.task_columns
        )

    @staticmethod
    def load_twist_from_grasp(grasp_twist: np.ndarray, offset: np.ndarray) -> np.ndarray:
        """``T^-T``: the load-origin twist from a grasp-point twist (6-D, world axes)."""
        w = grasp_twist[3:]
        return np.concatenate([grasp_twist[:3] - cross(w, offset), w])

    def load_twist(self, datas, q: np.ndarray, qdot: np.ndarray, load_rotation) -> np.ndarray:
        """Load twist (task rows) from robot 0's grasp velocity: ``T_0^-T J_e0 qdot_0``."""
        s = self._slices[0]
        robot = self.robots[0]
        full = pin.computeFrameJacobian(
            robot.model,
            datas[0],
            q[s],
            robot.grasp_frame_id,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )
        twist = self.load_twist_from_grasp(full @ qdot[s], load_rotation @ self.grasp_points[:, 0])
        return self.task.select(twist)

    def grasp_targets(self, load_pose: pin.SE3) -> list[pin.SE3]:
        """Where each grasp frame must be for the load to be at ``load_pose``."""
        return [load_pose * g for g in self.transform_grasp_to_load]

    def closure_residual(self, datas, q: np.ndarray) -> float:
        """Largest grasp pose error (task rows, m and rad) against robot 0's load pose."""
        targets = self.grasp_targets(self.load_pose(datas, q))
        return max(
            float(np.abs(r.task.select(pose_error_world(t, r.grasp_pose(d, q[s])))).max())
            for r, d, s, t in zip(self.robots, datas, self._slices, targets, strict=True)
        )

    def close(self, load_pose: pin.SE3, q_guess: np.ndarray, **ik_options) -> np.ndarray:
        """Solve every robot's inverse kinematics so that all grasps close on ``load_pose``."""
        q_guess = np.asarray(q_guess, dtype=float)
        if q_guess.shape != (self.nv,):
            raise ShapeError("initial joint guess", (self.nv,), q_guess.shape)
        datas = self.create_data()
        targets = self.grasp_targets(load_pose)
        return np.concatenate(
            [
                solve_grasp_ik(r, d, t, q_guess[s], **ik_options)
                for r, d, s, t in zip(self.robots, datas, self._slices, targets, strict=True)
            ]
        )
