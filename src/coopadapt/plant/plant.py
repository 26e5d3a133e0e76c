"""Plant: the true closed-chain system (true robot and load parameters) stepped in time.

The plant is the only place that knows the true parameters. A controller sees it through
:meth:`Plant.measure` (see :mod:`coopadapt.plant.sensors`) and acts on it through the joint
torques, held constant over each control period (zero-order hold) while :meth:`Plant.advance`
takes fixed RK4 steps.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coopadapt.errors import DivergenceError, NonFiniteError, ParameterError, ShapeError
from coopadapt.kernels.linalg import max_abs
from coopadapt.model.grasp import grasp_transform
from coopadapt.model.load import RigidLoad
from coopadapt.model.system import CooperativeSystem
from coopadapt.plant.constrained import ConstrainedChain
from coopadapt.plant.dynamics import (
    ClosedChainAccelerations,
    closed_chain_terms,
    inverse_dynamics,
)
from coopadapt.plant.faults import PlantFaults
from coopadapt.plant.integrate import GraspProjector, Rk4Scratch, rk4_step
from coopadapt.plant.kkt import KktChain

__all__ = ["Plant", "PlantState", "BACKENDS"]

BACKENDS = ("auto", "kkt", "pinocchio")


class PlantState(NamedTuple):
    """Time (s), joint positions q (rad or m) and velocities qdot of all robots, stacked."""

    t: float
    q: np.ndarray
    qdot: np.ndarray


class Plant:
    """The true system: a :class:`CooperativeSystem` holding a :class:`RigidLoad`.

    Parameters
    ----------
    system : CooperativeSystem
        Robots (with their true inertial parameters) and grasp placements.
    load : RigidLoad
        The true load.
    step : float
        Integrator step (s); :meth:`advance` splits each interval into steps of at most this.
    project : bool
        Project onto the grasps after each step (on by default).
    backend : str
        ``"kkt"`` (the compiled KKT solve of :mod:`coopadapt.plant.kkt`, every task space),
        ``"pinocchio"`` (``constraintDynamics``, :mod:`coopadapt.plant.constrained`, spatial
        tasks only) or ``"auto"`` (kkt, the faster). Both give the same dynamics (tested).
    """

    def __init__(
        self,
        system: CooperativeSystem,
        load: RigidLoad,
        *,
        step: float = 1e-3,
        project: bool = True,
        backend: str = "auto",
        faults: PlantFaults | None = None,
    ):
        if not step > 0.0:
            raise ParameterError("plant step", step, "a positive number of seconds")
        if backend not in BACKENDS:
            raise ParameterError("plant backend", backend, f"one of {list(BACKENDS)}")
        self.system = system
        self.load = load
        self.step_size = float(step)
        self._torque_shape = (system.nv,)
        self.project = project
        self._datas = system.create_data()
        if backend == "auto":
            backend = "kkt"
        self.backend = backend
        self._chain = self._make_chain(load)
        self._rk4 = Rk4Scratch(system.nv, self._chain.out_size)
        self.faults = PlantFaults() if faults is None else faults
        self._projector = GraspProjector(system)
        self._stacked = system.stacked_model()
        self._stacked_data = self._stacked.model.createData()
        self._observed: tuple | None = None  # (state, p, R, twist, F_e) of the last observe
        self._residual: tuple[bytes, float] | None = None  # (q, residual) of the last check
        #: the true robot parameters, stacked (the robots are immutable)
        self.robot_parameters = np.concatenate([r.parameters for r in system.robots])

    def set_load(self, load: RigidLoad) -> None:
        """Replace the load (a payload change); the grasps and the state stay as they are."""
        self.load = load
        self._chain = self._make_chain(load)

    def _make_chain(self, load: RigidLoad):
        if self.backend == "pinocchio":
            return ConstrainedChain(self.system, load)
        return KktChain(self.system, load)

    # -- states ---------------------------------------------------------------------------
    def initial_state(
        self,
        load_pose: pin.SE3,
        q_guess: np.ndarray,
        load_twist: np.ndarray | None = None,
        t: float = 0.0,
    ) -> PlantState:
        """Close every grasp on ``load_pose`` and give the joints the velocity of ``load_twist``.

        Each robot takes the minimum-norm joint velocity that moves its grasp with the load:
        ``qdot_i = J_ei^+ T_i^T xdot`` (no self-motion).
        """
        q = self.system.close(load_pose, q_guess)
        m = self.system.task.dim
        twist = np.zeros(m) if load_twist is None else np.asarray(load_twist, dtype=float)
        if twist.shape != (m,):
            raise ShapeError("initial load twist", (m,), twist.shape)
        offsets = self.system.grasp_offsets(load_pose.rotation)
        qdot = np.zeros(self.system.nv)
        for robot, data, s, r in zip(
            self.system.robots, self._datas, self.system.slices, offsets, strict=True
        ):
            jac = robot.grasp_jacobian(data, q[s])
            qdot[s] = np.linalg.lstsq(
                jac, grasp_transform(r, self.system.task).T @ twist, rcond=None
            )[0]
        return PlantState(t, q, qdot)

    # -- dynamics -------------------------------------------------------------------------
    def terms(self, state: PlantState):
        """The closed-chain terms at a state (see :func:`closed_chain_terms`)."""
        return closed_chain_terms(self.system, self.load, self._datas, state.q, state.qdot)

    def accelerations(self, state: PlantState, tau: np.ndarray) -> ClosedChainAccelerations:
        """qdd, xdd and the grasp wrenches F_e at a state under the commanded ``tau``.

        The faults act: the torque is clipped to the limits, friction and the external
        load wrench are added.
        """
        tau = self._applied_torque(tau)
        return ClosedChainAccelerations(
            *self._solve(state.q, state.qdot, tau, self.faults.wrench(state.t))
        )

    def observe(self, state: PlantState, tau: np.ndarray):
        """``(load pose, load twist, F_e)`` at a state under the commanded ``tau``.

        What the sensors see, from one solve where the backend allows it.
        """
        position, rotation, twist, wrenches = self.observe_arrays(state, tau)
        return pin.SE3(rotation, position), twist, wrenches

    def observe_arrays(self, state: PlantState, tau: np.ndarray):
        """:meth:`observe` with the pose as ``(position (3,), rotation (3, 3))`` arrays.

        Returns ``(position, rotation, twist, F_e)``, new arrays at each call, which the plant
        also keeps for :meth:`load_pose`, :meth:`load_rotation` and :meth:`load_twist` at
        this state: treat them as read-only. The faults act as in :meth:`accelerations`.
        """
        tau = self._joint_torque(self._applied_torque(tau), state.qdot)
        observed = self._chain.observe(state.q, state.qdot, tau, self.faults.wrench(state.t))
        self._observed = (state, *observed)
        return observed

    def _applied_torque(self, tau: np.ndarray) -> np.ndarray:
        """The command checked (shape, finiteness) and clipped to the torque limits."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != self._torque_shape:
            raise ShapeError("joint torques", self._torque_shape, tau.shape)
        return self.faults.applied_torque(tau)

    def _joint_torque(self, applied: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """The torque acting on the joints: the ``applied`` one plus friction, if any."""
        if self.faults.has_friction:
            return applied + self.faults.friction_torque(qdot)
        return applied

    def _solve(self, q, qdot, tau, wrench, full: bool = True, fresh: bool = False):
        """The backend's ``(qdd, xdd, F_e)`` under the applied ``tau`` (friction added)."""
        return self._chain.solve(q, qdot, self._joint_torque(tau, qdot), wrench, full, fresh)

    def holding_torques(
        self,
        state: PlantState,
        internal_wrench: np.ndarray,
        qdd: np.ndarray | None = None,
        load_acceleration: np.ndarray | None = None,
    ) -> np.ndarray:
        """Constrained inverse dynamics: torques giving (qdd, xdd) (zero by default) and F_I."""
        m = self.system.task.dim
        qdd = np.zeros(self.system.nv) if qdd is None else qdd
        xdd = np.zeros(m) if load_acceleration is None else load_acceleration
        return inverse_dynamics(self.terms(state), qdd, xdd, internal_wrench)

    def step(self, state: PlantState, tau: np.ndarray, h: float) -> PlantState:
        """One RK4 step of ``h`` seconds with ``tau`` held, then the grasp projection."""
        return self._step(state, self._applied_torque(tau), h)

    def _step(self, state: PlantState, tau: np.ndarray, h: float) -> PlantState:
        """:meth:`step` under the torque the actuators deliver (``_applied_torque``'s)."""
        wrench = self.faults.wrench(state.t + 0.5 * h)  # held over the step
        try:
            end = None
            if self.backend == "kkt" and not self.faults.has_friction:  # the inner stages compiled
                end = self._chain.rk4_step(state.q, state.qdot, tau, wrench, h, self._rk4)
            if end is None:  # not covered, or a stage failed: the stages again, to say why
                end = self._stage_by_stage(state, tau, wrench, h)
        except NonFiniteError as err:
            raise DivergenceError(state.t + h, "the joint state became non-finite") from err
        q, qdot = end[0], end[1]  # views; unpacking an array costs 1 us more
        if self.project:
            q, qdot = self._project(q, qdot)
        return PlantState(state.t + h, q, qdot)

    def _stage_by_stage(self, state: PlantState, tau: np.ndarray, wrench, h: float) -> np.ndarray:
        """:func:`rk4_step` over the backend's solves, one Python call a stage: ``[q; qdot]``."""
        solve_into, joint_torque = self._chain.solve_into, self._joint_torque

        def accel_into(q, qdot, out, fresh):  # the first stage may share the check's pass
            solve_into(q, qdot, joint_torque(tau, qdot), wrench, out, fresh)

        end = rk4_step(accel_into, state.q, state.qdot, h, self._rk4)  # (2, n)
        if not math.isfinite(max_abs(end)):  # the compiled step checks its own
            raise DivergenceError(state.t + h, "the joint state became non-finite")
        return end

    def _project(self, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The grasp projection, where a grasp error exceeds its tolerance.

        With the KKT backend the check's terms serve the next solve at this state.
        """
        if self.backend == "kkt":
            pose_error, mismatch = self._chain.closure(q, qdot)
            tolerance = self._projector.tolerance
            if pose_error <= tolerance and mismatch <= tolerance:
                self._residual = (q.tobytes(), pose_error)
                return q, qdot
        q, qdot = self._projector.project(q, qdot)
        residual = self._projector.last_residual  # None if it ran out of iterations
        self._residual = None if residual is None else (q.tobytes(), residual)
        return q, qdot

    def advance(self, state: PlantState, tau: np.ndarray, duration: float) -> PlantState:
        """Hold ``tau`` for ``duration`` seconds in equal steps of at most the plant step.

        The steps check the torque's shape; a non-finite torque is a divergence here.
        """
        tau = np.asarray(tau, dtype=float)
        if not math.isfinite(max_abs(tau)):  # before the limits, which would clip an inf
            raise DivergenceError(state.t, "the commanded torques are non-finite")
        tau = self._applied_torque(tau)  # once: the limits do not change within the steps
        n_steps = max(1, math.ceil(duration / self.step_size - 1e-9))
        h = duration / n_steps
        for _ in range(n_steps):
            state = self._step(state, tau, h)
        return state

    def replay(self, state: PlantState, torques: np.ndarray, period: float) -> list[PlantState]:
        """The states at the ends of ``len(torques)`` periods of ``period`` s, ``state`` first.

        ``torques`` (N, n): the command held over each period, as the loop sends them. The
        same states, bit for bit, as :meth:`advance` period by period (its steps of at most the
        plant step, its torque limits and grasp projections), with the steps run in one
        compiled call (:meth:`KktChain.rk4_replay`) where the backend allows it: the KKT
        backend over the compiled recursions, no friction, no varying external wrench. The
        grasp projection and a failed step (rerun by :meth:`advance`'s path, which raises what
        failed) return to Python; elsewhere every period goes through :meth:`advance`. This is
        how a logged run is replayed open loop (the work-precision bench, as MuJoCo's
        ``rollout`` replays its own). The states' arrays are views into one array: treat
        them as read-only.
        """
        torques = np.asarray(torques, dtype=float)
        n = self.system.nv
        if torques.ndim != 2 or torques.shape[1] != n:
            raise ShapeError("torque sequence", f"(N, {n})", torques.shape)
        count = len(torques)
        compiled = (
            self.backend == "kkt"
            and not self.faults.has_friction
            and (not self.faults.has_wrench or self.faults.external_frequency == 0.0)
            and count > 0
            and math.isfinite(max_abs(torques))  # else advance says where it diverged
        )
        result = None
        if compiled:
            divisions = max(1, math.ceil(period / self.step_size - 1e-9))
            h = period / divisions
            applied = np.ascontiguousarray(self.faults.applied_torque(torques))  # the limits
            ends = np.empty((count + 1, 2, n))  # (N + 1, 2, n): [q; qdot] at the periods' ends
            ends[0, 0], ends[0, 1] = state.q, state.qdot
            current = ends[0].copy()
            tolerance = self._projector.tolerance if self.project else math.inf
            wrench = self.faults.wrench(state.t)  # None, or constant
            result = self._chain.rk4_replay(current, applied, divisions, h, wrench, tolerance,
                                            0, ends, self._rk4)  # fmt: skip
        if result is None:  # not covered: period by period
            states = [state]
            for tau in torques:
                states.append(self.advance(states[-1], tau, period))
            return states
        times = [state.t]  # accumulated step by step, as advance's steps do
        t = state.t
        for _ in range(count):
            for _ in range(divisions):
                t = t + h
            times.append(t)
        step, status = result
        residual = None
        while status != 0:
            if status == -1 and not self.project:  # a NaN check, which advance leaves be
                q, qdot = current[0].copy(), current[1].copy()
            elif status == -1:  # the end of the step before ``step`` needs the projection
                q, qdot = self._projector.project(current[0], current[1])
                residual = self._projector.last_residual
            else:  # step ``step`` failed: its stages again, one by one, to say why
                start = times[step // divisions]
                for _ in range(step % divisions):
                    start = start + h
                end = self._step(PlantState(start, current[0].copy(), current[1].copy()),
                                 applied[step // divisions], h)  # fmt: skip
                q, qdot, step = end.q, end.qdot, step + 1
                residual = self.grasp_residual(end)
            current[0], current[1] = q, qdot
            if step % divisions == 0:
                ends[step // divisions] = current
            if step == count * divisions:
                break
            step, status = self._chain.rk4_replay(current, applied, divisions, h, wrench,
                                                  tolerance, step, ends, self._rk4)  # fmt: skip
            residual = None
        if self.project:  # the last step's residual, as advance's projection test keeps it
            if residual is None and status == 0:
                residual = self._chain.closure(current[0], current[1])[0]
            final_q = ends[count, 0]
            self._residual = None if residual is None else (final_q.tobytes(), residual)
        return [state] + [PlantState(times[j], ends[j, 0], ends[j, 1]) for j in range(1, count + 1)]

    # -- observables ----------------------------------------------------------------------
    def load_pose(self, state: PlantState) -> pin.SE3:
        """World pose of the load frame (that of the last :meth:`observe` if at this state)."""
        if self._observed is not None and self._observed[0] is state:
            return pin.SE3(self._observed[2], self._observed[1])
        return self.system.load_pose(self._datas, state.q)

    def load_rotation(self, state: PlantState) -> np.ndarray:
        """The load frame's orientation (3, 3), as :meth:`load_pose` gives it."""
        if self._observed is not None and self._observed[0] is state:
            return self._observed[2]
        return self.load_pose(state).rotation

    def constraint_wrenches(self, state: PlantState, tau: np.ndarray) -> np.ndarray:
        """The true grasp wrenches F_e (m k,) at a state under ``tau``, before any sensor.

        Those of the last :meth:`observe` if it was at this state (the sensors' sample),
        else a new closed-chain solve.
        """
        if self._observed is not None and self._observed[0] is state:
            return self._observed[4]
        return self.accelerations(state, tau).wrenches

    def load_twist(self, state: PlantState) -> np.ndarray:
        """Load twist ``[v; w]`` of the load frame origin, world axes, task rows."""
        if self._observed is not None and self._observed[0] is state:
            return self._observed[3]
        rotation = self.load_pose(state).rotation
        return self.system.load_twist(self._datas, state.q, state.qdot, rotation)

    def mass_matrix_upper(self, state: PlantState) -> np.ndarray:
        """The robots' true block-diagonal D(q), upper triangle filled (n, n).

        With the KKT backend a view into the plant's scratch data, overwritten by its next
        solve: read it at once, or copy it.
        """
        if self.backend == "kkt":  # the chain's pass at this state has D already
            return self._chain.mass_matrix_upper(state.q, state.qdot)
        return pin.crba(self._stacked.model, self._stacked_data, state.q)

    def grasp_residual(self, state: PlantState) -> float:
        """Largest grasp pose error (m and rad, task rows)."""
        if self._residual is not None and self._residual[0] == state.q.tobytes():
            return self._residual[1]
        return self._projector.residual(state.q)

    def energy(self, state: PlantState) -> float:
        """Total mechanical energy of robots and load (J)."""
        total = 0.0
        for robot, data, s in zip(self.system.robots, self._datas, self.system.slices, strict=True):
            total += robot.kinetic_energy(data, state.q[s], state.qdot[s])
            total += robot.potential_energy(data, state.q[s])
        pose = self.load_pose(state)
        twist6 = self.system.task.embed(self.load_twist(state))
        total += self.load.kinetic_energy(pose.rotation, twist6)
        total += self.load.potential_energy(pose.translation, pose.rotation, self.system.gravity)
        return total
