"""The scenario schema (pydantic): every key typed, unknown keys refused, units in the names' docs.

Units: m, rad, kg, s, N, N m everywhere; rotations as roll-pitch-yaw (rad).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
import pinocchio as pin
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    field_validator,
    model_validator,
)

from coopadapt.control.weighting import WEIGHTING_KINDS
from coopadapt.errors import CoopAdaptError
from coopadapt.model.library import BUILTIN_ROBOTS
from coopadapt.model.load import RigidLoad
from coopadapt.spatial import se3

__all__ = ["Scenario", "ScenarioError"]

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Positive = Annotated[float, Field(gt=0.0)]
NonNegative = Annotated[float, Field(ge=0.0)]


class ScenarioError(CoopAdaptError, ValueError):
    """A scenario that does not validate: the key path, what was expected, what was found."""

    def __init__(self, path: str, message: str, found: Any = None, more: int = 0):
        self.path = path
        self.found = found
        tail = f" (and {more} more problem{'s' if more > 1 else ''})" if more else ""
        shown = "" if found is None else f", found {found!r}"
        super().__init__(f"scenario key '{path}': {message}{shown}{tail}")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Placement(_Strict):
    """A pose: position (m) and roll-pitch-yaw (rad)."""

    position: Vec3 = [0.0, 0.0, 0.0]
    rpy: Vec3 = [0.0, 0.0, 0.0]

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
    name: str | None = None
    base: Placement = Placement()
    chain: ChainSpec | None = Field(None, description="URDF only: the arm's root and tip frames")
    grasp_frame: str | None = Field(
        None, description="default: the built-in's, the chain's tip, or the arm's tool frame"
    )
    grasp_offset: Placement = Placement()
    grasp_on_load: Placement | None = Field(
        None, description="grasp frame in the load frame; default: where it is at the guess"
    )
    initial_guess: list[float] | None = Field(
        None,
        description="default: a well-conditioned start within the limits that reaches "
        "the load (coopadapt.model.start)",
    )
    locked_joints: list[str] | dict[str, float] | None = Field(
        None,
        description="URDF only: joints to lock, at zero, or a table of positions (rad, m); "
        "default: the gripper's joints",
    )
    lengths: list[Positive] | None = None  # planar
    masses: list[Positive] | None = None  # planar, ppp
    parameter_error: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.3

    @field_validator("model")
    @classmethod
    def _known_model(cls, value: str) -> str:
        if value not in BUILTIN_ROBOTS and not value.endswith(".urdf"):
            raise ValueError(f"a built-in robot ({', '.join(BUILTIN_ROBOTS)}) or a .urdf path")
        return value


class InertiaSpec(_Strict):
    """A rigid body: a box, a cylinder or explicit inertia (kg, m, kg m^2)."""

    shape: Literal["box", "cylinder", "custom"] = "box"
    mass: Positive
    size: Vec3 | None = None  # box edges (m)
    radius: Positive | None = None  # cylinder
    length: Positive | None = None  # cylinder
    axis: Literal["x", "y", "z"] = "z"
    com: Vec3 = [0.0, 0.0, 0.0]
    inertia: list[Vec3] | None = None  # custom: 3x3 about the centre of mass

    @model_validator(mode="after")
    def _shape_fields(self):
        needs = {"box": ("size",), "cylinder": ("radius", "length"), "custom": ("inertia",)}
        for key in needs[self.shape]:
            if getattr(self, key) is None:
                raise ValueError(f"a {self.shape} needs '{key}'")
        return self

    def rigid_load(self) -> RigidLoad:
        """As a :class:`RigidLoad`."""
        if self.shape == "box":
            return RigidLoad.box(self.mass, self.size, com=self.com)
        if self.shape == "cylinder":
            return RigidLoad.cylinder(self.mass, self.radius, self.length, self.axis, self.com)
        return RigidLoad(self.mass, np.array(self.com), np.array(self.inertia))


class LoadSpec(InertiaSpec):
    """The true load, its start pose and the controller's initial estimate."""

    pose: Placement | None = Field(None, description="default: midpoint of the grasps")
    estimate: InertiaSpec | None = None
    change: LoadChange | None = None


class LoadChange(_Strict):
    """A payload that changes at a given time (s): new mass (kg), same geometry."""

    time: NonNegative
    mass: Positive


class WaypointSpec(_Strict):
    """A waypoint relative to the start pose: world translation (m), world rotation (rad)."""

    time: NonNegative
    translation: Vec3 = [0.0, 0.0, 0.0]
    rpy: Vec3 = [0.0, 0.0, 0.0]


class TrajectorySpec(_Strict):
    """The desired load path, relative to the load's start pose."""

    kind: Literal["hold", "waypoints", "circle", "figure_eight"] = "hold"
    waypoints: list[WaypointSpec] = []
    radius: Positive = 0.05
    size: Positive = 0.1
    period: Positive = 4.0
    plane: Literal["xy", "xz", "yz"] = "xy"
    ramp: NonNegative = 1.0
    offset: WaypointSpec | None = None  # hold: hold this offset from the start

    @model_validator(mode="after")
    def _waypoints(self):
        if self.kind == "waypoints" and len(self.waypoints) < 1:
            raise ValueError("a 'waypoints' trajectory needs at least one [[trajectory.waypoints]]")
        times = [w.time for w in self.waypoints]
        if any(b <= a for a, b in zip(times[:-1], times[1:], strict=False)):
            raise ValueError(f"waypoint times must increase, found {times}")
        return self


class CostSpec(_Strict):
    """One redundancy cost term: ``quadratic`` (Eq. 103), ``joint_limits``, ``manipulability``."""

    kind: Literal["quadratic", "joint_limits", "manipulability"]
    weight: Positive = 1.0
    q_c: list[float] | Literal["initial", "mid_range"] = "initial"


class WeightingSpec(_Strict):
    """The weighting w(t), Eq. (36)."""

    kind: Literal[WEIGHTING_KINDS] = "capped"  # type: ignore[valid-type]
    rate: NonNegative = 0.5
    w_max: Annotated[float, Field(ge=1.0)] = 10.0


class RobustSpec(_Strict):
    """Robust adaptation (beyond the paper), all off by default: see ``control.robust``."""

    projection: Literal["none", "box", "physical"] = "none"
    box_margin: NonNegative = 1.0
    sigma: NonNegative = 0.0
    dead_zone: NonNegative = 0.0


class FaultSpec(_Strict):
    """Faults of the true system, all off by default: see ``plant.faults``."""

    measurement_delay: Annotated[int, Field(ge=0)] = 0  # whole control periods
    torque_limits: bool | list[Positive] = False  # true: the URDF effort limits
    torque_limit_scale: Positive = 1.0  # multiplies the limits
    viscous_friction: NonNegative = 0.0  # N m s/rad
    coulomb_friction: NonNegative = 0.0  # N m
    external_wrench: Annotated[list[float], Field(min_length=6, max_length=6)] = [0.0] * 6
    external_wrench_frequency: NonNegative = 0.0  # Hz


class ControllerSpec(_Strict):
    """The controller: variant, gains, weighting, redundancy costs, desired internal force."""

    variant: Literal["adaptive", "no_adaptation", "no_null_space", "computed_torque"] = "adaptive"
    gamma: Positive = 2.0
    k_r: Positive | list[Positive] = 10.0
    k_o: Positive | list[Positive] = 50.0
    k_f: NonNegative = 0.0
    adaptation_robot: NonNegative = 0.05
    adaptation_load: NonNegative = 0.5
    null_space_gain: NonNegative = 1.0
    weighting: WeightingSpec = WeightingSpec()
    costs: list[CostSpec] = [CostSpec(kind="quadratic")]
    squeeze: float = Field(0.0, description="N, towards the load frame origin at each grasp")
    robust: RobustSpec = RobustSpec()


class SimulationSpec(_Strict):
    """Timing: duration (s), control rate (Hz), plant step (s), which divides the period."""

    duration: Positive = 10.0
    control_rate: Positive = 500.0
    plant_step: Positive | None = None
    backend: Literal["auto", "kkt", "pinocchio"] = "auto"

    @model_validator(mode="after")
    def _step_divides(self):
        period = 1.0 / self.control_rate
        if self.plant_step is not None:
            ratio = period / self.plant_step
            if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
                raise ValueError(
                    f"plant_step {self.plant_step} s must divide the control period {period} s"
                )
        cycles = self.duration * self.control_rate
        if abs(cycles - round(cycles)) > 1e-6:
            raise ValueError(f"duration must be a whole number of control periods ({period} s)")
        return self


class SensorSpec(_Strict):
    """Measurement noise (standard deviations) and biases; see :class:`NoiseModel`."""

    joint_position_std: NonNegative = 0.0
    joint_velocity_std: NonNegative = 0.0
    joint_velocity_bias: float = 0.0
    wrench_std: NonNegative = 0.0
    wrench_bias: float = 0.0
    load_pose_std: NonNegative = 0.0
    load_twist_std: NonNegative = 0.0
    seed: int = 0


class OutputSpec(_Strict):
    """What to write besides trajectory.h5, scenario.toml and summary.json."""

    report: bool = True
    animate: bool = False


class Scenario(_Strict):
    """A whole run."""

    name: str = "scenario"
    description: str = ""
    task: Literal["auto", "spatial", "planar", "planar_translation"] = "auto"
    robots: Annotated[list[RobotSpec], Field(min_length=1)]
    load: LoadSpec
    trajectory: TrajectorySpec = TrajectorySpec()
    controller: ControllerSpec = ControllerSpec()
    simulation: SimulationSpec = SimulationSpec()
    sensors: SensorSpec = SensorSpec()
    faults: FaultSpec = FaultSpec()
    outputs: OutputSpec = OutputSpec()

    def resolved(self) -> dict[str, Any]:
        """The scenario with every default filled in, as plain data (for scenario.toml)."""
        return _drop_none(self.model_dump(mode="json"))


LoadSpec.model_rebuild()


def _drop_none(value):
    if isinstance(value, dict):
        return {k: _drop_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, list):
        return [_drop_none(v) for v in value]
    return value
