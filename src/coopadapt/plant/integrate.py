"""Fixed-step time integration of the closed chain, and projection back onto the grasps.

The state is (q, qdot) of all robots; the load pose and twist follow from robot 0 (see
:class:`coopadapt.model.system.CooperativeSystem`). Classical Runge-Kutta of order 4 integrates
it with the torque held; after each step the other robots are projected back onto their
grasps (a few Gauss-Newton steps on position, then a minimum-norm velocity correction), so the
grasp residual stays at round-off instead of drifting.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from coopadapt.kernels.closed_chain import grasp_errors, position_steps, velocity_steps
from coopadapt.kernels.geometry import frame_jacobians
from coopadapt.kernels.integrate import rk4_combine, rk4_point
from coopadapt.model.placements import FramePlacements
from coopadapt.model.system import SINGULAR_BOUND, CooperativeSystem, singular_jacobian_error

__all__ = ["rk4_step", "Rk4Scratch", "GraspProjector"]


#: ``accel_into(q, qdot, out, fresh)`` writes qdd (n,) into ``out[:n]``; ``fresh``: the state
#: is new (not the step's start, whose terms and factors the caller may share)
AccelerationInto = Callable[[np.ndarray, np.ndarray, np.ndarray, bool], None]


class Rk4Scratch:
    """The stage arrays of :func:`rk4_step` for n joints, reused from step to step.

    ``width``: the length of the rows ``accel_into`` writes (at least n: a backend may write
    more than qdd there, its wrenches after it).
    """

    def __init__(self, n: int, width: int):
        self.points = np.empty((3, 2, n))  # (q, qdot) of stages 2-4
        self.rates = np.empty((4, width))  # each stage's row; qdd first
        # views, made once (a view costs about 0.2 us to make)
        self.stage_points = tuple((q, qdot) for q, qdot in self.points)
        self.rows = tuple(self.rates)
        self.qdd = tuple(row[:n] for row in self.rates)

    def __reduce__(self):
        """Copies and pickles make their own arrays and views (a copied view aliases nothing)."""
        return (Rk4Scratch, (self.points.shape[2], self.rates.shape[1]))


def rk4_step(
    accel_into: AccelerationInto, q: np.ndarray, qdot: np.ndarray, h: float, scratch: Rk4Scratch
) -> np.ndarray:
    """One classical RK4 step of ``qdd = accel(q, qdot)`` over ``h`` seconds: ``[q; qdot]``, (2, n).

    The stages' states and accelerations live in ``scratch``; the result is a new array.
    """
    (q2, v2), (q3, v3), (q4, v4) = scratch.stage_points
    rows = scratch.rows
    k1v, k2v, k3v, k4v = scratch.qdd
    accel_into(q, qdot, rows[0], False)
    rk4_point(q, qdot, qdot, k1v, 0.5 * h, q2, v2)
    accel_into(q2, v2, rows[1], True)
    rk4_point(q, qdot, v2, k2v, 0.5 * h, q3, v3)
    accel_into(q3, v3, rows[2], True)
    rk4_point(q, qdot, v3, k3v, h, q4, v4)
    accel_into(q4, v4, rows[3], True)
    return rk4_combine(q, qdot, v2, v3, v4, k1v, k2v, k3v, k4v, h)


class GraspProjector:
    """Moves robots 1..k-1 back onto the grasps of the load pose that robot 0 defines.

    Position: Gauss-Newton steps ``dq = J^+ e`` until every task-row pose error is below
    ``tolerance`` (m and rad). Velocity: ``qdot_i += J_i^+ (T_i^T xdot - J_ei qdot_i)`` with
    xdot from robot 0. Both are minimum-norm corrections. The kinematics of all robots come
    from one Pinocchio pass on the stacked model; the arithmetic is compiled
    (:mod:`coopadapt.kernels.closed_chain`).
    """

    def __init__(self, system: CooperativeSystem, tolerance: float = 1e-13, max_iterations=5):
        self.system = system
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        stacked = system.stacked_model()
        self._model = stacked.model
        self._data = stacked.model.createData()
        self._frames = stacked.grasp_frame_ids
        self._supports = stacked.supports
        self._rows = np.array(system.task.rows, dtype=np.int64)
        self._starts = np.array([0] + [s.stop for s in system.slices], dtype=np.int64)
        self._jac6 = np.empty((6, system.nv))
        self._grasps = np.empty((system.n_robots, 4, 4))
        self._placements = FramePlacements(self._model, self._data, self._frames)
        self._load_to_grasp0 = system.transform_load_to_grasp0.homogeneous
        self._grasp_to_load = np.array([g.homogeneous for g in system.transform_grasp_to_load])
        #: the residual at the configuration :meth:`project` returned last (None if it ran
        #: out of iterations)
        self.last_residual: float | None = None

    def _kinematics(self, q: np.ndarray) -> None:
        """Grasp placements and world-aligned Jacobians of every robot at q."""
        model, data = self._model, self._data
        pin.computeJointJacobians(model, data, q)
        self._placements.update(self._grasps)
        frame_jacobians(data.J, self._supports, self._starts, self._grasps, self._jac6)

    def errors(self, q: np.ndarray) -> np.ndarray:
        """Task-row grasp pose errors ``[p_target - p; log(R_target R^T)]``, (k, m)."""
        self._kinematics(q)
        return grasp_errors(self._rows, self._grasps, self._load_to_grasp0, self._grasp_to_load)

    def residual(self, q: np.ndarray) -> float:
        """Largest grasp pose error (m and rad, task rows)."""
        return float(np.abs(self.errors(q)).max())

    def project(self, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The projected (q, qdot), as new arrays.

        Raises
        ------
        SingularJacobianError
            If a robot to move has a singular grasp Jacobian (assumption A4: its smallest
            singular value below ``SINGULAR_THRESHOLD``).
        """
        q = q.copy()
        for _ in range(self.max_iterations):
            errors = self.errors(q)
            dq, moved, ok = position_steps(
                self._rows, self._starts, self._jac6, errors, self.tolerance, SINGULAR_BOUND
            )
            if not ok:
                raise singular_jacobian_error(self.system, self._jac6)
            if not moved.any():
                self.last_residual = float(np.abs(errors).max())
                break
            q += dq
        else:
            self._kinematics(q)
            self.last_residual = None
        dqdot, ok = velocity_steps(
            self._rows,
            self._starts,
            qdot,
            self._jac6,
            self._grasps[0],
            self._load_to_grasp0,
            self.system.grasp_points,
            self.tolerance,
            SINGULAR_BOUND,
        )
        if not ok:
            raise singular_jacobian_error(self.system, self._jac6)
        return q, qdot + dqdot
