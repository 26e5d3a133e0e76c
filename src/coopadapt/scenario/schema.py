"""The scenario schema (pydantic): every key typed, unknown keys refused, units in the names' docs.

This module holds the top table (:class:`Scenario`), the trajectory, faults, simulation,
sensors and outputs tables; the robots and the load are in :mod:`coopadapt.scenario.bodies`,
the controller in :mod:`coopadapt.scenario.controller_spec`, the shared types and errors in
:mod:`coopadapt.scenario.fields`; all re-exported here.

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

from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import (
    Field,
    model_validator,
)

from coopadapt.errors import shown
from coopadapt.scenario.bodies import (
    ChainSpec,
    InertiaSpec,
    LoadChange,
    LoadSpec,
    Placement,
    RobotSpec,
)
from coopadapt.scenario.controller_spec import (
    CompositeSpec,
    ControllerSpec,
    CostSpec,
    ImpedanceSpec,
    QPSpec,
    RobustSpec,
    WeightingSpec,
)
from coopadapt.scenario.fields import (
    LIMIT,
    MAX_CONTROL_RATE,
    MAX_PLANT_STEPS,
    NAME_LIMIT,
    ImmutableScenarioError,
    KeyedValueError,
    Name,
    NonNegative,
    Positive,
    Real,
    ScenarioError,
    StrictTable,
    Vec3,
)
from coopadapt.scenario.keys import DottedKeyError, flatten, set_key

__all__ = [
    "Scenario",
    "ScenarioError",
    "ImmutableScenarioError",
    "LIMIT",
    "NAME_LIMIT",
    "KeyedValueError",
    # the tables, one module per family (re-exported: ``coopadapt.scenario.schema.X``)
    "Placement",
    "ChainSpec",
    "RobotSpec",
    "InertiaSpec",
    "LoadSpec",
    "LoadChange",
    "WaypointSpec",
    "TrajectorySpec",
    "CostSpec",
    "WeightingSpec",
    "RobustSpec",
    "FaultSpec",
    "ImpedanceSpec",
    "QPSpec",
    "CompositeSpec",
    "ControllerSpec",
    "SimulationSpec",
    "SensorSpec",
    "OutputSpec",
    "Real",
    "Positive",
    "NonNegative",
    "Name",
    "Vec3",
    "MAX_PLANT_STEPS",
    "MAX_CONTROL_RATE",
]


class WaypointSpec(StrictTable):
    """A waypoint relative to the start pose: world translation (m), world rotation (rad)."""

    time: NonNegative = Field(description="when the load reaches this waypoint [s]")
    translation: Vec3 = Field(
        [0.0, 0.0, 0.0], description="translation from the start pose, world axes [m]"
    )
    rpy: Vec3 = Field([0.0, 0.0, 0.0], description="rotation from the start pose, world axes [rad]")


class TrajectorySpec(StrictTable):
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


class FaultSpec(StrictTable):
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


class SimulationSpec(StrictTable):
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


class SensorSpec(StrictTable):
    """Measurement noise (standard deviations) and biases; see :class:`NoiseModel`."""

    joint_position_std: NonNegative = Field(0.0, description="joint position noise [rad, m]")
    joint_velocity_std: NonNegative = Field(0.0, description="joint velocity noise [rad/s, m/s]")
    joint_velocity_bias: Real = Field(0.0, description="joint velocity bias [rad/s, m/s]")
    wrench_std: NonNegative = Field(0.0, description="wrist wrench noise [N, N m]")
    wrench_bias: Real = Field(0.0, description="wrist wrench bias [N, N m]")
    load_pose_std: NonNegative = Field(0.0, description="load position and rotation noise [m, rad]")
    load_twist_std: NonNegative = Field(0.0, description="load twist noise [m/s, rad/s]")
    seed: Annotated[int, Field(ge=0)] = Field(0, description="seed of the noise")


class OutputSpec(StrictTable):
    """What to write besides trajectory.h5, scenario.toml and summary.json."""

    report: bool = Field(True, description="write report.png")
    animate: bool = Field(False, description="write animation.mp4 (the robots' meshes)")


class Scenario(StrictTable):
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


def _drop_none(value):
    if isinstance(value, dict):
        return {k: _drop_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, list):
        return [_drop_none(v) for v in value]
    return value
