"""The scenario schema (pydantic): every key typed, unknown keys refused, units in the names' docs.

Units: m, rad, kg, s, N, N m everywhere; rotations as roll-pitch-yaw (rad).

The validation rules, beyond each key's documented type and range:

- types are strict (pydantic's strict mode): ``mass = "2.5"``, ``mass = true`` or
  ``report = "yes"`` are refused, not converted; a whole number where a real one is expected
  (``mass = 2``) is the one conversion made;
- every number is finite (TOML's ``nan`` and ``inf`` are refused) and, where it is a real
  number, of magnitude at most :data:`LIMIT` (1e9 in SI units: nothing in a scenario comes
  near it, and beyond it products of a few terms overflow);
- bodies are physical: a custom inertia is symmetric, positive definite and obeys the
  triangle inequality of its principal moments; the centre of mass lies inside a box or a
  cylinder (it lies inside the convex hull of any body), and for a custom load within the
  diagonal of the uniform box of the same mass and inertia, ``2 sqrt(1.5 trace(I) / m)``,
  of the load frame origin;
- a run has at least two robots (a cooperative grasp; with one, the planar and Panda
  scenarios diverge within 0.03 s under every controller variant), with distinct names;
  a robot takes only its own keys (``lengths`` only a planar one, ``masses`` a planar or
  PPP one, ``locked_joints`` only a URDF);
- names are at most :data:`NAME_LIMIT` characters without control characters.
"""

from __future__ import annotations

import functools
import inspect
import typing
from collections.abc import Mapping
from typing import Annotated, Any, Literal

import numpy as np
import pinocchio as pin
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from coopadapt.control import CONTROLLER_VARIANTS, Impedance, QPSettings
from coopadapt.control.weighting import WEIGHTING_KINDS
from coopadapt.errors import CoopAdaptError, shown
from coopadapt.model.library import BUILTIN_ROBOTS, planar_robot
from coopadapt.model.load import RigidLoad
from coopadapt.scenario.keys import DottedKeyError, flatten, set_key
from coopadapt.scenario.messages import first_problem, model_in, more_problems
from coopadapt.spatial import se3

__all__ = [
    "Scenario",
    "ScenarioError",
    "ImmutableScenarioError",
    "LIMIT",
    "NAME_LIMIT",
    "KeyedValueError",
]

LIMIT = 1e9  # the largest magnitude of a real number in a scenario (SI units)
NAME_LIMIT = 200  # characters of a name
MAX_PLANT_STEPS = 10_000  # plant steps per control period
MAX_CONTROL_RATE = 1e6  # Hz

Real = Annotated[float, Field(ge=-LIMIT, le=LIMIT)]
Positive = Annotated[float, Field(gt=0.0, le=LIMIT)]
NonNegative = Annotated[float, Field(ge=0.0, le=LIMIT)]
Vec3 = Annotated[list[Real], Field(min_length=3, max_length=3)]
Name = Annotated[str, Field(max_length=NAME_LIMIT, pattern=r"^[^\x00-\x1f\x7f]*$")]


class ScenarioError(CoopAdaptError, ValueError):
    """A scenario that does not validate: the key path, what was expected, what was found.

    ``path`` is the dotted key (``robots[0].base.position``), or ``(file)`` for a file that
    cannot be read, when ``file`` names it.
    """

    def __init__(
        self, path: str, message: str, found: Any = None, more: int = 0, file: str | None = None
    ):
        self.path = path
        self.found = found
        tail = more_problems(more)
        value = "" if found is None else f", found {shown(found)}"
        where = f"scenario file {shown(file, 160)}" if file else f"scenario key {shown(path)}"
        super().__init__(f"{where}: {message}{value}{tail}")


class KeyedValueError(ValueError):
    """A model validator's refusal of one of its keys (``key``, relative to the model)."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


class ImmutableScenarioError(CoopAdaptError, AttributeError):
    """An assignment to a scenario's key: scenarios are immutable, ``with_updates`` makes one."""

    def __init__(self, key: str, value: Any):
        self.key = key
        super().__init__(
            f"a scenario is immutable: cannot assign {shown(key)}; make a new one with "
            f"scenario.with_updates({{{key!r}: {shown(value)}}}), validated like a file"
        )


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    def __setattr__(self, name: str, value: Any) -> None:
        raise ImmutableScenarioError(_table_of(type(self)) + name, value)

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False):
        """A copy; with ``update``, validated like a file (pydantic's copy would not be).

        ``Scenario.with_updates`` takes dotted keys and is the way to change a scenario.
        """
        copied = super().model_copy(update=update, deep=deep)
        if update:
            try:
                type(self).model_validate(copied.model_dump(warnings=False))
            except ValidationError as err:
                problem = first_problem(err, type(self), _table_of(type(self)).rstrip("."))
                raise ScenarioError(
                    problem.path, problem.message, problem.found, problem.more
                ) from None
        return copied


class Placement(_Strict):
    """A pose: position (m) and roll-pitch-yaw (rad)."""

    position: Vec3 = Field([0.0, 0.0, 0.0], description="position x, y, z [m]")
    rpy: Vec3 = Field([0.0, 0.0, 0.0], description="roll, pitch, yaw about fixed x, y, z [rad]")

    def se3(self) -> pin.SE3:
        """As a Pinocchio placement."""
        return se3(self.position, rpy=self.rpy)


class ChainSpec(_Strict):
    """The arm inside a bigger URDF: the joints from frame ``root`` to frame ``tip`` move."""

    root: str = Field(description="frame the arm hangs from; the base places it in the world")
    tip: str = Field(description="frame at the end of the arm; the default grasp frame")


class RobotSpec(_Strict):
    """One arm: model, base, grasp and the controller's initial parameter error."""

    model: str = Field(
        description="built-in name, path to a .urdf (relative to the scenario file), or "
        "erd:<path> inside example-robot-data's robots folder"
    )
    name: str | None = Field(None, description="the robot's name; default: robot<i>")
    base: Placement = Field(
        Placement(),
        description="world placement of the robot's root link (with a chain: of its root frame)",
    )
    chain: ChainSpec | None = Field(None, description="URDF only: the arm's root and tip frames")
    grasp_frame: str | None = Field(
        None,
        description="the frame that holds the load; default: the built-in's, the chain's tip, "
        "or the arm's tool frame",
    )
    grasp_offset: Placement = Field(
        Placement(), description="the grasp point and axes in the grasp frame"
    )
    grasp_on_load: Placement | None = Field(
        None, description="grasp frame in the load frame; default: where it is at the start"
    )
    initial_guess: list[float] | None = Field(
        None,
        description="joint positions to start from, one per joint; default: a "
        "well-conditioned start within the limits that reaches the load "
        "(coopadapt.model.start) [rad, m]",
    )
    locked_joints: list[str] | dict[str, float] | None = Field(
        None,
        description="URDF only: joints to lock, at zero, or a table of positions; default: "
        "the gripper's joints [rad, m]",
    )
    lengths: list[Positive] | None = Field(
        None, description="planar only: the link lengths, one per joint [m]"
    )
    masses: list[Positive] | None = Field(
        None, description="planar or ppp only: the link masses, one per link [kg]"
    )
    parameter_error: Annotated[float, Field(ge=0.0, lt=1.0)] = Field(
        0.3,
        description="largest relative error of the controller's initial robot parameters "
        "(seeded by the robot's index) [fraction]",
    )

    @field_validator("model")
    @classmethod
    def _known_model(cls, value: str) -> str:
        if value not in BUILTIN_ROBOTS and not value.endswith(".urdf"):
            raise ValueError(f"a built-in robot ({', '.join(BUILTIN_ROBOTS)}) or a .urdf path")
        return value

    @model_validator(mode="after")
    def _own_keys(self):
        _check_name(self.name, "name")
        _check_name(self.grasp_frame, "grasp_frame")
        for i, value in enumerate(self.initial_guess or ()):
            if abs(value) > LIMIT:
                raise KeyedValueError(
                    f"initial_guess[{i}]",
                    f"expected a number of magnitude at most {LIMIT:.0e}, found {shown(value)}",
                )
        model = self.model
        if self.locked_joints and model in BUILTIN_ROBOTS:
            raise KeyedValueError(
                "locked_joints",
                f"only a robot loaded from a .urdf takes locked_joints; the built-in {model!r} "
                "locks its own joints (see coopadapt robots): remove the key",
            )
        if self.lengths is not None and not self.lengths:
            raise KeyedValueError("lengths", "expected a non-empty list of link lengths (m)")
        if self.lengths is not None and model != "planar":
            raise KeyedValueError(
                "lengths", f"only a 'planar' robot takes link lengths, not {shown(model)}"
            )
        if self.masses is not None:
            if model not in ("planar", "ppp"):
                raise KeyedValueError(
                    "masses",
                    f"only a 'planar' or 'ppp' robot takes link masses, not {shown(model)}",
                )
            links = 3 if model == "ppp" else len(self.lengths or _PLANAR_LENGTHS)  # non-empty
            if len(self.masses) != links:
                raise KeyedValueError(
                    "masses",
                    f"expected {links} link masses, one per joint, found {len(self.masses)}",
                )
        return self


_PLANAR_LENGTHS = inspect.signature(planar_robot).parameters["lengths"].default


def _check_name(value: str | None, key: str) -> None:
    if value is not None and (len(value) > NAME_LIMIT or not value.isprintable()):
        raise KeyedValueError(key, f"expected a name of at most {NAME_LIMIT} printable characters")


class InertiaSpec(_Strict):
    """A rigid body: a box, a cylinder or explicit inertia (kg, m, kg m^2)."""

    shape: Literal["box", "cylinder", "custom"] = Field(
        "box", description="a uniform box, a uniform cylinder, or a custom inertia"
    )
    mass: Positive = Field(description="mass [kg]")
    size: Annotated[list[Positive], Field(min_length=3, max_length=3)] | None = Field(
        None, description="box only: side lengths along x, y, z [m]"
    )
    radius: Positive | None = Field(None, description="cylinder only: radius [m]")
    length: Positive | None = Field(None, description="cylinder only: length along its axis [m]")
    axis: Literal["x", "y", "z"] = Field("z", description="cylinder only: its axis")
    com: Vec3 = Field(
        [0.0, 0.0, 0.0], description="centre of mass in the load frame (inside the body) [m]"
    )
    inertia: Annotated[list[Vec3], Field(min_length=3, max_length=3)] | None = Field(
        None,
        description="custom only: 3x3 inertia about the centre of mass, load-frame axes [kg m^2]",
    )

    @model_validator(mode="after")
    def _physical(self):
        needs = {"box": ("size",), "cylinder": ("radius", "length"), "custom": ("inertia",)}
        for key in needs[self.shape]:
            if getattr(self, key) is None:
                raise KeyedValueError(key, f"a {self.shape} needs '{key}'")
        for key in ("size", "radius", "length", "inertia"):
            if key not in needs[self.shape] and getattr(self, key) is not None:
                raise KeyedValueError(
                    key, f"a {self.shape} takes no '{key}'; it needs {', '.join(needs[self.shape])}"
                )
        com = np.array(self.com)
        if self.shape == "box":
            inside = bool(np.all(np.abs(com) <= 0.5 * np.array(self.size) * (1 + 1e-9)))
            body = f"the box of size {shown(self.size)} m centred on the load frame"
        elif self.shape == "cylinder":
            along = "xyz".index(self.axis)
            radial = float(np.linalg.norm(np.delete(com, along)))
            inside = abs(com[along]) <= 0.5 * self.length * (1 + 1e-9) and radial <= (
                self.radius * (1 + 1e-9)
            )
            body = "the cylinder centred on the load frame"
        else:
            inertia = _check_inertia(np.array(self.inertia))
            reach = 2.0 * np.sqrt(1.5 * np.trace(inertia) / self.mass)
            inside = float(np.linalg.norm(com)) <= reach
            body = (
                f"{reach:.3g} m of the load frame origin (the diagonal of the uniform box of this "
                "mass and inertia)"
            )
        if not inside:
            raise KeyedValueError(
                "com", f"the centre of mass must lie within {body}, found {shown(self.com)}"
            )
        return self

    def rigid_load(self) -> RigidLoad:
        """As a :class:`RigidLoad`."""
        if self.shape == "box":
            return RigidLoad.box(self.mass, self.size, com=self.com)
        if self.shape == "cylinder":
            return RigidLoad.cylinder(self.mass, self.radius, self.length, self.axis, self.com)
        return RigidLoad(self.mass, np.array(self.com), np.array(self.inertia))


def _check_inertia(inertia: np.ndarray) -> np.ndarray:
    """A custom inertia (kg m^2, about the centre of mass) that a rigid body can have."""
    scale = float(np.abs(inertia).max())
    if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-9 * scale):
        raise KeyedValueError("inertia", f"expected a symmetric matrix, found {shown(inertia)}")
    moments = np.linalg.eigvalsh(inertia)  # principal moments, ascending
    if not moments[0] > 0.0:
        raise KeyedValueError(
            "inertia",
            f"expected a positive definite matrix; its principal moments are {shown(moments)}",
        )
    if moments[0] + moments[1] < moments[2] * (1 - 1e-9):
        raise KeyedValueError(
            "inertia",
            "the principal moments must obey the triangle inequality (I1 + I2 >= I3), found "
            f"{shown(moments)}; no rigid body has such an inertia",
        )
    return inertia


class LoadSpec(InertiaSpec):
    """The true load, its start pose and the controller's initial estimate."""

    pose: Placement | None = Field(
        None,
        description="the load frame's start pose in the world; default: midpoint of the grasps",
    )
    estimate: InertiaSpec | None = Field(
        None, description="the controller's initial guess of the load; default: the truth"
    )
    change: LoadChange | None = Field(None, description="a payload change during the run")


class LoadChange(_Strict):
    """A payload that changes at a given time (s): new mass (kg), same geometry."""

    time: NonNegative = Field(description="when the mass changes [s]")
    mass: Positive = Field(description="the new mass [kg]")


class WaypointSpec(_Strict):
    """A waypoint relative to the start pose: world translation (m), world rotation (rad)."""

    time: NonNegative = Field(description="when the load reaches this waypoint [s]")
    translation: Vec3 = Field(
        [0.0, 0.0, 0.0], description="translation from the start pose, world axes [m]"
    )
    rpy: Vec3 = Field([0.0, 0.0, 0.0], description="rotation from the start pose, world axes [rad]")


class TrajectorySpec(_Strict):
    """The desired load path, relative to the load's start pose."""

    kind: Literal["hold", "waypoints", "circle", "figure_eight"] = Field(
        "hold", description="the shape of the path"
    )
    waypoints: list[WaypointSpec] = Field(
        [], description="waypoints only: the poses to pass through, in time order"
    )
    radius: Positive = Field(0.05, description="circle only: radius [m]")
    size: Positive = Field(
        0.1, description="figure_eight only: its half-width a in (a sin phi, a sin phi cos phi) [m]"
    )
    period: Positive = Field(4.0, description="circle, figure_eight: one lap [s]")
    plane: Literal["xy", "xz", "yz"] = Field(
        "xy", description="circle, figure_eight: the world plane of the path"
    )
    ramp: NonNegative = Field(1.0, description="circle, figure_eight: time to reach full speed [s]")
    offset: WaypointSpec | None = Field(
        None, description="hold only: hold this offset from the start pose"
    )

    @model_validator(mode="after")
    def _waypoints(self):
        if self.kind == "waypoints" and len(self.waypoints) < 1:
            raise KeyedValueError(
                "waypoints", "a 'waypoints' trajectory needs at least one [[trajectory.waypoints]]"
            )
        times = [w.time for w in self.waypoints]
        for i in range(1, len(times)):
            if times[i] <= times[i - 1]:
                raise KeyedValueError(
                    f"waypoints[{i}].time",
                    f"waypoint times must increase, found {shown(times[i])} after "
                    f"{shown(times[i - 1])}",
                )
        return self


class CostSpec(_Strict):
    """One redundancy cost term: ``quadratic`` (Eq. 103), ``joint_limits``, ``manipulability``."""

    kind: Literal["quadratic", "joint_limits", "manipulability"] = Field(
        description="quadratic (Eq. 103), joint_limits or manipulability (-1/2 log det J J^T)"
    )
    weight: Positive = Field(1.0, description="the term's weight")
    q_c: list[Real] | Literal["initial", "mid_range"] = Field(
        "initial",
        description="quadratic only: the preferred posture, one value per joint, or "
        "'initial' or 'mid_range' [rad, m]",
    )


class WeightingSpec(_Strict):
    """The weighting w(t), Eq. (36)."""

    kind: Literal[WEIGHTING_KINDS] = Field(  # type: ignore[valid-type]
        "capped",
        description="exponential (the paper's w = exp(lambda t)), capped at w_max, or constant",
    )
    rate: NonNegative = Field(0.5, description="lambda, the growth rate of w [1/s]")
    w_max: Annotated[float, Field(ge=1.0, le=LIMIT)] = Field(
        10.0, description="capped only: the cap of w"
    )


class RobustSpec(_Strict):
    """Robust adaptation (beyond the paper), all off by default: see ``control.robust``."""

    projection: Literal["none", "box", "physical"] = Field(
        "none",
        description="keep the estimates in a box around the initial ones, or physically consistent",
    )
    box_margin: NonNegative = Field(
        1.0, description="box only: half-width relative to |initial estimate| + scale"
    )
    sigma: NonNegative = Field(0.0, description="sigma-modification rate [1/s]")
    dead_zone: NonNegative = Field(
        0.0, description="no adaptation while ||[s_r; s_o]|| is below it [rad/s, m/s]"
    )


class FaultSpec(_Strict):
    """Faults of the true system, all off by default: see ``plant.faults``."""

    measurement_delay: Annotated[int, Field(ge=0)] = Field(
        0, description="the sensors' delay, shorter than the run [control periods]"
    )
    torque_limits: bool | list[Positive] = Field(
        False, description="true: the URDF effort limits; or one limit per joint [N m, N]"
    )
    torque_limit_scale: Positive = Field(1.0, description="multiplies the torque limits")
    viscous_friction: NonNegative = Field(
        0.0, description="unmodelled viscous joint friction [N m s/rad]"
    )
    coulomb_friction: NonNegative = Field(
        0.0, description="unmodelled Coulomb joint friction [N m]"
    )
    external_wrench: Annotated[list[Real], Field(min_length=6, max_length=6)] = Field(
        [0.0] * 6,
        description="force and moment on the load, world axes, about its frame origin [N, N m]",
    )
    external_wrench_frequency: NonNegative = Field(
        0.0, description="0: a constant wrench; else amplitude sin(2 pi f t) [Hz]"
    )


PerRow = Positive | list[Positive]  # one number for every task row, or one per row


class ImpedanceSpec(_Strict):
    """``variant = "object_impedance"``: the load's target impedance, per task row or one for all.

    Translation rows in kg, N s/m, N/m; rotation rows in kg m^2, N m s/rad, N m/rad (see
    :mod:`coopadapt.control.impedance`). ``self_motion_gain`` (1/s): how fast each arm's
    self-motion settles at the paper's ``-k_H P_J grad H``.
    """

    mass: PerRow = Field(
        Impedance.mass, description="target inertia M_d, one or one per task row [kg, kg m^2]"
    )
    damping: PerRow = Field(
        Impedance.damping,
        description="target damping D_d, one or one per task row [N s/m, N m s/rad]",
    )
    stiffness: PerRow = Field(
        Impedance.stiffness,
        description="target stiffness K_d, one or one per task row [N/m, N m/rad]",
    )
    self_motion_gain: Positive = Field(
        Impedance.self_motion_gain,
        description="rate at which each arm's self-motion follows -k_H P_J grad H [1/s]",
    )


class QPSpec(_Strict):
    """``variant = "task_space_qp"``: task gains, cost weights and solver settings.

    ``kp`` (1/s^2) and ``kd`` (1/s) per task row or one for all; the weights of the task
    ((s^2/m)^2), internal-force (1/N^2) and posture ((s^2/rad)^2) costs; ``self_motion_gain``
    (1/s); ProxQP's absolute ``tolerance`` and ``max_iterations`` per sample (see
    :mod:`coopadapt.control.task_qp`). The torque limits are ``faults.torque_limits`` when
    set, else the URDF effort limits.
    """

    kp: PerRow = Field(
        QPSettings.kp, description="task position gain, one or one per task row [1/s^2]"
    )
    kd: PerRow = Field(
        QPSettings.kd, description="task velocity gain, one or one per task row [1/s]"
    )
    task_weight: Positive = Field(
        QPSettings.task_weight, description="weight of the task-acceleration cost [(s^2/m)^2]"
    )
    internal_force_weight: Positive = Field(
        QPSettings.internal_force_weight,
        description="weight of the internal-force cost [1/N^2]",
    )
    posture_weight: Positive = Field(
        QPSettings.posture_weight, description="weight of the posture cost [(s^2/rad)^2]"
    )
    self_motion_gain: Positive = Field(
        QPSettings.self_motion_gain,
        description="rate at which each arm's self-motion follows -k_H P_J grad H [1/s]",
    )
    tolerance: Annotated[float, Field(gt=0.0, le=1e-3)] = Field(
        QPSettings.tolerance, description="ProxQP's absolute tolerance per sample"
    )
    max_iterations: Annotated[int, Field(ge=1, le=100_000)] = Field(
        QPSettings.max_iterations, description="ProxQP's iteration limit per sample"
    )


class CompositeSpec(_Strict):
    """The composite law's prediction term (``variant = "composite"``): see control.composite."""

    bandwidth: Positive = Field(10.0, description="l of the prediction filter l / (s + l) [rad/s]")
    load_force_gain: NonNegative = Field(
        1.0, description="R on the load's force rows of the prediction error [m/(N s)]"
    )
    load_moment_gain: NonNegative = Field(
        100.0, description="R on the load's moment rows of the prediction error [1/(N m s)]"
    )
    robot_gain: NonNegative = Field(
        10.0,
        description="R on every joint row of the prediction error [1/(N m s); 1/(N s) for a "
        "prismatic joint]",
    )


class ControllerSpec(_Strict):
    """The controller: variant, gains, weighting, redundancy costs, desired internal force.

    ``gamma``, ``k_r``, ``k_o``, ``adaptation_*`` and ``weighting`` are the paper's law's;
    the baselines (``object_impedance``, ``task_space_qp``) read ``k_f``, ``null_space_gain``,
    ``costs``, ``squeeze`` and their own sub-table (``impedance``, ``qp``).
    """

    variant: Literal[CONTROLLER_VARIANTS] = Field(  # type: ignore[valid-type]
        "adaptive", description="the paper's law, or one of its ablations and baselines"
    )
    gamma: Positive = Field(2.0, description="task error rate in v_o = xdot_d - gamma e [1/s]")
    k_r: Positive | list[Positive] = Field(
        10.0, description="joint velocity-error gain K_r, one or one per joint [N m s/rad]"
    )
    k_o: Positive | list[Positive] = Field(
        50.0,
        description="load velocity-error gain K_o, one or one per task row [N s/m, N m s/rad]",
    )
    k_f: NonNegative = Field(
        0.0, description="internal-force error gain K_f, below 1 when sampled; 0: feed-forward"
    )
    k_i: NonNegative = Field(
        0.0,
        description="integral gain on the internal-force error, any variant; needs "
        "k_i T < 1 + k_f [1/s]",
    )
    composite: CompositeSpec = Field(
        CompositeSpec(), description="the composite law's filter and prediction weights"
    )
    adaptation_robot: NonNegative = Field(
        0.05, description="Gamma_r^-1, the robot parameters' adaptation rate"
    )
    adaptation_load: NonNegative = Field(
        0.5, description="Gamma_o^-1, the load parameters' adaptation rate"
    )
    null_space_gain: NonNegative = Field(
        1.0, description="k_H in v_r = J^+ v_o - k_H P_J grad H [1/s]"
    )
    weighting: WeightingSpec = Field(WeightingSpec(), description="the weighting w(t), Eq. (36)")
    costs: list[CostSpec] = Field(
        [CostSpec(kind="quadratic")], description="the redundancy cost H, a sum of terms"
    )
    squeeze: Real = Field(
        0.0, description="desired internal force towards the load frame origin at each grasp [N]"
    )
    robust: RobustSpec = Field(RobustSpec(), description="robust adaptation, beyond the paper")
    impedance: ImpedanceSpec = Field(
        ImpedanceSpec(), description="the object-impedance baseline's parameters"
    )
    qp: QPSpec = Field(QPSpec(), description="the task-space QP baseline's parameters")

    @model_validator(mode="after")
    def _composite_keys(self):
        if self.variant != "composite" and self.composite != CompositeSpec():
            raise KeyedValueError(
                "composite",
                f'[controller.composite] applies to variant = "composite", found variant '
                f"{shown(self.variant)}",
            )
        if self.variant == "composite" and not (self.adaptation_robot and self.adaptation_load):
            key = "adaptation_robot" if not self.adaptation_robot else "adaptation_load"
            raise KeyedValueError(
                key, "the composite law needs positive adaptation rates (they set Gamma(0))"
            )
        if self.variant == "composite" and (self.robust.sigma or self.robust.dead_zone):
            raise KeyedValueError(
                "robust",
                "the composite law takes no sigma or dead_zone (its least-squares gain "
                "replaces them); set them to 0",
            )
        if self.k_i and self.variant in ("object_impedance", "task_space_qp"):
            raise KeyedValueError(
                "k_i",
                f"the internal-force integral applies to the paper's law and the composite law, "
                f"not to the baseline {shown(self.variant)}; set k_i = 0",
            )
        return self


class SimulationSpec(_Strict):
    """Timing: duration (s), control rate (Hz), plant step (s), which divides the period."""

    duration: Positive = Field(10.0, description="simulated time, whole control periods [s]")
    control_rate: Annotated[float, Field(gt=0.0, le=MAX_CONTROL_RATE)] = Field(
        500.0, description="the controller's sampling rate [Hz]"
    )
    plant_step: Positive | None = Field(
        None, description="the plant's integration step, dividing the period; default: it [s]"
    )
    backend: Literal["auto", "kkt", "pinocchio"] = Field(
        "auto",
        description="the closed-chain solve: the compiled KKT, or Pinocchio's constraintDynamics",
    )

    @model_validator(mode="after")
    def _step_divides(self):
        period = 1.0 / self.control_rate
        if self.plant_step is not None:
            ratio = period / self.plant_step
            if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
                raise KeyedValueError(
                    "plant_step",
                    f"plant_step {shown(self.plant_step)} s must divide the control period "
                    f"{shown(period)} s",
                )
            if ratio > MAX_PLANT_STEPS * (1 + 1e-9):
                raise KeyedValueError(
                    "plant_step",
                    f"at most {MAX_PLANT_STEPS} plant steps per control period: plant_step must "
                    f"be at least {shown(period / MAX_PLANT_STEPS)} s",
                )
        cycles = self.duration * self.control_rate
        if round(cycles) < 1 or abs(cycles - round(cycles)) > 1e-6:
            raise KeyedValueError(
                "duration",
                f"duration must be a whole number (at least 1) of control periods "
                f"({shown(period)} s), found {shown(self.duration)} s",
            )
        return self

    @property
    def periods(self) -> int:
        """The number of control periods of the run."""
        return round(self.duration * self.control_rate)


class SensorSpec(_Strict):
    """Measurement noise (standard deviations) and biases; see :class:`NoiseModel`."""

    joint_position_std: NonNegative = Field(0.0, description="joint position noise [rad, m]")
    joint_velocity_std: NonNegative = Field(0.0, description="joint velocity noise [rad/s, m/s]")
    joint_velocity_bias: Real = Field(0.0, description="joint velocity bias [rad/s, m/s]")
    wrench_std: NonNegative = Field(0.0, description="wrist wrench noise [N, N m]")
    wrench_bias: Real = Field(0.0, description="wrist wrench bias [N, N m]")
    load_pose_std: NonNegative = Field(0.0, description="load position and rotation noise [m, rad]")
    load_twist_std: NonNegative = Field(0.0, description="load twist noise [m/s, rad/s]")
    seed: Annotated[int, Field(ge=0)] = Field(0, description="seed of the noise")


class OutputSpec(_Strict):
    """What to write besides trajectory.h5, scenario.toml and summary.json."""

    report: bool = Field(True, description="write report.png")
    animate: bool = Field(False, description="write animation.mp4 (the robots' meshes)")


class Scenario(_Strict):
    """A whole run."""

    name: Name = Field("scenario", description="the run's name, in its report and summary")
    description: Annotated[str, Field(max_length=10_000)] = Field(
        "", description="free text about the run"
    )
    task: Literal["auto", "spatial", "planar", "planar_translation"] = Field(
        "auto",
        description="the task space; auto: the robots' own (planar arms: planar, PPP: "
        "planar_translation)",
    )
    robots: Annotated[list[RobotSpec], Field(min_length=1)] = Field(
        description="the arms, at least two ([[robots]] tables)"
    )
    load: LoadSpec = Field(description="the load the arms carry")
    trajectory: TrajectorySpec = Field(TrajectorySpec(), description="the load's desired path")
    controller: ControllerSpec = Field(ControllerSpec(), description="the controller")
    simulation: SimulationSpec = Field(SimulationSpec(), description="timing and the plant")
    sensors: SensorSpec = Field(SensorSpec(), description="measurement noise and bias")
    faults: FaultSpec = Field(FaultSpec(), description="faults of the true system")
    outputs: OutputSpec = Field(OutputSpec(), description="the pictures written")

    @model_validator(mode="after")
    def _whole_run(self):
        if len(self.robots) < 2:
            raise KeyedValueError(
                "robots",
                f"expected at least 2 [[robots]] for a cooperative grasp, found {len(self.robots)}",
            )
        names: dict[str, int] = {}
        for i, robot in enumerate(self.robots):
            name = robot.name or f"robot{i}"  # the default name build gives it
            if name in names:
                raise KeyedValueError(
                    f"robots[{i}].name",
                    f"robot names must differ: {shown(name)} is also the name of "
                    f"robots[{names[name]}]",
                )
            names[name] = i
        _check_rows(self)
        delay = self.faults.measurement_delay
        if delay >= self.simulation.periods:
            raise KeyedValueError(
                "faults.measurement_delay",
                f"the delay must be shorter than the run ({self.simulation.periods} control "
                f"periods), found {delay}",
            )
        return self

    def resolved(self) -> dict[str, Any]:
        """The scenario with every default filled in, as plain data (for scenario.toml)."""
        return _drop_none(self.model_dump(mode="json"))

    def with_updates(self, updates: Mapping[str, Any]) -> Scenario:
        """A new scenario with the dotted keys of ``updates`` set, validated like a file.

        The keys are those of sweeps (:mod:`coopadapt.scenario.keys`):
        ``{"controller.k_r": 20, "robots[1].base.position": [0, 0.5, 0]}``; a nested table
        is merged key by key (``{"controller": {"k_r": 20}}`` sets only ``k_r``). Raises
        :class:`ScenarioError` naming the first bad key, and leaves this scenario as it is.
        """
        from coopadapt.scenario.loading import load_scenario

        data = self.resolved()
        for key, value in flatten(updates):
            try:
                set_key(data, key, value)
            except DottedKeyError as err:
                raise ScenarioError(err.key, err.problem) from None
        return load_scenario(data)


LoadSpec.model_rebuild()

# the task rows of a run, from its first robot (planar: [vx, vy, wz]; the PPP robot:
# [vx, vy]; every other built-in and every URDF arm: spatial), as coopadapt.model.library
# builds them; a run with robots of different tasks is refused when it is built
_TASK_ROWS = {"spatial": 6, "planar": 3, "planar_translation": 2}
_MODEL_TASK = {"planar": "planar", "ppp": "planar_translation"}
_PER_ROW_KEYS = {"impedance": ("mass", "damping", "stiffness"), "qp": ("kp", "kd")}


def _check_rows(scenario: Scenario) -> None:
    """The baselines' per-row lists have one number per task row (whichever variant runs)."""
    task = scenario.task
    if task == "auto":
        task = _MODEL_TASK.get(scenario.robots[0].model, "spatial")
    rows = _TASK_ROWS[task]
    for table, keys in _PER_ROW_KEYS.items():
        for key in keys:
            value = getattr(getattr(scenario.controller, table), key)
            if isinstance(value, list) and len(value) != rows:
                raise KeyedValueError(
                    f"controller.{table}.{key}",
                    f"expected one number or {rows} numbers (one per row of the {task} task), "
                    f"found {len(value)}",
                )


@functools.cache
def _tables() -> dict[type, str]:
    """Each model's dotted table in a scenario (``robots[i].base.``), the first found."""
    found: dict[type, str] = {Scenario: ""}

    def walk(model: type[BaseModel], prefix: str) -> None:
        for name, info in model.model_fields.items():
            inner = model_in(info.annotation)
            if inner is None or inner in found:
                continue
            is_list = typing.get_origin(info.annotation) is list or "list[" in str(info.annotation)
            found[inner] = f"{prefix}{name}{'[i]' if is_list else ''}."
            walk(inner, found[inner])

    walk(Scenario, "")
    return found


def _table_of(model: type) -> str:
    return _tables().get(model, "")


def _drop_none(value):
    if isinstance(value, dict):
        return {k: _drop_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, list):
        return [_drop_none(v) for v in value]
    return value
