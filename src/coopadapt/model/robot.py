"""Robot: one arm as an immutable Pinocchio model, a base placement and a grasp frame.

A :class:`Robot` holds only the model; every computation takes a scratch ``data`` made by
:meth:`Robot.create_data` (Pinocchio's model/data split), so one robot can be shared by
several simulations or threads. It gives the quantities of the paper's Eq. (1):

* the grasp-frame pose and its world-aligned Jacobian ``J_e`` (rows ``[v; w]``, restricted
  to the task rows), Eq. (11), and the drift ``Jdot_e qdot``;
* ``D(q)``, the Christoffel ``C(q, qdot)`` (so that ``Ddot - 2C`` is skew, P2), ``G(q)``;
* the Slotine-Li regressor ``Y_r(q, qdot, v, a)`` with ``Y_r P = D a + C(q, qdot) v + G``
  (P4, Eq. 17) and the parameter vector ``P`` (10 per moving body, Pinocchio's
  ``Inertia.toDynamicParameters`` order ``[m, m c, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]``,
  inertia about the joint frame, joint axes; kg, kg m, kg m^2).

The base placement is folded into the model (the joints attached to the world are moved),
so every pose, Jacobian and gravity term is in world axes. A robot cut out of a bigger URDF
(``chain``, see :mod:`coopadapt.model.urdf`) has its chain's root frame at the base.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coopadapt.errors import (
    ModelError,
    ParameterError,
    UnknownFrameError,
    as_vector,
)
from coopadapt.model.frames import (
    closest_first,
    frame_candidates,
    make_frame_names_unique,
    tool_frame,
)
from coopadapt.model.task import SPATIAL, TaskSpace
from coopadapt.model.urdf import UrdfSource, cut_urdf, urdf_configuration

__all__ = [
    "Robot",
    "UrdfSource",
    "DynamicsTerms",
    "polarised_regressor_terms",
    "PARAMETERS_PER_BODY",
    "GRASP_FRAME_NAME",
    "bounded_joints",
]

PARAMETERS_PER_BODY = 10
GRASP_FRAME_NAME = "coopadapt_grasp"
UNBOUNDED = 1e6  # rad or m: a position limit this large (or infinite) is no limit
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_log = logging.getLogger("coopadapt.model.robot")


class DynamicsTerms(NamedTuple):
    """What the closed-chain plant needs from one robot at one state (one Pinocchio pass)."""

    mass_matrix: np.ndarray  # D(q), (n, n)
    bias: np.ndarray  # C(q, qdot) qdot + G(q), (n,)
    jacobian: np.ndarray  # J_e, all six rows [v; w], world-aligned, (6, n)
    drift: np.ndarray  # Jdot_e qdot, all six rows, (6,)
    grasp_pose: pin.SE3  # world placement of the grasp frame


def bounded_joints(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Which joints have position limits: both finite and below 1e6 in magnitude, (n,) bool."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    return (np.abs(lower) < UNBOUNDED) & (np.abs(upper) < UNBOUNDED)


@dataclass(frozen=True, eq=False)
class Robot:
    """An arm: a Pinocchio model with its base folded in, a grasp frame and a task space.

    Build one with :meth:`from_urdf`, :meth:`from_model` or :func:`coopadapt.load_robot`.

    Attributes
    ----------
    name : str
        A label for messages and result files.
    model : pinocchio.Model
        The reduced model (locked joints removed), base placement folded in, gravity set.
    grasp_frame_id : int
        Index of the added grasp frame (the named frame times the grasp offset).
    grasp_frame : str
        Name of the frame the grasp was attached to.
    task : TaskSpace
        The task rows of ``J_e`` and of the wrenches.
    source : UrdfSource or None
        The URDF and the locked joints this robot was loaded from; None for a model built
        in code (the planar and PPP robots).
    base : pinocchio.SE3
        The world placement of the robot's base: the model's root, or for a chain of a
        bigger URDF the chain's root frame.
    """

    name: str
    model: pin.Model
    grasp_frame_id: int
    grasp_frame: str
    task: TaskSpace
    source: UrdfSource | None = None
    base: pin.SE3 = field(default_factory=pin.SE3.Identity)

    def __post_init__(self):
        object.__setattr__(self, "_lower", np.tril_indices(self.model.nv, -1))
        weightless = pin.Model(self.model)  # the same robot without gravity, for Y_r
        weightless.gravity = pin.Motion.Zero()
        object.__setattr__(self, "_weightless", weightless)

    # -- construction -----------------------------------------------------------------------
    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        grasp_frame: str | None = None,
        *,
        name: str | None = None,
        base: pin.SE3 | None = None,
        grasp_offset: pin.SE3 | None = None,
        locked_joints: Sequence[str] | Mapping[str, float] | None = None,
        chain: tuple[str, str] | None = None,
        task: TaskSpace = SPATIAL,
        gravity: np.ndarray | None = None,
    ) -> Robot:
        """Load a URDF (meshes are not needed), lock joints, attach the grasp frame.

        Parameters
        ----------
        path : str or pathlib.Path
            The URDF, or ``erd:<path>`` inside example-robot-data's robots folder.
        grasp_frame : str, optional
            The frame the load is held by; default: the chain's tip, or the tool frame at
            the end of the arm (:func:`coopadapt.model.frames.tool_frame`), with a notice.
        locked_joints : sequence of str, or mapping of str to float, optional
            Joints to remove, at zero (or mid-range when zero is outside their limits), or
            at the given positions (rad or m). Default: the gripper's joints
            (:func:`coopadapt.model.frames.gripper_joints`), with a notice; ``()`` locks
            nothing.
        chain : (str, str), optional
            Root and tip frames: only the joints between them move, every other joint is
            locked (at ``locked_joints``' value if it names one), and ``base`` places the
            root frame in the world.
        """
        cut = cut_urdf(path, name, chain, locked_joints)
        base = pin.SE3.Identity() if base is None else base
        robot = cls.from_model(
            cut.model,
            grasp_frame or (None if chain is None else chain[1]),
            name=cut.name,
            base=base * cut.source.urdf_root_in_base,
            grasp_offset=grasp_offset,
            task=task,
            gravity=gravity,
        )
        object.__setattr__(robot, "source", cut.source)
        object.__setattr__(robot, "base", base)
        return robot

    @classmethod
    def from_model(
        cls,
        model: pin.Model,
        grasp_frame: str | None = None,
        *,
        name: str,
        base: pin.SE3 | None = None,
        grasp_offset: pin.SE3 | None = None,
        task: TaskSpace = SPATIAL,
        gravity: np.ndarray | None = None,
    ) -> Robot:
        """Wrap a Pinocchio model (copied, never modified) as a robot.

        Every joint must be one angle or one length (lock the others); frame names are made
        unique first. ``grasp_frame`` defaults to the tool
        frame at the end of the chain (with a notice).
        """
        model = pin.Model(model)
        if model.nq != model.nv or model.nv != model.njoints - 1:
            odd = [model.names[j] for j in range(1, model.njoints) if model.nvs[j] != 1]
            odd += [model.names[j] for j in range(1, model.njoints) if model.nqs[j] != 1]
            raise ModelError(
                f"robot {name!r} has joints {sorted(set(odd))} that are not one angle or one "
                "length (floating, planar or spherical joints); lock them or name a chain "
                "that leaves them out"
            )
        if model.nv == 0:
            raise ModelError(f"robot {name!r} has no moving joint left; lock fewer joints")
        make_frame_names_unique(model)
        if grasp_frame is None:
            grasp_frame = tool_frame(model, name)
            _log.info(
                "robot %r: no grasp_frame given; chose %r, the tool frame at the end of its chain",
                name,
                grasp_frame,
            )
        if not model.existFrame(grasp_frame):
            candidates = closest_first(grasp_frame, frame_candidates(model))
            raise UnknownFrameError(grasp_frame, name, candidates)
        parent = model.frames[model.getFrameId(grasp_frame)]
        base = pin.SE3.Identity() if base is None else base
        grasp_offset = pin.SE3.Identity() if grasp_offset is None else grasp_offset
        for joint_id in range(1, model.njoints):
            if model.parents[joint_id] == 0:
                model.jointPlacements[joint_id] = base * model.jointPlacements[joint_id]
        for frame_id in range(1, len(model.frames)):
            if model.frames[frame_id].parentJoint == 0:
                f = model.frames[frame_id]
                f.placement = base * f.placement
                model.frames[frame_id] = f
        grasp = pin.Frame(
            GRASP_FRAME_NAME,
            parent.parentJoint,
            model.getFrameId(grasp_frame),
            parent.placement * grasp_offset,
            pin.FrameType.OP_FRAME,
        )
        frame_id = model.addFrame(grasp, False)
        g = np.asarray(task.default_gravity if gravity is None else gravity, dtype=float)
        model.gravity = pin.Motion(as_vector("gravity", g, 3), np.zeros(3))
        return cls(
            name=name,
            model=model,
            grasp_frame_id=frame_id,
            grasp_frame=grasp_frame,
            task=task,
            base=base,
        )

    def with_parameters(self, parameters: np.ndarray) -> Robot:
        """A copy of this robot whose bodies carry the given 10-per-body parameters."""
        parameters = as_vector("robot parameters", parameters, self.n_parameters)
        model = pin.Model(self.model)
        for body, chunk in enumerate(parameters.reshape(-1, PARAMETERS_PER_BODY), start=1):
            if chunk[0] <= 0.0:
                raise ParameterError(f"mass of body {body} of {self.name!r}", chunk[0], "positive")
            model.inertias[body] = pin.Inertia.FromDynamicParameters(chunk)
        return Robot(
            self.name,
            model,
            self.grasp_frame_id,
            self.grasp_frame,
            self.task,
            self.source,
            self.base,
        )

    def create_data(self) -> pin.Data:
        """Scratch data for the computations of this robot."""
        return self.model.createData()

    # -- sizes and limits -------------------------------------------------------------------
    @property
    def nv(self) -> int:
        """Number of joints n_i."""
        return self.model.nv

    @property
    def n_parameters(self) -> int:
        """Length of the parameter vector P (10 per moving body)."""
        return PARAMETERS_PER_BODY * (self.model.njoints - 1)

    @property
    def joint_names(self) -> list[str]:
        """Names of the joints, in the order of q."""
        return list(self.model.names)[1:]

    @property
    def gravity(self) -> np.ndarray:
        """World gravity acceleration (m/s^2)."""
        return self.model.gravity.linear.copy()

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower joint position limits (rad or m)."""
        return self.model.lowerPositionLimit.copy()

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper joint position limits (rad or m)."""
        return self.model.upperPositionLimit.copy()

    @property
    def velocity_limits(self) -> np.ndarray:
        """Joint velocity limits (rad/s or m/s)."""
        return self.model.velocityLimit.copy()

    @property
    def effort_limits(self) -> np.ndarray:
        """Joint torque or force limits (N m or N)."""
        return self.model.effortLimit.copy()

    @property
    def parameters(self) -> np.ndarray:
        """The true parameter vector P of this model, (10 n_bodies,)."""
        return np.concatenate(
            [self.model.inertias[j].toDynamicParameters() for j in range(1, self.model.njoints)]
        )

    def perturbed_parameters(self, relative_error: float, seed: int | None = 0) -> np.ndarray:
        """Physically consistent wrong parameters, for an initial estimate.

        Each body's mass, centre of mass (per coordinate) and rotational inertia about the
        centre of mass (one factor) are scaled by ``1 + relative_error * u`` with u drawn
        uniformly from [-1, 1] (seeded), so the result is still a set of real rigid bodies.
        """
        if not 0.0 <= relative_error < 1.0:
            raise ParameterError("relative parameter error", relative_error, "in [0, 1)")
        rng = np.random.default_rng(seed)
        chunks = []
        for j in range(1, self.model.njoints):
            inertia = self.model.inertias[j]
            u = rng.uniform(-1.0, 1.0, size=5)
            mass = inertia.mass * (1.0 + relative_error * u[0])
            com = inertia.lever * (1.0 + relative_error * u[1:4])
            rot = inertia.inertia * (1.0 + relative_error * u[4])
            chunks.append(pin.Inertia(mass, com, rot).toDynamicParameters())
        return np.concatenate(chunks)

    def idle_joints(self) -> list[str]:
        """Joints that do not move the grasp frame (other branches of a tree)."""
        parent = self.model.frames[self.grasp_frame_id].parentJoint
        moving = set(self.model.supports[parent])
        return [self.model.names[j] for j in range(1, self.model.njoints) if j not in moving]

    @property
    def bounded(self) -> np.ndarray:
        """Which joints have position limits (see :func:`bounded_joints`), (n,) bool."""
        return bounded_joints(self.model.lowerPositionLimit, self.model.upperPositionLimit)

    def neutral(self) -> np.ndarray:
        """The mid-range configuration (limits' midpoint where bounded, else zero)."""
        bounded = self.bounded
        mid = np.zeros(self.nv)
        mid[bounded] = 0.5 * (self.lower_limits[bounded] + self.upper_limits[bounded])
        return mid

    def urdf_configuration(self, urdf_model: pin.Model, q: np.ndarray) -> np.ndarray:
        """The configuration of a model parsed from this robot's URDF, for this robot's ``q``.

        ``urdf_model`` is the whole URDF as Pinocchio parses it (``buildModelFromUrdf``,
        continuous joints as cos/sin pairs); the joints this robot locked take their locked
        positions, its joints the values of ``q``, the rest their neutral. Joint names must
        match (this robot's joints keep the URDF's names).
        """
        if self.source is None:
            raise ModelError(f"robot {self.name!r} was not loaded from a URDF")
        q = as_vector(f"joint positions of {self.name!r}", q, self.nv)
        return urdf_configuration(urdf_model, self.source, self.joint_names, q, self.name)

    # -- kinematics (Eqs. 10-11) ----------------------------------------------------------------
    def grasp_pose(self, data: pin.Data, q: np.ndarray) -> pin.SE3:
        """World placement of the grasp frame, ``oMg``."""
        pin.framesForwardKinematics(self.model, data, q)
        return data.oMf[self.grasp_frame_id].copy()

    def grasp_jacobian(self, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """J_e of Eq. (11): world-aligned Jacobian of the grasp point, task rows, (m, n)."""
        full = pin.computeFrameJacobian(self.model, data, q, self.grasp_frame_id, _LWA)  # (6, n)
        return self.task.select(full)

    def grasp_jacobian_dot(self, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Time derivative of J_e along the motion (q, v), task rows, (m, n)."""
        pin.computeJointJacobiansTimeVariation(self.model, data, q, v)
        full = pin.getFrameJacobianTimeVariation(self.model, data, self.grasp_frame_id, _LWA)
        return self.task.select(full)

    def grasp_drift(self, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``Jdot_e qdot``: the grasp point's classical acceleration at zero qdd, task rows (m,)."""
        pin.forwardKinematics(self.model, data, q, v, np.zeros(self.nv))
        acc = pin.getFrameClassicalAcceleration(self.model, data, self.grasp_frame_id, _LWA)
        return self.task.select(acc.vector)

    # -- dynamics (Eq. 1) ---------------------------------------------------------------------
    def mass_matrix(self, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """D(q), symmetric positive definite (P1), (n, n)."""
        mass = pin.crba(self.model, data, q).copy()  # Pinocchio fills the upper triangle
        mass[self._lower] = mass.T[self._lower]
        return mass

    def coriolis_matrix(self, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, qdot) in Christoffel form, so that ``Ddot - 2C`` is skew (P2), (n, n)."""
        return pin.computeCoriolisMatrix(self.model, data, q, v).copy()

    def gravity_torque(self, data: pin.Data, q: np.ndarray) -> np.ndarray:
        """G(q): the joint torques that balance gravity, (n,)."""
        return pin.computeGeneralizedGravity(self.model, data, q).copy()

    def bias_torque(self, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``C(q, qdot) qdot + G(q)``, (n,)."""
        return pin.nonLinearEffects(self.model, data, q, v).copy()

    def kinetic_energy(self, data: pin.Data, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic energy (J)."""
        return float(pin.computeKineticEnergy(self.model, data, q, v))

    def potential_energy(self, data: pin.Data, q: np.ndarray) -> float:
        """Gravitational potential energy (J), zero at the world origin's height."""
        return float(pin.computePotentialEnergy(self.model, data, q))

    def dynamics_terms(self, data: pin.Data, q: np.ndarray, v: np.ndarray) -> DynamicsTerms:
        """D, C qdot + G, J_e, Jdot_e qdot (all six rows) and the grasp pose, in one pass."""
        pin.computeAllTerms(self.model, data, q, v)
        pose = pin.updateFramePlacement(self.model, data, self.grasp_frame_id)
        mass = data.M.copy()  # Pinocchio fills the upper triangle
        mass[self._lower] = mass.T[self._lower]
        jac = pin.getFrameJacobian(self.model, data, self.grasp_frame_id, _LWA)  # (6, n)
        acc = pin.getFrameClassicalAcceleration(self.model, data, self.grasp_frame_id, _LWA)
        return DynamicsTerms(mass, data.nle.copy(), jac, acc.vector, pose.copy())

    def regressor(
        self,
        data: pin.Data,
        q: np.ndarray,
        v: np.ndarray,
        velocity_ref: np.ndarray,
        acceleration_ref: np.ndarray,
    ) -> np.ndarray:
        """Slotine-Li regressor Y_r of Eq. (17), (n, 10 n_bodies).

        ``Y_r P = D(q) a + C(q, v) v_ref + G(q)``; see :meth:`polarised_regressor`.
        """
        out = np.empty((self.nv, self.n_parameters))
        self.polarised_regressor(
            data, q, 0.5 * (v + velocity_ref), 0.5 * (v - velocity_ref), acceleration_ref, out
        )
        return out

    def polarised_regressor(
        self,
        data: pin.Data,
        q: np.ndarray,
        half_sum: np.ndarray,
        half_difference: np.ndarray,
        acceleration_ref: np.ndarray,
        out: np.ndarray,
    ) -> None:
        """Write Y_r into ``out`` (n, 10 n_bodies) from ``(v +- v_ref) / 2``.

        See :func:`polarised_regressor_terms`.
        """
        with_gravity, weightless = polarised_regressor_terms(
            self.model, self._weightless, data, q, half_sum, half_difference, acceleration_ref
        )
        np.subtract(with_gravity, weightless, out=out)


def polarised_regressor_terms(
    model: pin.Model,
    weightless: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    half_sum: np.ndarray,
    half_difference: np.ndarray,
    acceleration_ref: np.ndarray,
    zero: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The two Pinocchio regressors whose difference is Y_r (Eq. 17), as new arrays.

    Pinocchio's ``Y(q, v, a)`` gives ``D a + C(q, v) v + G``. C(q, u) w is a symmetric
    bilinear form in (u, w) (Christoffel form) whose diagonal is C(q, u) u, so with ``Y_0``
    the same regressor without gravity (``weightless``: the model with zero gravity), by
    polarisation

        Y_r = Y(q, (v + v_ref) / 2, a) - Y_0(q, (v - v_ref) / 2, 0),

    two Pinocchio passes. For several robots stacked in one model (independent subtrees),
    both are block-diagonal: one pass serves all robots. ``zero`` is a zero vector (nv,) the
    caller keeps (made here when None).
    """
    with_gravity = pin.computeJointTorqueRegressor(model, data, q, half_sum, acceleration_ref)
    # pin returns a copy, so the second pass may reuse data
    zero = np.zeros(model.nv) if zero is None else zero
    return with_gravity, pin.computeJointTorqueRegressor(weightless, data, q, half_difference, zero)
