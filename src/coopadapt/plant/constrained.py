"""The closed chain as one Pinocchio model solved by ``constraintDynamics`` (the fast path).

The robots (names prefixed so that ``appendModel`` accepts them) and a free-flyer joint
carrying the load form one model; each grasp is a bilateral 6-D constraint between the
robot's grasp frame (c1) and its placement on the load (c2), without Baumgarte correction,
solved exactly (mu = 0). It gives the same qdd and F_e as the KKT solve of
:mod:`coopadapt.plant.dynamics` (to ~1e-12, tested) some four times faster, for spatial tasks;
planar tasks, whose out-of-plane constraint rows are redundant, use the KKT solve.

Conventions (checked in ``tests/test_plant_oracle.py``): the free flyer's velocity is the
load's body twist ``[R^T v_o; R^T w]``; ``contact_force`` is the wrench on robot i's hand by
the load, in c1 axes about the grasp point, so the wrench by robot i on the load, world axes,
is ``-[R_c1 f; R_c1 eta]``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coopadapt.errors import ModelError, NonFiniteError, SingularJacobianError
from coopadapt.model.load import RigidLoad
from coopadapt.model.system import CooperativeSystem
from coopadapt.spatial import cross

__all__ = ["ConstrainedChain"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _prefixed(model: pin.Model, prefix: str) -> pin.Model:
    out = pin.Model(model)
    for joint in range(1, out.njoints):
        out.names[joint] = prefix + out.names[joint]
    for index in range(1, len(out.frames)):
        frame = out.frames[index]
        frame.name = prefix + frame.name
        out.frames[index] = frame
    return out


class ConstrainedChain:
    """``constraintDynamics`` of the robots and the load; state (q, qdot) of the robots only."""

    def __init__(self, system: CooperativeSystem, load: RigidLoad):
        if not system.task.is_full:
            raise ModelError("the constraintDynamics backend needs a spatial task; use 'kkt'")
        model = _prefixed(system.robots[0].model, "r0_")
        for i, robot in enumerate(system.robots[1:], start=1):
            model = pin.appendModel(model, _prefixed(robot.model, f"r{i}_"), 0, pin.SE3.Identity())
        load_joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "load")
        model.appendBodyToJoint(
            load_joint, pin.Inertia(load.mass, load.com, load.inertia_com), pin.SE3.Identity()
        )
        model.gravity = pin.Motion(system.gravity, np.zeros(3))
        constraints = []
        for i, (robot, grasp) in enumerate(
            zip(system.robots, system.transform_grasp_to_load, strict=True)
        ):
            hand = model.frames[
                model.getFrameId(f"r{i}_" + robot.model.frames[robot.grasp_frame_id].name)
            ]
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
        self.model = model
        self.constraints = constraints
        self.data = model.createData()
        self.constraint_datas = [c.createData() for c in constraints]
        pin.initConstraintDynamics(model, self.data, constraints, self.constraint_datas)
        self._settings = pin.ProximalSettings(1e-14, 1e-14, 0.0, 1)  # mu = 0: exact
        self._robot0_data = system.robots[0].create_data()
        self._q = np.zeros(model.nq)
        self._v = np.zeros(model.nv)
        self._tau = np.zeros(model.nv)
        self._n = system.nv

    def solve(self, q: np.ndarray, qdot: np.ndarray, tau: np.ndarray, load_wrench=None):
        """``(qdd, load_acceleration, wrenches)``, as ``forward_dynamics`` gives them."""
        n = self._n
        robot = self.system.robots[0]
        s0 = self.system.slices[0]
        data0 = self._robot0_data
        pin.forwardKinematics(robot.model, data0, q[s0], qdot[s0])
        grasp = pin.updateFramePlacement(robot.model, data0, robot.grasp_frame_id)
        grasp_vel = pin.getFrameVelocity(robot.model, data0, robot.grasp_frame_id, _LWA)
        load_pose = grasp * self.system.transform_load_to_grasp0
        rotation = load_pose.rotation
        w = grasp_vel.angular
        offset0 = grasp.translation - load_pose.translation
        v_origin = grasp_vel.linear - cross(w, offset0)
        self._q[:n] = q
        self._q[n:] = pin.SE3ToXYZQUAT(load_pose)
        self._v[:n] = qdot
        self._v[n : n + 3] = rotation.T @ v_origin
        self._v[n + 3 :] = rotation.T @ w
        self._tau[:n] = tau
        if load_wrench is not None:  # the free flyer's generalised force: the body wrench
            self._tau[n : n + 3] = rotation.T @ load_wrench[:3]
            self._tau[n + 3 :] = rotation.T @ load_wrench[3:]
        else:
            self._tau[n:] = 0.0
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
        except (RuntimeError, ValueError) as err:
            raise SingularJacobianError("closed chain", 0.0, 0.0) from err
        if not np.isfinite(ddq.sum()):  # a non-finite input gives a non-finite output
            raise NonFiniteError("the closed-chain dynamics met non-finite numbers")
        w_body = self._v[n + 3 :]
        a_load = np.concatenate(
            [
                rotation @ (ddq[n : n + 3] + cross(w_body, self._v[n : n + 3])),
                rotation @ ddq[n + 3 :],
            ]
        )
        wrenches = np.empty(6 * len(self.constraints))
        for i, cdata in enumerate(self.constraint_datas):
            r_c1 = cdata.oMc1.rotation
            force = cdata.contact_force
            wrenches[6 * i : 6 * i + 3] = -(r_c1 @ force.linear)
            wrenches[6 * i + 3 : 6 * i + 6] = -(r_c1 @ force.angular)
        return ddq[:n].copy(), a_load, wrenches
