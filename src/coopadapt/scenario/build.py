"""From a validated scenario to the objects of a run: robots, system, plant, controller, state."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coopadapt.analysis.gain_limits import check_gains
from coopadapt.control import (
    AdaptiveController,
    Composite,
    CompositeController,
    Controller,
    ControllerState,
    CostSum,
    Gains,
    Impedance,
    JointLimitCost,
    ManipulabilityCost,
    ObjectImpedanceController,
    QPSettings,
    QuadraticCost,
    Robust,
    TaskSpaceQPController,
    Weighting,
)
from coopadapt.errors import (
    CoopAdaptError,
    KinematicsError,
    LockedJointError,
    ParameterError,
    UnknownFrameError,
    UnknownRobotError,
    UrdfNotFoundError,
    shown,
)
from coopadapt.model.library import load_robot
from coopadapt.model.load import RigidLoad
from coopadapt.model.robot import Robot
from coopadapt.model.start import find_start
from coopadapt.model.system import CooperativeSystem, check_redundancy
from coopadapt.notices import held_notices
from coopadapt.plant import NoiseModel, Plant, PlantState, Sensors
from coopadapt.plant.faults import PlantFaults
from coopadapt.scenario.sanity import check_scene
from coopadapt.scenario.schema import (
    ControllerSpec,
    LoadSpec,
    RobotSpec,
    Scenario,
    ScenarioError,
    TrajectorySpec,
    WaypointSpec,
)
from coopadapt.spatial import se3
from coopadapt.trajectory import Circle, FigureEight, Hold, Trajectory, Waypoints

__all__ = ["build", "Built"]

_log = logging.getLogger("coopadapt.scenario.build")


@dataclass
class Built:
    """Everything a run needs, built from a scenario."""

    scenario: Scenario
    system: CooperativeSystem
    load: RigidLoad
    plant: Plant
    controller: Controller
    initial_state: PlantState
    estimates: ControllerState
    sensors: Sensors
    control_period: float
    load_pose: pin.SE3
    load_change: tuple[float, RigidLoad] | None = None
    crossed_limits: tuple[str, ...] = ()  # the gains' crossed sampled-loop limits (warned)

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
            crossed_limits=self.crossed_limits,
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
        if spec.chain is not None:
            options["chain"] = (spec.chain.root, spec.chain.tip)
    elif spec.chain is not None:
        raise ScenarioError(
            f"robots[{index}].chain",
            f"a chain cuts an arm out of a URDF, and {spec.model!r} is a built-in robot; "
            "give its URDF as the model (coopadapt robots shows its file)",
        )
    try:
        robot = load_robot(
            spec.model,
            base=spec.base.se3(),
            grasp_frame=spec.grasp_frame,
            grasp_offset=spec.grasp_offset.se3(),
            label=spec.name or f"robot{index}",
            **options,
        )
        spare = check_redundancy(robot)
    except CoopAdaptError as err:
        raise ScenarioError(_robot_key(err, index), str(err)) from err
    if spare == 0:
        _log.info(
            "robot %r has %d joints for the %d rows of the %s task: no redundancy, so no "
            "self-motion (the redundancy costs and Proposition 5 have nothing to act on)",
            robot.name,
            robot.nv,
            robot.task.dim,
            robot.task.name,
        )
    return robot


def _facing_point(load: LoadSpec, pose: pin.SE3, point: np.ndarray) -> np.ndarray:
    """The centre of the load's face that the line from its centre to ``point`` crosses.

    Faces of the box, or of a cylinder's bounding box; a custom load has no faces: its frame
    origin (world, m).
    """
    if load.shape == "box":
        half = 0.5 * np.array(load.size)
    elif load.shape == "cylinder":
        half = np.full(3, load.radius)
        half["xyz".index(load.axis)] = 0.5 * load.length
    else:
        return pose.translation.copy()
    local = pose.actInv(np.asarray(point, dtype=float))
    axis = int(np.argmax(np.abs(local) / half))
    centre = np.zeros(3)
    centre[axis] = np.copysign(half[axis], local[axis])
    return pose.act(centre)


def _initial_guess(scenario: Scenario, robot: Robot, index: int) -> np.ndarray:
    """The robot's initial guess, given or found (:func:`coopadapt.model.start.find_start`)."""
    spec = scenario.robots[index]
    key = f"robots[{index}].initial_guess"
    if spec.initial_guess is not None:
        guess = np.array(spec.initial_guess, dtype=float)
        if guess.shape != (robot.nv,):
            raise ScenarioError(
                key,
                f"expected {robot.nv} joint values for {robot.name!r} "
                f"({', '.join(robot.joint_names)})",
                spec.initial_guess,
            )
        return guess
    target = point = None
    if scenario.load.pose is not None:
        load_pose = scenario.load.pose.se3()
        if spec.grasp_on_load is not None:
            target = load_pose * spec.grasp_on_load.se3()
            aim = "reaches its grasp_on_load"
        else:
            shoulder = robot.model.jointPlacements[1].translation
            point = _facing_point(scenario.load, load_pose, shoulder)
            aim = (
                "its grasp reaches the centre of the load's face towards its first joint, "
                f"{np.round(point, 3).tolist()} m"
            )
    else:
        aim = "the load starts between the grasps"
    try:
        start = find_start(robot, target=target, point=point)
    except CoopAdaptError as err:
        raise ScenarioError(key, f"not given, and {err}") from err
    _log.info(
        "robot %r: no initial_guess given; chose q = %s (%s; smallest singular value of its "
        "grasp Jacobian %.3g)",
        robot.name,
        np.round(start.q, 4).tolist(),
        aim,
        start.sigma_min,
    )
    return start.q


def _robot_key(err: CoopAdaptError, index: int) -> str:
    """The scenario key of robot ``index`` that a model error is about."""
    key = f"robots[{index}]"
    if isinstance(err, UnknownFrameError):
        return f"{key}.locked_joints" if err.kind == "joint" else f"{key}.grasp_frame"
    if isinstance(err, LockedJointError):
        return f"{key}.locked_joints.{err.joint}"
    if isinstance(err, UrdfNotFoundError | UnknownRobotError):
        return f"{key}.model"
    if isinstance(err, ParameterError) and err.name == "grasp_frame":
        return f"{key}.grasp_frame"
    return key


def _initial_state(plant: Plant, load_pose: pin.SE3, q_guess: np.ndarray, scenario: Scenario):
    """The closed initial state (Pinocchio IK), an error naming the robot that cannot close."""
    try:
        return plant.initial_state(load_pose, q_guess)
    except KinematicsError as err:
        names = [spec.name or f"robot{i}" for i, spec in enumerate(scenario.robots)]
        robot = getattr(err, "robot", None)
        key = f"robots[{names.index(robot)}]" if robot in names else "robots"
        raise ScenarioError(key, str(err)) from err
    except CoopAdaptError as err:
        raise ScenarioError("robots", str(err)) from err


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
            elif c.q_c == "mid_range":  # unbounded joints: where they start
                q_c = np.where(robot.bounded, robot.neutral(), q0)
            else:
                q_c = np.array(c.q_c)
                if q_c.shape != (robot.nv,):
                    raise ScenarioError(
                        f"controller.costs[{spec.costs.index(c)}].q_c",
                        f"expected {robot.nv} joint values, one per joint of robot "
                        f"{shown(robot.name)}",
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


_PER_ROW = {"impedance": ("mass", "damping", "stiffness"), "qp": ("kp", "kd")}


def _per_row(c: ControllerSpec, table: str, key: str, size: int) -> np.ndarray:
    """A baseline sub-table's per-row value as an array, or the error naming its key."""
    value = getattr(getattr(c, table), key)
    if isinstance(value, list) and len(value) != size:
        raise ScenarioError(
            f"controller.{table}.{key}", f"expected one number or {size} numbers", value
        )
    return np.asarray(value, dtype=float)


def _baseline(c: ControllerSpec, system, trajectory, costs, squeeze, limits) -> Controller:
    """The object-impedance or task-space QP baseline of a scenario's controller table."""
    m = system.task.dim
    common = {
        "costs": costs,
        "internal_force": squeeze,
        "k_f": c.k_f,
        "null_space_gain": c.null_space_gain,
    }
    if c.variant == "object_impedance":
        spec = c.impedance
        impedance = Impedance(
            *(_per_row(c, "impedance", key, m) for key in _PER_ROW["impedance"]),
            self_motion_gain=spec.self_motion_gain,
        )
        return ObjectImpedanceController(system, trajectory, impedance, **common)
    spec = c.qp
    settings = QPSettings(
        *(_per_row(c, "qp", key, m) for key in _PER_ROW["qp"]),
        **spec.model_dump(exclude=set(_PER_ROW["qp"])),
    )
    if limits is None:  # the actuators' own limits (a URDF without them: none)
        limits = np.concatenate([r.effort_limits for r in system.robots])
        limits = np.where(np.isfinite(limits) & (limits > 0.0), limits, np.inf)
    return TaskSpaceQPController(system, trajectory, settings, limits, **common)


def build(scenario: Scenario) -> Built:
    """Robots, system, plant, controller, initial state and estimates of a scenario.

    Its notices (choices made, doubtful inputs) are logged once the scenario is accepted;
    a refusal (:class:`ScenarioError`) comes alone (:func:`coopadapt.notices.held_notices`).
    """
    with held_notices():
        return _build(scenario)


def _build(scenario: Scenario) -> Built:
    robots = [_robot(spec, i) for i, spec in enumerate(scenario.robots)]
    tasks = {r.task.name for r in robots}
    if len(tasks) > 1:
        other = next(i for i, r in enumerate(robots) if r.task.name != robots[0].task.name)
        raise ScenarioError(
            f"robots[{other}].model",
            f"all robots must share one task space: robots[0] moves in the "
            f"{robots[0].task.name!r} task, robots[{other}] in the {robots[other].task.name!r}",
        )
    if scenario.task != "auto" and scenario.task not in tasks:
        raise ScenarioError("task", f"the robots' task is {tasks.pop()!r}", scenario.task)
    guesses = [_initial_guess(scenario, robot, i) for i, robot in enumerate(robots)]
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
    state = _initial_state(plant, load_pose, q_guess, scenario)
    check_scene(scenario, system, state.q)  # warnings only: grasps off the body, collisions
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
        k_i=c.k_i,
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
    trajectory = _trajectory(scenario.trajectory, load_pose)
    if c.variant in (*AdaptiveController.VARIANTS, *CompositeController.LAW_VARIANTS):
        law = dict(variant=c.variant)  # the composite law is its own class (control.composite)
        if c.variant == "composite":
            law = dict(composite=Composite(**c.composite.model_dump()))
        controller = (CompositeController if c.variant == "composite" else AdaptiveController)(
            system,
            trajectory,
            gains,
            Weighting(c.weighting.kind, c.weighting.rate, c.weighting.w_max),
            costs=costs,
            internal_force=_squeeze(system, c.squeeze),
            robust=Robust(**c.robust.model_dump()),
            reference_estimates=estimates,
            control_period=period,
            **law,
        )
    else:
        controller = _baseline(c, system, trajectory, costs, _squeeze(system, c.squeeze), limits)
    sensors = Sensors(
        plant, NoiseModel(**scenario.sensors.model_dump()), delay=faults.measurement_delay
    )
    change = scenario.load.change
    load_change = None
    if change is not None:  # same geometry: the inertia scales with the mass
        scale = change.mass / load.mass
        load_change = (change.time, RigidLoad(change.mass, load.com, load.inertia_com * scale))
    built = Built(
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
    built.crossed_limits = tuple(check_gains(built))  # warnings: gains beyond their limits
    return built
