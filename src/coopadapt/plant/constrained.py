"""The closed chain as one Pinocchio model solved by ``constraintDynamics`` (the oracle).

The robots (:meth:`~coopadapt.model.system.CooperativeSystem.stacked_model`) and a
free-flyer joint carrying the load form one model; each grasp is a bilateral 6-D constraint
between the robot's grasp frame (c1) and its placement on the load (c2), without Baumgarte
correction, solved exactly (mu = 0). It gives the same qdd and F_e as the KKT backend
(:mod:`coopadapt.plant.kkt`, to ~1e-12, tested), for spatial tasks, independently of it;
planar tasks, whose out-of-plane constraint rows are redundant, use the KKT backend only.

Conventions (checked in ``tests/test_plant_oracle.py``): the free flyer's velocity is the
load's body twist ``[R^T v_o; R^T w]``; ``contact_force`` is the wrench on robot i's hand by
the load, in c1 axes about the grasp point, so the wrench by robot i on the load, world axes,
is ``-[R_c1 f; R_c1 eta]``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coopadapt.errors import ModelError, NonFiniteError
from coopadapt.kernels.linalg import eigenvalues_above, gram
from coopadapt.model.load import RigidLoad
from coopadapt.model.system import SINGULAR_BOUND, CooperativeSystem, singular_jacobian_error
from coopadapt.spatial import cross

__all__ = ["ConstrainedChain"]

_LOCAL = pin.ReferenceFrame.LOCAL
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ConstrainedChain:
    """``constraintDynamics`` of the robots and the load; state (q, qdot) of the robots only."""

    def __init__(self, system: CooperativeSystem, load: RigidLoad):
        if not system.task.is_full:
            raise ModelError("the constraintDynamics backend needs a spatial task; use 'kkt'")
        stacked = system.stacked_model()
        model = pin.Model(stacked.model)
        load_joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "load")
        model.appendBodyToJoint(
            load_joint, pin.Inertia(load.mass, load.com, load.inertia_com), pin.SE3.Identity()
        )
        model.gravity = pin.Motion(system.gravity, np.zeros(3))
        constraints = []
        for frame_id, grasp in zip(
            stacked.grasp_frame_ids, system.transform_grasp_to_load, strict=True
        ):
            hand = model.frames[frame_id]
            constraint = pin.RigidConstraintModel(
                pin.ContactType.CONTACT_6D,
                model,
                hand.parentJoint,
                hand.placement,
                load_joint,
                grasp,
                pin.ReferenceFrame.LOCAL,
            )
            constraint.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(0.0, 0.0))
            constraints.append(constraint)
        self.system = system
        self.load = load
        self.model = model
        self.constraints = constraints
        self.data = model.createData()
        self.constraint_datas = [c.createData() for c in constraints]
        pin.initConstraintDynamics(model, self.data, constraints, self.constraint_datas)
        self._settings = pin.ProximalSettings(1e-14, 1e-14, 0.0, 1)  # mu = 0: exact
        self._robot0_data = system.robots[0].create_data()
        self._datas = system.create_data()
        self._rows = np.array(system.task.rows)
        self._q = np.zeros(model.nq)
        self._v = np.zeros(model.nv)
        self._tau = np.zeros(model.nv)
        self._n = system.nv
        #: the length of :meth:`solve_into`'s output (qdd only)
        self.out_size = system.nv
        self._robot0 = system.robots[0]
        self._n0 = system.robots[0].nv
        self._load_to_grasp0 = system.transform_load_to_grasp0
        self._grasp0_to_load = system.transform_grasp_to_load[0]

    def __reduce__(self):
        """Copies and pickles rebuild the chain (Pinocchio's constraint models do not pickle)."""
        return (ConstrainedChain, (self.system, self.load))

    def _grasp_jacobians(self, q: np.ndarray) -> np.ndarray:
        """Every robot's world-aligned grasp Jacobian, its own columns, (6, n)."""
        jac6 = np.zeros((6, self._n))
        for robot, data, s in zip(self.system.robots, self._datas, self.system.slices, strict=True):
            jac6[:, s] = pin.computeFrameJacobian(
                robot.model, data, q[s], robot.grasp_frame_id, _LWA
            )
        return jac6

    def solve_into(self, q, qdot, tau, load_wrench, out, fresh: bool = False) -> None:
        """Write qdd (n) at a state under ``tau`` into ``out[:n]`` (as :meth:`solve`)."""
        out[: self._n] = self.solve(q, qdot, tau, load_wrench, False, fresh)[0]

    def observe(self, q, qdot, tau, load_wrench=None):
        """``(position (3,), rotation (3, 3), twist (6,), F_e (6 k,))`` of the load at a state.

        As the KKT backend's ``observe``: the grasp wrenches under ``tau`` and the load's
        pose and twist (world axes) of the same solve; new arrays.
        """
        wrenches = self.solve(q, qdot, tau, load_wrench)[2]
        pose = self._last_load_pose
        rotation = pose.rotation.copy()
        body = self._v[self._n :]
        twist = np.concatenate([rotation @ body[:3], rotation @ body[3:]])
        return pose.translation.copy(), rotation, self.system.task.select(twist), wrenches

    def solve(
        self,
        q: np.ndarray,
        qdot: np.ndarray,
        tau: np.ndarray,
        load_wrench=None,
        full: bool = True,
        fresh: bool = False,
    ):
        """``(qdd, load_acceleration, wrenches)``, as ``forward_dynamics`` gives them.

        With ``full=False`` only qdd is computed (the others are None): the RK4 stages.
        ``fresh`` is accepted for the KKT backend's interface; every call is a full pass.
        """
        n = self._n
        robot = self._robot0
        data0 = self._robot0_data
        pin.forwardKinematics(robot.model, data0, q[: self._n0], qdot[: self._n0])
        grasp = pin.updateFramePlacement(robot.model, data0, robot.grasp_frame_id)
        load_pose = grasp * self._load_to_grasp0
        self._q[:n] = q
        self._q[n:] = pin.SE3ToXYZQUAT(load_pose)
        self._v[:n] = qdot
        # the load's body twist: robot 0's grasp-frame twist moved into the load frame
        grasp_twist = pin.getFrameVelocity(robot.model, data0, robot.grasp_frame_id, _LOCAL)
        self._v[n:] = self._grasp0_to_load.act(grasp_twist).vector
        self._tau[:n] = tau
        if load_wrench is not None:  # the free flyer's generalised force: the body wrench
            self._tau[n:] = (load_wrench.reshape(2, 3) @ load_pose.rotation).ravel()
        else:
            self._tau[n:] = 0.0
        jac6 = self._grasp_jacobians(q)
        for s in self.system.slices:  # assumption A4, tested as the KKT backend does
            if not eigenvalues_above(gram(jac6[self._rows, s]), SINGULAR_BOUND):
                raise singular_jacobian_error(self.system, jac6)
        try:
            ddq = pin.constraintDynamics(
                self.model,
                self.data,
                self._q,
                self._v,
                self._tau,
                self.constraints,
                self.constraint_datas,
                self._settings,
            )
        except (RuntimeError, ValueError) as err:  # name the robot closest to singular
            raise singular_jacobian_error(self.system, jac6) from err
        if not np.isfinite(ddq.sum()):  # a non-finite input gives a non-finite output
            raise NonFiniteError("the closed-chain dynamics met non-finite numbers")
        if not full:
            return ddq[:n].copy(), None, None
        self._last_load_pose = load_pose
        rotation = load_pose.rotation
        v_body = self._v[n : n + 3]
        w_body = self._v[n + 3 :]
        a_load = np.empty(6)
        a_load[:3] = rotation @ (ddq[n : n + 3] + cross(w_body, v_body))
        a_load[3:] = rotation @ ddq[n + 3 :]
        wrenches = np.empty(6 * len(self.constraints))
        for i, cdata in enumerate(self.constraint_datas):
            force = cdata.contact_force.vector.reshape(2, 3)  # [f; eta] in c1 axes
            wrenches[6 * i : 6 * i + 6] = -(force @ cdata.oMc1.rotation.T).ravel()
        return ddq[:n].copy(), a_load, wrenches
