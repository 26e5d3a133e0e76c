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
so every pose, Jacobian and gravity term is in world axes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from coopadapt.errors import (
    MissingInertiaError,
    ModelError,
    ParameterError,
    UnknownFrameError,
    UrdfNotFoundError,
    as_vector,
)
from coopadapt.model.task import SPATIAL, TaskSpace

__all__ = [
    "Robot",
    "UrdfSource",
    "DynamicsTerms",
    "polarised_regressor_terms",
    "PARAMETERS_PER_BODY",
    "GRASP_FRAME_NAME",
]

PARAMETERS_PER_BODY = 10
GRASP_FRAME_NAME = "coopadapt_grasp"
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class DynamicsTerms(NamedTuple):
    """What the closed-chain plant needs from one robot at one state (one Pinocchio pass)."""

    mass_matrix: np.ndarray  # D(q), (n, n)
    bias: np.ndarray  # C(q, qdot) qdot + G(q), (n,)
    jacobian: np.ndarray  # J_e, all six rows [v; w], world-aligned, (6, n)
    drift: np.ndarray  # Jdot_e qdot, all six rows, (6,)
    grasp_pose: pin.SE3  # world placement of the grasp frame


@dataclass(frozen=True)
class UrdfSource:
    """Where a URDF robot came from, so that its meshes and viewers can be loaded again.

    Attributes
    ----------
    path : pathlib.Path
        The URDF file.
    locked_joints : tuple of (str, float)
        The joints removed from the model and the positions (rad or m) they are locked at.
    """

    path: Path
    locked_joints: tuple[tuple[str, float], ...] = ()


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
        The base placement in the world (already folded into ``model``; kept for replays).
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
        grasp_frame: str,
        *,
        name: str | None = None,
        base: pin.SE3 | None = None,
        grasp_offset: pin.SE3 | None = None,
        locked_joints: tuple[str, ...] = (),
        task: TaskSpace = SPATIAL,
        gravity: np.ndarray | None = None,
    ) -> Robot:
        """Load a URDF (meshes are not needed), lock joints at zero, attach the grasp frame."""
        path = Path(path)
        if not path.is_file():
            raise UrdfNotFoundError(str(path))
        try:
            full = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as err:
            raise ModelError(f"cannot parse URDF {str(path)!r}: {err}") from err
        missing = _links_without_inertia(path)
        if locked_joints:
            names = list(full.names)[1:]
            ids = []
            for joint in locked_joints:
                if not full.existJointName(joint):
                    raise UnknownFrameError(joint, name or path.stem, names, kind="joint")
                ids.append(full.getJointId(joint))
            locked_at = pin.neutral(full)
            reduced = pin.buildReducedModel(full, ids, locked_at)
        else:
            locked_at, reduced = None, full
        for joint_id in range(1, reduced.njoints):
            joint = reduced.names[joint_id]
            if reduced.inertias[joint_id].mass <= 0.0 and joint in missing:
                raise MissingInertiaError(missing[joint], joint, str(path))
        robot = cls.from_model(
            reduced,
            grasp_frame,
            name=name or path.stem,
            base=base,
            grasp_offset=grasp_offset,
            task=task,
            gravity=gravity,
        )
        locked = tuple(
            (joint, float(locked_at[full.idx_qs[full.getJointId(joint)]]))
            for joint in locked_joints
        )
        object.__setattr__(robot, "source", UrdfSource(path.resolve(), locked))
        return robot

    @classmethod
    def from_model(
        cls,
        model: pin.Model,
        grasp_frame: str,
        *,
        name: str,
        base: pin.SE3 | None = None,
        grasp_offset: pin.SE3 | None = None,
        task: TaskSpace = SPATIAL,
        gravity: np.ndarray | None = None,
    ) -> Robot:
        """Wrap a Pinocchio model (copied, never modified) as a robot."""
        model = pin.Model(model)
        if model.nq != model.nv:
            odd = [model.names[j] for j in range(1, model.njoints) if model.nqs[j] != model.nvs[j]]
            raise ModelError(
                f"robot {name!r} has joints {odd} whose configuration is not a plain angle or "
                "length (continuous or floating joints); give them limits in the URDF"
            )
        if model.nv == 0:
            raise ModelError(f"robot {name!r} has no moving joint left; lock fewer joints")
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
        if not model.existFrame(grasp_frame):
            raise UnknownFrameError(grasp_frame, name, [f.name for f in model.frames])
        parent = model.frames[model.getFrameId(grasp_frame)]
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
            base=pin.SE3(base),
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
            self.name, model, self.grasp_frame_id, self.grasp_frame, self.task, self.source,
            self.base,
        )  # fmt: skip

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

    def neutral(self) -> np.ndarray:
        """The mid-range configuration (limits' midpoint where finite, else zero)."""
        lo, hi = self.lower_limits, self.upper_limits
        mid = 0.5 * (lo + hi)
        return np.where(np.isfinite(mid) & (np.abs(hi - lo) < 1e6), mid, 0.0)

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
) -> tuple[np.ndarray, np.ndarray]:
    """The two Pinocchio regressors whose difference is Y_r (Eq. 17), as new arrays.

    Pinocchio's ``Y(q, v, a)`` gives ``D a + C(q, v) v + G``. C(q, u) w is a symmetric
    bilinear form in (u, w) (Christoffel form) whose diagonal is C(q, u) u, so with ``Y_0``
    the same regressor without gravity (``weightless``: the model with zero gravity), by
    polarisation

        Y_r = Y(q, (v + v_ref) / 2, a) - Y_0(q, (v - v_ref) / 2, 0),

    two Pinocchio passes. For several robots stacked in one model (independent subtrees),
    both are block-diagonal: one pass serves all robots.
    """
    with_gravity = pin.computeJointTorqueRegressor(model, data, q, half_sum, acceleration_ref)
    # pin returns a copy, so the second pass may reuse data
    zero = np.zeros(model.nv)
    return with_gravity, pin.computeJointTorqueRegressor(weightless, data, q, half_difference, zero)


def _links_without_inertia(path: Path) -> dict[str, str]:
    """Map each movable URDF joint whose child link has no <inertial> to that link's name."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError:
        return {}
    bare = {link.get("name") for link in root.iter("link") if link.find("inertial") is None}
    return {
        joint.get("name"): joint.find("child").get("link")
        for joint in root.iter("joint")
        if joint.get("type") != "fixed"
        and joint.find("child") is not None
        and joint.find("child").get("link") in bare
    }
