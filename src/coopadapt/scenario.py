"""Scenario files (TOML): a validated description of one cooperative-manipulation run.

The schema is written with pydantic (a well-kept validation library): every key is typed,
unknown keys are refused, and an error names the key path, what was expected and what was
found. :func:`load_scenario` validates a file or a dict; :func:`build` turns a scenario into
the objects of a run (robots, system, true load, plant, controller, initial state, initial
estimates). Units: m, rad, kg, s, N, N m everywhere; rotations as roll-pitch-yaw (rad).
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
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

from coopadapt.control import (
    AdaptiveController,
    ControllerState,
    CostSum,
    Gains,
    JointLimitCost,
    ManipulabilityCost,
    QuadraticCost,
    Robust,
    Weighting,
)
from coopadapt.control.weighting import WEIGHTING_KINDS
from coopadapt.errors import CoopAdaptError
from coopadapt.model.library import BUILTIN_ROBOTS, load_robot
from coopadapt.model.load import RigidLoad
from coopadapt.model.robot import Robot
from coopadapt.model.system import CooperativeSystem
from coopadapt.plant import NoiseModel, Plant, PlantState, Sensors
from coopadapt.plant.faults import PlantFaults
from coopadapt.spatial import se3
from coopadapt.trajectory import Circle, FigureEight, Hold, Trajectory, Waypoints

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Scenario", "ScenarioError", "load_scenario", "build", "Built", "DEFAULT_SCENARIO"]

DEFAULT_SCENARIO = Path(__file__).with_name("scenarios") / "default.toml"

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


class RobotSpec(_Strict):
    """One arm: model, base, grasp and the controller's initial parameter error."""

    model: str = Field(description="built-in name or path to a .urdf")
    name: str | None = None
    base: Placement = Placement()
    grasp_frame: str | None = None
    grasp_offset: Placement = Placement()
    grasp_on_load: Placement | None = Field(
        None, description="grasp frame in the load frame; default: where it is at the guess"
    )
    initial_guess: list[float] | None = None
    locked_joints: list[str] = []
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


def _format_location(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not str(part).isidentifier():  # pydantic's union and type tags
            continue
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _describe(error: dict) -> str:
    """A pydantic error as 'expected ...' text that names the fix."""
    kind, msg, ctx = error["type"], error["msg"], error.get("ctx", {})
    if kind == "missing":
        return "missing: this key is required"
    if kind == "extra_forbidden":
        return "unknown key; check its spelling against the documented keys"
    if kind == "value_error":
        return msg.removeprefix("Value error, ")
    if kind in ("too_short", "too_long"):
        bound = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        word = "at least" if kind == "too_short" else "at most"
        return f"expected a list of {word} {bound} items"
    text = msg.removeprefix("Input should be ")
    if text.startswith(("greater", "less")):
        text = "a number " + text
    return "expected " + text


def load_scenario(source: str | Path | Mapping[str, Any]) -> Scenario:
    """Validate a scenario from a TOML file path or a dict; raise :class:`ScenarioError`."""
    if isinstance(source, Mapping):
        data = copy.deepcopy(dict(source))
        origin = None
    else:
        path = Path(source)
        if not path.is_file():
            raise ScenarioError("(file)", f"no scenario file at {str(path)!r}; check the path")
        try:
            data = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as err:
            raise ScenarioError("(file)", f"{path.name} is not valid TOML: {err}") from err
        origin = path.parent
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        first = err.errors()[0]
        found = first.get("input")
        if first["type"] in ("missing", "extra_forbidden") or (
            isinstance(found, dict | list) and len(repr(found)) > 60
        ):
            found = None
        raise ScenarioError(
            _format_location(first["loc"]), _describe(first), found, len(err.errors()) - 1
        ) from None
    if origin is not None:  # URDF paths are relative to the scenario file
        robots = []
        for spec in scenario.robots:
            if spec.model.endswith(".urdf") and not Path(spec.model).is_absolute():
                spec = spec.model_copy(update={"model": str(origin / spec.model)})
            robots.append(spec)
        scenario = scenario.model_copy(update={"robots": robots})
    return scenario


@dataclass
class Built:
    """Everything a run needs, built from a scenario."""

    scenario: Scenario
    system: CooperativeSystem
    load: RigidLoad
    plant: Plant
    controller: AdaptiveController
    initial_state: PlantState
    estimates: ControllerState
    sensors: Sensors
    control_period: float
    load_pose: pin.SE3
    load_change: tuple[float, RigidLoad] | None = None

    def warm_up(self) -> None:
        """Load the compiled kernels (from Numba's cache, or compile them) before a timed run.

        Two control periods of the closed loop from the initial state with sensors of its
        own, a trajectory sample inside its first leg and one grasp projection, results
        discarded; the scenario's own sensors (their noise and delay) are not touched, and a
        failure here is left for the run itself to report.
        """
        from coopadapt.errors import CoopAdaptError
        from coopadapt.sim import run_closed_loop

        try:
            run_closed_loop(
                self.plant,
                self.controller,
                self.initial_state,
                self.estimates,
                2 * self.control_period,
                self.control_period,
                sensors=Sensors(self.plant),
            )
            self.controller.trajectory.sample(0.5 * self.scenario.simulation.duration)
            state = self.initial_state
            self.plant._projector.project(state.q, state.qdot)
        except CoopAdaptError:
            pass

    def run(self, **options):
        """Run the closed loop of this scenario (see :func:`coopadapt.sim.run_closed_loop`)."""
        from coopadapt.sim import run_closed_loop

        return run_closed_loop(
            self.plant,
            self.controller,
            self.initial_state,
            self.estimates,
            self.scenario.simulation.duration,
            self.control_period,
            sensors=self.sensors,
            load_change=self.load_change,
            **options,
        )


def _robot(spec: RobotSpec, index: int) -> Robot:
    options = {}
    if spec.lengths is not None:
        options["lengths"] = spec.lengths
    if spec.masses is not None:
        options["masses"] = spec.masses
    if spec.model.endswith(".urdf"):
        options["locked_joints"] = spec.locked_joints
    try:
        return load_robot(
            spec.model,
            base=spec.base.se3(),
            grasp_frame=spec.grasp_frame,
            grasp_offset=spec.grasp_offset.se3(),
            label=spec.name or f"robot{index}",
            **options,
        )
    except CoopAdaptError as err:
        raise ScenarioError(f"robots[{index}]", str(err)) from err


def _trajectory(spec: TrajectorySpec, start: pin.SE3) -> Trajectory:
    def moved(w: WaypointSpec) -> pin.SE3:
        rot = se3(rpy=w.rpy).rotation
        return pin.SE3(rot @ start.rotation, start.translation + np.array(w.translation))

    axes = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[spec.plane]
    if spec.kind == "hold":
        return Hold(moved(spec.offset) if spec.offset else start)
    if spec.kind == "waypoints":
        times = [0.0] + [w.time for w in spec.waypoints]
        poses = [start] + [moved(w) for w in spec.waypoints]
        if spec.waypoints[0].time == 0.0:
            times, poses = times[1:], poses[1:]
        return Waypoints(tuple(times), tuple(poses))
    if spec.kind == "circle":
        return Circle(start, spec.radius, spec.period, axes, spec.ramp)
    return FigureEight(start, spec.size, spec.period, axes, spec.ramp)


def _costs(spec: ControllerSpec, robot: Robot, q0: np.ndarray, index: int):
    terms = []
    for c in spec.costs:
        if c.kind == "quadratic":
            if c.q_c == "initial":
                q_c = q0
            elif c.q_c == "mid_range":
                q_c = robot.neutral()
            else:
                q_c = np.array(c.q_c)
                if q_c.shape != (robot.nv,):
                    raise ScenarioError(
                        f"controller.costs (robot {index})",
                        f"q_c must have {robot.nv} values",
                        c.q_c,
                    )
            terms.append(QuadraticCost(q_c, weight=c.weight))
        elif c.kind == "joint_limits":
            terms.append(JointLimitCost(robot.lower_limits, robot.upper_limits, c.weight))
        else:
            terms.append(ManipulabilityCost(robot, c.weight))
    if not terms:
        return None
    return terms[0] if len(terms) == 1 else CostSum(tuple(terms))


def _squeeze(system: CooperativeSystem, newtons: float) -> np.ndarray:
    """Per grasp, a force of ``newtons`` towards the load frame origin (load-frame axes)."""
    m = system.task.dim
    out = np.zeros(m * system.n_robots)
    for i, g in enumerate(system.transform_grasp_to_load):
        r = g.translation.copy()
        if not system.task.is_full:
            r[2] = 0.0
        norm = np.linalg.norm(r)
        if norm > 1e-9:
            force = np.zeros(6)
            force[:3] = -newtons * r / norm
            out[i * m : (i + 1) * m] = system.task.select(force)
    return out


def build(scenario: Scenario) -> Built:
    """Robots, system, plant, controller, initial state and estimates of a scenario."""
    robots = [_robot(spec, i) for i, spec in enumerate(scenario.robots)]
    tasks = {r.task.name for r in robots}
    if len(tasks) > 1:
        raise ScenarioError(
            "robots", f"all robots must share one task space, found {sorted(tasks)}"
        )
    if scenario.task != "auto" and scenario.task not in tasks:
        raise ScenarioError("task", f"the robots' task is {tasks.pop()!r}", scenario.task)
    guesses = []
    for i, (robot, spec) in enumerate(zip(robots, scenario.robots, strict=True)):
        guess = robot.neutral() if spec.initial_guess is None else np.array(spec.initial_guess)
        if guess.shape != (robot.nv,):
            raise ScenarioError(
                f"robots[{i}].initial_guess",
                f"expected {robot.nv} joint values for {robot.name!r}",
                spec.initial_guess,
            )
        guesses.append(guess)
    q_guess = np.concatenate(guesses)
    datas = [r.create_data() for r in robots]
    grasp_poses = [r.grasp_pose(d, g) for r, d, g in zip(robots, datas, guesses, strict=True)]
    if scenario.load.pose is not None:
        load_pose = scenario.load.pose.se3()
    else:
        load_pose = pin.SE3(np.eye(3), np.mean([p.translation for p in grasp_poses], axis=0))
    grasps = tuple(
        spec.grasp_on_load.se3() if spec.grasp_on_load is not None else load_pose.actInv(pose)
        for spec, pose in zip(scenario.robots, grasp_poses, strict=True)
    )
    system = CooperativeSystem(tuple(robots), grasps)
    try:
        load = scenario.load.rigid_load()
        estimate = (scenario.load.estimate or scenario.load).rigid_load()
    except CoopAdaptError as err:
        raise ScenarioError("load", str(err)) from err
    sim = scenario.simulation
    period = 1.0 / sim.control_rate
    faults = scenario.faults
    limits = None
    if faults.torque_limits is True:
        limits = np.concatenate([r.effort_limits for r in robots]) * faults.torque_limit_scale
    elif isinstance(faults.torque_limits, list):
        limits = np.array(faults.torque_limits) * faults.torque_limit_scale
        if limits.shape != (system.nv,):
            raise ScenarioError(
                "faults.torque_limits", f"expected {system.nv} limits", faults.torque_limits
            )
    plant_faults = PlantFaults(
        torque_limits=limits,
        viscous_friction=faults.viscous_friction,
        coulomb_friction=faults.coulomb_friction,
        external_wrench=np.array(faults.external_wrench),
        external_frequency=faults.external_wrench_frequency,
    )
    plant = Plant(
        system, load, step=sim.plant_step or period, backend=sim.backend, faults=plant_faults
    )
    try:
        state = plant.initial_state(load_pose, q_guess)
    except CoopAdaptError as err:
        raise ScenarioError("robots", str(err)) from err
    c = scenario.controller
    m = system.task.dim
    gains = Gains(
        gamma=c.gamma,
        k_r=np.asarray(c.k_r, dtype=float),
        k_o=np.asarray(c.k_o, dtype=float),
        k_f=c.k_f,
        adaptation_robot=c.adaptation_robot,
        adaptation_load=c.adaptation_load,
        null_space_gain=c.null_space_gain,
    )
    for key, value, size in (("k_r", c.k_r, system.nv), ("k_o", c.k_o, m)):
        if isinstance(value, list) and len(value) != size:
            raise ScenarioError(
                f"controller.{key}", f"expected one number or {size} numbers", value
            )
    costs = [
        _costs(c, r, state.q[s], i)
        for i, (r, s) in enumerate(zip(robots, system.slices, strict=True))
    ]
    estimates = ControllerState(
        np.concatenate(
            [
                r.perturbed_parameters(spec.parameter_error, seed=i)
                for i, (r, spec) in enumerate(zip(robots, scenario.robots, strict=True))
            ]
        ),
        estimate.parameters,
    )
    controller = AdaptiveController(
        system,
        _trajectory(scenario.trajectory, load_pose),
        gains,
        Weighting(c.weighting.kind, c.weighting.rate, c.weighting.w_max),
        costs=costs,
        internal_force=_squeeze(system, c.squeeze),
        variant=c.variant,
        robust=Robust(**c.robust.model_dump()),
        reference_estimates=estimates,
    )
    sensors = Sensors(
        plant, NoiseModel(**scenario.sensors.model_dump()), delay=faults.measurement_delay
    )
    change = scenario.load.change
    load_change = None
    if change is not None:  # same geometry: the inertia scales with the mass
        scale = change.mass / load.mass
        load_change = (change.time, RigidLoad(change.mass, load.com, load.inertia_com * scale))
    return Built(
        scenario,
        system,
        load,
        plant,
        controller,
        state,
        estimates,
        sensors,
        period,
        load_pose,
        load_change,
    )
