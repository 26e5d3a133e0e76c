"""The KKT backend: the stacked model's terms at a state, then one compiled closed-chain solve.

Each evaluation takes, on the robots' stacked model, what CRBA (in the WORLD convention,
which fills the joint Jacobians and placements as well) and the nonlinear effects leave:
block-diagonal D, C qdot + G, and the joints' velocities and bias accelerations. Where the
robots' joints are all of one velocity with a fixed axis (revolute, prismatic, helical:
every arm coopadapt loads), the compiled recursions of :mod:`coopadapt.kernels.rigid_body`
compute them, tested against Pinocchio's passes to round-off; for other joints Pinocchio's
``crba`` and ``nonLinearEffects`` do. They go to
:func:`coopadapt.kernels.kkt_factors.chain_factor`, which builds the grasp placements and
Jacobians, their drift ``Jdot_e qdot`` (from the grasp joints' motions: no Jacobian rates
pass, no frame calls) and the load's terms and factors of the KKT system of
:mod:`coopadapt.plant.dynamics` (its Schur complement); then
:func:`~coopadapt.kernels.kkt_factors.chain_resolve` solves it for a torque. It works for
every task space and gives what ``forward_dynamics`` gives (tested to round-off), as does
the ``constraintDynamics`` backend (:mod:`coopadapt.plant.constrained`) it is checked
against. Consecutive calls at one state (the grasp check, the sensors, RK4's first stage)
share one pass and the solves among them one factorisation; with the recursions, a whole RK4
step, with the pass and the grasp check at its end state, runs as one compiled call
(:meth:`KktChain.rk4_step`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coopadapt.errors import NonFiniteError
from coopadapt.kernels.geometry import frame_jacobians
from coopadapt.kernels.inner_stages import rk4_replay, rk4_step_checked
from coopadapt.kernels.kkt_factors import chain_closure, chain_resolve, chain_solve
from coopadapt.kernels.kkt_layout import pack_constants, pack_index, pose_row, work_shape
from coopadapt.kernels.rigid_body import pass_terms, terms_layout, terms_work
from coopadapt.model.load import RigidLoad
from coopadapt.model.placements import JointKinematics
from coopadapt.model.system import SINGULAR_BOUND, CooperativeSystem, singular_jacobian_error

__all__ = ["KktChain"]


def _symmetric_inverse(matrix: np.ndarray) -> np.ndarray:
    """The inverse of a symmetric positive definite matrix, symmetric to the last bit."""
    inverse = np.linalg.inv(matrix)
    return 0.5 * (inverse + inverse.T)


class KktChain:
    """The closed chain of a system holding a load, solved by the compiled KKT kernel."""

    def __init__(self, system: CooperativeSystem, load: RigidLoad):
        self.system = system
        self.load = load
        n, k, m = system.nv, system.n_robots, system.task.dim
        stacked = system.stacked_model()
        self._model = stacked.model
        self._data = stacked.model.createData()
        self._frames = stacked.grasp_frame_ids
        self._supports = stacked.supports
        self._rows = np.array(system.task.rows, dtype=np.int64)
        self._columns = np.asarray(system.task_columns, dtype=np.int64)
        self._starts = np.array([0] + [s.stop for s in system.slices], dtype=np.int64)
        self._load_to_grasp0 = system.transform_load_to_grasp0.homogeneous
        self._no_wrench = np.zeros(6)
        self._key = b""  # the (q, qdot) of the state's terms, as bytes
        self._grasps = np.empty((k, 4, 4))  # the grasp frames' world placements
        self._grasp_to_load = np.array([g.homogeneous for g in system.transform_grasp_to_load])
        cuts = np.cumsum([0, n, m, m * k]).tolist()
        # where qdd, xdd and F_e lie in the resolve's flat output
        self._cuts = tuple(slice(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True))
        #: the length of :meth:`solve_into`'s output
        self.out_size = cuts[-1]
        # the factors of the state in data (kernels/kkt_factors.py's layout)
        self._work = np.zeros(work_shape(n, m, k))
        self._factored = False
        self._checked = None  # (pose error, mismatch) of the pass in data, once checked
        self._check = np.zeros(2)  # where the compiled step writes its end state's check
        self._qdot = np.zeros(n)  # the qdot of the pass in data
        self._pose = self._work[pose_row(n, m, k), : 12 + m]
        # the pose's and the twist's views of it, made once: observe copies them
        self._pose_views = (self._pose[:3], self._pose[3:12].reshape(3, 3), self._pose[12:])
        # what the kernels need of the chain, packed once (few arguments a call)
        frames = [self._model.frames[f] for f in self._frames]
        self._index = pack_index(
            self._rows, self._columns, self._starts, self._supports,
            [f.parentJoint for f in frames],
        )  # fmt: skip
        placements_in_joints = [
            np.concatenate([f.placement.rotation.ravel(), f.placement.translation]) for f in frames
        ]
        self._constants = pack_constants(
            SINGULAR_BOUND,
            system.gravity,  # the stacked model's (robot 0's, which all robots share)
            self._load_to_grasp0,
            system.grasp_points,
            load.body_mass_matrix,
            load.parameters,
            placements_in_joints,
            _symmetric_inverse(load.body_mass_matrix),  # a spatial task's M^-1 = X (this) X^T
        )
        #: the recursions' fixed arguments (index, constants, gravity), or None where they
        #: do not cover the joints
        self._recursion = terms_layout(self._model)
        self._refresh = None
        self._stage_arrays = None  # RK4's inner stages' own arrays (:meth:`rk4_step`)
        self._replay_end = np.empty((2, n))  # :meth:`rk4_replay`'s step end
        if self._recursion is None:  # Pinocchio's passes, read in place where the layout allows
            joints = JointKinematics(self._model, self._data)
            self._refresh = None if joints.in_place else joints.refresh
            pass_terms_ = (self._data.M, self._data.nle, self._data.J, joints.placements,
                           joints.velocities, joints.bias_accelerations)  # fmt: skip
        else:  # the compiled recursions, into arrays of the chain's own
            index = self._recursion[0]
            pass_terms_ = self._pass_arrays()
            self._terms_work = terms_work(index)
            # RK4's inner stages solve in arrays apart from the state's, which keep the
            # start's terms and factors until the step has solved (the rerun stage by stage
            # that says why a stage failed starts from them); the update adds q and qdot
            # entry by entry, so only where the two have one size (no unbounded joints)
            if self._model.nq == self._model.nv:
                self._stage_arrays = (*self._pass_arrays(), np.empty_like(self._grasps),
                                      np.zeros_like(self._work), terms_work(index))  # fmt: skip
        # the state's arguments after qdot: D (whole), C qdot + G, the joints'
        # Jacobian columns (world axes), placements, velocities and bias accelerations, then
        # the grasp placements and the factors
        self._state_terms = (*pass_terms_, self._grasps, self._work)
        self._mass_upper, self._bias, self._joint_jacobians = pass_terms_[:3]

    def _pass_arrays(self) -> tuple:
        """Arrays for a pass's terms: D, C qdot + G, J, the joints' placements and motions."""
        n, count = self.system.nv, self._model.njoints
        return (np.zeros((n, n)), np.zeros(n), np.zeros((6, n)), np.zeros((count, 12)),
                np.zeros((count, 6)), np.zeros((count, 6)))  # fmt: skip

    @property
    def compiled_terms(self) -> bool:
        """Whether the compiled recursions give the terms (else Pinocchio's passes do)."""
        return self._recursion is not None

    def rk4_step(self, q, qdot, tau, load_wrench, h, scratch) -> np.ndarray | None:
        """One RK4 step of ``h`` seconds under ``tau`` held: ``[q; qdot]`` (2, n), a new array.

        One compiled call (:func:`coopadapt.kernels.inner_stages.rk4_step_checked`): the
        first stage at (q, qdot), sharing the pass and the factors at that state; the three
        inner ones in ``scratch`` (:class:`coopadapt.plant.integrate.Rk4Scratch`); then the
        pass at the end state and its grasp check, which :meth:`closure` there returns
        without a pass of its own (the same numbers as one), and its factors, which the next
        solve there (the sensors', the next step's first stage) shares, as it would share its
        own. None where a stage did not solve (a singular or non-finite stage) or the model
        is not covered: the caller then runs the stages one by one
        (:func:`coopadapt.plant.integrate.rk4_step` over :meth:`solve_into`, the same terms
        and solves), which raises what failed.
        """
        if self._stage_arrays is None:
            return None
        wrench = self._no_wrench if load_wrench is None else load_wrench
        self._ensure_terms(q, qdot)
        key, self._key = self._key, b""  # until the end state's pass has completed
        end = np.empty((2, q.size))
        status = rk4_step_checked(*self._recursion, self._index, self._constants, q, qdot, h,
                                  tau, wrench, self._factored, self._grasp_to_load,
                                  *self._state_terms, scratch.points, scratch.rates,
                                  *self._stage_arrays, end, self._check, self._qdot)  # fmt: skip
        if status != 0 and status != 4:  # the start's terms stand, its factors but where failed
            self._key = key
            self._factored = status != 1
            return None
        self._factored = status == 0  # the end's factors; 4: not made, the next solve says why
        self._checked = tuple(self._check.tolist())  # (pose error, mismatch), floats
        self._key = end.tobytes()  # q's bytes then qdot's, as _ensure_terms joins them
        return end

    def rk4_replay(self, current, torques, divisions, h, load_wrench, tolerance, first, ends,
                   scratch) -> tuple[int, int] | None:  # fmt: skip
        """RK4 steps ``first``, ... of a torque sequence in one compiled call: ``(step, status)``.

        :func:`coopadapt.kernels.inner_stages.rk4_replay`: step s holds ``torques[s //
        divisions]`` for ``h`` seconds; ``current`` (2, n), the start of step ``first``,
        becomes each step's end, and period j's last end goes to ``ends[j + 1]``. It stops
        after an end whose grasp check exceeds ``tolerance`` (status -1, the end in
        ``current``), or at a step that failed (its status, ``current`` its start), as
        :meth:`rk4_step` would have returned None there. None where the model is not covered.
        """
        if self._stage_arrays is None:
            return None
        wrench = self._no_wrench if load_wrench is None else load_wrench
        self._ensure_terms(current[0], current[1])
        self._key = b""  # until the call has returned
        step, status = rk4_replay(*self._recursion, self._index, self._constants, torques,
                                  divisions, h, wrench, tolerance, first, self._factored,
                                  self._grasp_to_load, *self._state_terms, scratch.points,
                                  scratch.rates, *self._stage_arrays, current, self._replay_end,
                                  self._check, self._qdot, ends)  # fmt: skip
        if status > 0:  # the failed step's start: its terms, its factors but where they failed
            self._factored = status != 1
            if step > first:  # an end of this call's, whose check the step before wrote
                self._checked = tuple(self._check.tolist())
        else:
            self._factored = False
            self._checked = tuple(self._check.tolist())
        self._key = current.tobytes()
        return step, status

    def __reduce__(self):
        """Copies and pickles rebuild the chain over data and arrays of their own.

        Without the recursions its arrays are views into its Pinocchio data (``data.J``,
        ``data.M``, ``data.nle``, the joints' terms), which a copy would turn into frozen
        arrays that no pass fills; with them, a copy rebuilds its constants and scratch.
        """
        return (KktChain, (self.system, self.load))

    def _terms(self, q: np.ndarray, qdot: np.ndarray) -> None:
        """D, J, C qdot + G, the joints' placements and motions on the stacked model at a state.

        By the compiled recursions where they cover the joints, else by Pinocchio's CRBA
        (WORLD convention) and nonlinear effects.
        """
        self._factored = False  # until a factorisation of this pass
        self._checked = None  # until a grasp check of this pass
        if self._recursion is not None:
            pass_terms(*self._recursion, q, qdot, *self._state_terms[:6], self._terms_work)
            return
        model, data = self._model, self._data
        pin.crba(model, data, q, pin.Convention.WORLD)  # D (upper triangle), J, joint placements
        pin.nonLinearEffects(model, data, q, qdot)  # C qdot + G, data.v, data.a_gf
        if self._refresh is not None:  # the joints' terms are copies, not views
            self._refresh()

    def _ensure_terms(self, q: np.ndarray, qdot: np.ndarray) -> None:
        key = q.tobytes() + qdot.tobytes()
        if key != self._key:  # the grasp check, the sensors and RK4's first stage share a state
            self._key = b""  # until the pass has completed
            self._terms(q, qdot)
            self._qdot[:] = qdot
            self._key = key

    def mass_matrix_upper(self, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """The robots' block-diagonal D at q, upper triangle filled.

        A view into the scratch data, overwritten by the next pass at another state: copy it
        to keep it.
        """
        self._ensure_terms(q, qdot)
        return self._mass_upper

    def closure(self, q: np.ndarray, qdot: np.ndarray) -> tuple[float, float]:
        """The largest grasp pose error (m, rad) and velocity mismatch (m/s, rad/s) at a state.

        Its terms (:meth:`_terms`) are kept for the solves at the same state that follow; at
        the end state of :meth:`rk4_step` the step's own check is returned.
        """
        self._ensure_terms(q, qdot)
        if self._checked is not None:
            return self._checked
        return chain_closure(
            self._index,
            self._constants,
            qdot,
            self._joint_jacobians,
            self._state_terms[3],  # the joints' placements
            self._grasp_to_load,
            self._grasps,
        )

    def _factor_failed(self):
        """Raise what made the factorisation fail: non-finite terms or a singular robot."""
        jac6 = np.empty((6, self.system.nv))
        frame_jacobians(self._joint_jacobians, self._supports, self._starts, self._grasps, jac6)
        terms = (jac6, *self._state_terms[:6])
        if not all(np.isfinite(a).all() for a in terms):
            raise NonFiniteError("the closed-chain dynamics met non-finite numbers")
        raise singular_jacobian_error(self.system, jac6)

    def solve_into(self, q, qdot, tau, load_wrench, out, fresh: bool = False) -> None:
        """Write ``[qdd (n), xdd (m), F_e (m k)]`` at a state under ``tau`` into ``out``.

        ``load_wrench``: an external wrench on the load (6,), world axes, about its origin,
        or None. ``fresh``: the state is known to be new (RK4's inner stages), so the check
        for shared terms is skipped, as is the A4 test (see
        :func:`~coopadapt.kernels.kkt_factors.chain_factor`), and one call factors and
        solves. Solves at one state share its factors.
        """
        wrench = self._no_wrench if load_wrench is None else load_wrench
        if fresh:
            self._key = b""
            self._terms(q, qdot)
            self._qdot[:] = qdot
        else:
            self._ensure_terms(q, qdot)
            if self._factored:
                if not chain_resolve(self._index, self._work, tau, wrench, out):
                    raise NonFiniteError("the closed-chain dynamics met non-finite numbers")
                return
        # the state's factors, then the solve, in one call
        status = chain_solve(self._index, self._constants, self._qdot, *self._state_terms, tau,
                             wrench, out, not fresh)  # fmt: skip
        if status == 1:
            self._factor_failed()
        self._factored = True
        if status == 2:
            raise NonFiniteError("the closed-chain dynamics met non-finite numbers")

    def solve(
        self,
        q: np.ndarray,
        qdot: np.ndarray,
        tau: np.ndarray,
        load_wrench=None,
        full: bool = True,
        fresh: bool = False,
    ):
        """``(qdd, load_acceleration, wrenches)``; with ``full=False`` only qdd.

        As :meth:`solve_into`, into new arrays.
        """
        out = np.empty(self.out_size)
        self.solve_into(q, qdot, tau, load_wrench, out, fresh)
        cut_qdd, cut_xdd, cut_wrenches = self._cuts
        if not full:
            return out[cut_qdd], None, None
        return out[cut_qdd], out[cut_xdd], out[cut_wrenches]

    def observe(self, q, qdot, tau, load_wrench=None):
        """``(position (3,), rotation (3, 3), twist (m,), F_e (m k,))`` of the load at a state.

        The grasp wrenches under ``tau``, and the load's pose and twist (task rows) that the
        solve's factorisation computed; new arrays.
        """
        out = np.empty(self.out_size)
        self.solve_into(q, qdot, tau, load_wrench, out)
        position, rotation, twist = self._pose_views
        return position.copy(), rotation.copy(), twist.copy(), out[self._cuts[2]]
