"""``coopadapt bench``: timings of the controller, the plant and a whole run, on this machine.

Everything is measured in the same process, side by side, so the ratios mean something:

* ``controller_step_us``: one controller step (p50, p99, p999 over many states of a run);
* ``floor_us``: the Pinocchio calls that one controller step needs, timed alone: the floor
  that the Python overhead sits on;
* ``plant_step_us``: one RK4 plant step with the grasp check (and projection where needed),
  from states and torques of a run;
* ``rtf_default``: simulated seconds per wall second of the default scenario, report excluded
  (the median of three runs, all in ``rtf_default_runs``),
  and ``default_us_per_period``: where each control period's time goes (sensors,
  controller, record, plant);
* ``controller_step_us_by_k``: k = 2, 3, 4, 8 Pandas around one load, and
  ``plant_step_us_by_k`` for the same systems;
* ``controller_step_us_by_joints``: two planar arms of 3 to 8 links;
* ``mujoco_step_us``: MuJoCo stepping the same two-Panda chain closed by weld constraints
  (soft, so not a replacement for the plant: a peer for speed), when MuJoCo is installed.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from coopadapt.control import AdaptiveController, ControllerState, Gains, QuadraticCost, Weighting
from coopadapt.model.library import load_robot, planar_robot, robot_data_path
from coopadapt.model.load import RigidLoad
from coopadapt.model.system import CooperativeSystem
from coopadapt.plant import Plant, Sensors
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario
from coopadapt.sim import run_closed_loop
from coopadapt.spatial import se3
from coopadapt.trajectory import Hold

__all__ = ["run_benchmarks"]

PANDA_Q0 = np.array([0.0, -0.4, 0.0, -2.2, 0.0, 1.8, 0.785])


def _percentiles(samples_s: list[float]) -> dict[str, float]:
    us = np.asarray(samples_s) * 1e6
    return {
        "p50": float(np.percentile(us, 50)),
        "p99": float(np.percentile(us, 99)),
        "p999": float(np.percentile(us, 99.9)),
        "n": int(us.size),
    }


def _time_calls(fn, n: int) -> list[float]:
    out = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return out


def _pandas_around_load(k: int):
    """K Pandas on a circle of radius 0.55 m facing the centre, hands down, and their load."""
    robots, guesses = [], []
    for i in range(k):
        angle = 2.0 * np.pi * i / k - np.pi / 2
        base = se3((0.55 * np.cos(angle), 0.55 * np.sin(angle), 0.0), rpy=(0, 0, angle + np.pi))
        robots.append(load_robot("panda", base=base, label=f"panda{i}"))
        guesses.append(PANDA_Q0)
    q = np.concatenate(guesses)
    tips = [r.grasp_pose(r.create_data(), PANDA_Q0).translation for r in robots]
    pose = se3(np.mean(tips, axis=0))
    return CooperativeSystem.from_configuration(robots, q, pose), q, pose


def _controller_and_state(system, q, pose, load):
    plant = Plant(system, load, step=2e-3)
    state = plant.initial_state(pose, q)
    costs = [QuadraticCost(q[s]) for s in system.slices]
    controller = AdaptiveController(
        system, Hold(pose * se3((0.02, 0.0, 0.03))), Gains(), Weighting(), costs=costs
    )
    estimates = ControllerState(
        np.concatenate([r.perturbed_parameters(0.3, seed=i) for i, r in enumerate(system.robots)]),
        RigidLoad.box(1.0, (0.2, 0.2, 0.1)).parameters,
    )
    return plant, state, controller, estimates


def _controller_step(system, q, pose, load, n: int) -> tuple[dict, dict]:
    plant, state, controller, estimates = _controller_and_state(system, q, pose, load)
    log = run_closed_loop(plant, controller, state, estimates, 0.2, 2e-3, record_lyapunov=False)
    sensors = Sensors(plant)
    meas = [sensors.measure(state, np.zeros(system.nv))]
    rng = np.random.default_rng(0)
    qs, qds = log.array("q"), log.array("qd")
    for i in rng.integers(0, len(qs), 20):  # measurements along the run
        meas.append(
            sensors.measure(
                type(state)(float(log.array("t")[i]), qs[i], qds[i]), log.array("tau")[i]
            )
        )
    samples = []
    for j in range(n):
        m = meas[j % len(meas)]
        start = time.perf_counter()
        controller.compute(m, estimates)
        samples.append(time.perf_counter() - start)
    # the plant from the run's own states and torques (each step starts at a new state, so
    # its first stage cannot share the grasp check's Pinocchio pass as it does in a run)
    states = [
        type(state)(float(t), q_i, qd_i)
        for t, q_i, qd_i in zip(log.array("t"), qs, qds, strict=True)
    ]
    taus = log.array("tau")
    plant_samples = []
    for j in range(max(50, n // 20)):
        i = j % (len(states) - 1)
        start = time.perf_counter()
        plant.step(states[i], taus[i], 2e-3)
        plant_samples.append(time.perf_counter() - start)
    return _percentiles(samples), _percentiles(plant_samples)


def _floor_us(system, q, n: int) -> float:
    """The Pinocchio calls of one controller step, timed alone (us).

    One pass on the robots' stacked model each: joint Jacobians and their rates, the grasp
    placements, and the two regressors of the polarised Y_r.
    """
    stacked = system.stacked_model()
    model, data = stacked.model, stacked.model.createData()
    v = np.full(system.nv, 0.1)

    def calls():
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        for frame in stacked.grasp_frame_ids:
            pin.updateFramePlacement(model, data, frame)
        pin.computeJointTorqueRegressor(model, data, q, v, v)
        pin.computeJointTorqueRegressor(stacked.weightless, data, q, v, v)

    return float(np.median(_time_calls(calls, n)) * 1e6)


def _mujoco_step_us(n: int) -> dict:
    """MuJoCo stepping two Pandas welded to a free box (the same geometry), or why not."""
    try:
        import mujoco
    except ImportError:
        return {"us": None, "note": "mujoco is not installed (pip install '.[test]')"}
    import tempfile
    import xml.etree.ElementTree as ET

    tree = ET.parse(robot_data_path() / "panda_description/urdf/panda.urdf")
    for link in tree.getroot().iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "panda.urdf"
        tree.write(path)
        spec = mujoco.MjSpec()
        spec.option.timestep = 2e-3
        for i, (y, yaw) in enumerate(((-0.55, np.pi / 2), (0.55, -np.pi / 2))):
            arm = mujoco.MjSpec.from_file(str(path))
            frame = spec.worldbody.add_frame(
                pos=[0.0, y, 0.0], quat=[np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
            )
            frame.attach_body(arm.body("panda_link0"), f"r{i}_", "")
        box = spec.worldbody.add_body(name="box", pos=[0.0, 0.0, 0.44])
        box.add_freejoint()
        box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.075, 0.116, 0.05], mass=2.5)
        for i in range(2):
            spec.add_equality(
                type=mujoco.mjtEq.mjEQ_WELD,
                name1=f"r{i}_panda_hand",
                name2="box",
                objtype=mujoco.mjtObj.mjOBJ_BODY,
            )
        model = spec.compile()
    data = mujoco.MjData(model)
    q0 = np.r_[PANDA_Q0, 0.0, 0.0]
    for i in range(2):
        data.qpos[9 * i : 9 * i + 9] = q0
    mujoco.mj_forward(model, data)
    samples = _time_calls(lambda: mujoco.mj_step(model, data), n)
    return {
        "us": float(np.median(samples) * 1e6),
        "note": "two Pandas (fingers free) and a box, weld equality constraints, 2 ms step",
    }


def run_benchmarks(quick: bool = False) -> dict:
    """All the figures above, as a dict (see the module docstring for the keys)."""
    n = 300 if quick else 3000
    load = RigidLoad.box(2.5, (0.15, 0.232, 0.1), com=(0.01, 0.0, -0.01))
    out: dict = {
        "machine": {
            "python": __import__("sys").version.split()[0],
            "pinocchio": pin.__version__,
            "numpy": np.__version__,
            "numba": __import__("numba").__version__,
        }
    }
    system, q, pose = _pandas_around_load(2)
    out["controller_step_us"], out["plant_step_us"] = _controller_step(system, q, pose, load, n)
    out["floor_us"] = _floor_us(system, q, n)
    out["overhead_ratio"] = out["controller_step_us"]["p50"] / out["floor_us"]
    scenario = load_scenario(DEFAULT_SCENARIO)
    if quick:
        scenario = scenario.model_copy(
            update={"simulation": scenario.simulation.model_copy(update={"duration": 1.0})}
        )
    runs = []  # (wall, timings) of repeated runs: this machine's timings vary by some 10 %
    for _ in range(1 if quick else 3):
        built = build(scenario)
        timings: dict[str, float] = {}
        start = time.perf_counter()
        built.run(timings=timings)
        runs.append((time.perf_counter() - start, timings))
    runs.sort(key=lambda run: run[0])
    wall, timings = runs[len(runs) // 2]  # the median run
    out["rtf_default"] = scenario.simulation.duration / wall
    out["rtf_default_runs"] = [scenario.simulation.duration / w for w, _ in runs]
    out["default_wall_s"] = wall
    out["default_duration_s"] = scenario.simulation.duration
    periods = round(scenario.simulation.duration * scenario.simulation.control_rate) + 1
    out["default_us_per_period"] = {
        part: seconds / periods * 1e6 for part, seconds in timings.items()
    } | {"total": wall / periods * 1e6}
    by_k, plant_by_k = {}, {}
    for k in (2, 3, 4, 8):
        sys_k, q_k, pose_k = _pandas_around_load(k)
        ctrl, plant_t = _controller_step(sys_k, q_k, pose_k, load, max(100, n // 5))
        by_k[str(k)], plant_by_k[str(k)] = ctrl["p50"], plant_t["p50"]
    out["controller_step_us_by_k"] = by_k
    out["plant_step_us_by_k"] = plant_by_k
    out["controller_k8_over_k2"] = by_k["8"] / by_k["2"]
    by_joints = {}
    for links in (3, 4, 6, 8):
        lengths = [0.9 / links] * links
        masses = [1.0] * links
        arms = [
            planar_robot(lengths, masses, base=se3((x, 0.0, 0.0), rpy=(0, 0, yaw)), name=f"arm{i}")
            for i, (x, yaw) in enumerate(((-0.5, 0.0), (0.5, np.pi)))
        ]
        q_left = np.full(links, 0.9 / links) * np.r_[2.0, -np.ones(links - 1)]
        q_arm = np.r_[q_left, -q_left]
        tips = [
            a.grasp_pose(a.create_data(), q_arm[s]).translation
            for a, s in zip(arms, (slice(0, links), slice(links, 2 * links)), strict=True)
        ]
        pose_j = se3(0.5 * (tips[0] + tips[1]))
        sys_j = CooperativeSystem.from_configuration(arms, q_arm, pose_j)
        ctrl, _ = _controller_step(sys_j, q_arm, pose_j, load, max(100, n // 5))
        by_joints[str(links)] = ctrl["p50"]
    out["controller_step_us_by_joints"] = by_joints
    out["mujoco_step_us"] = _mujoco_step_us(n)
    if out["mujoco_step_us"]["us"]:
        out["plant_over_mujoco"] = out["plant_step_us"]["p50"] / out["mujoco_step_us"]["us"]
    return out


def sweep_scaling(sweep_file: str | Path) -> dict:
    """The same sweep on 1 and 2 LocalCluster workers: wall times and parallel efficiency."""
    import tempfile

    from coopadapt.sweep import load_sweep, run_sweep

    spec = load_sweep(sweep_file)
    walls = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            rows = run_sweep(spec, Path(tmp) / "sweep", workers=workers)
            walls[str(workers)] = time.perf_counter() - start
    return {
        "file": str(sweep_file),
        "cases": len(rows),
        "wall_s_by_workers": walls,
        "speedup": walls["1"] / walls["2"],
        "parallel_efficiency": walls["1"] / (2.0 * walls["2"]),
    }


def format_table(result: dict) -> str:
    """The benchmark figures as a short table."""
    c, p = result["controller_step_us"], result["plant_step_us"]
    lines = [
        f"controller step (2 Pandas)     p50 {c['p50']:8.1f} us  p99 {c['p99']:8.1f} us  "
        f"p999 {c['p999']:8.1f} us",
        f"Pinocchio floor of that step   {result['floor_us']:8.1f} us  "
        f"(controller / floor = {result['overhead_ratio']:.1f})",
        f"plant step (RK4, 2 ms)         p50 {p['p50']:8.1f} us  p99 {p['p99']:8.1f} us",
        f"default scenario               {result['default_duration_s']:.1f} s simulated in "
        f"{result['default_wall_s']:.2f} s: real-time factor {result['rtf_default']:.2f} (median; "
        + ", ".join(f"{r:.2f}" for r in result["rtf_default_runs"])
        + ")",
        "  per control period (us)      "
        + "  ".join(f"{k} {v:.0f}" for k, v in result["default_us_per_period"].items()),
        "controller step by k (us)      "
        + "  ".join(f"k={k}: {v:.0f}" for k, v in result["controller_step_us_by_k"].items())
        + f"   (k=8 / k=2 = {result['controller_k8_over_k2']:.2f})",
        "plant step by k (us)           "
        + "  ".join(f"k={k}: {v:.0f}" for k, v in result["plant_step_us_by_k"].items()),
        "controller step by joints (us) "
        + "  ".join(f"n={k}: {v:.0f}" for k, v in result["controller_step_us_by_joints"].items()),
    ]
    sweep = result.get("sweep")
    if sweep:
        w = sweep["wall_s_by_workers"]
        lines.append(
            f"sweep of {sweep['cases']} cases           1 worker {w['1']:.1f} s, "
            f"2 workers {w['2']:.1f} s: speed-up {sweep['speedup']:.2f}, parallel "
            f"efficiency {sweep['parallel_efficiency']:.2f}"
        )
    mj = result["mujoco_step_us"]
    if mj["us"]:
        lines.append(
            f"MuJoCo peer step               {mj['us']:8.1f} us  (plant / MuJoCo = "
            f"{result['plant_over_mujoco']:.1f}; {mj['note']})"
        )
    else:
        lines.append(f"MuJoCo peer step               n/a ({mj['note']})")
    return "\n".join(lines)


def write_json(result: dict, path: Path) -> None:
    """Write the figures as JSON."""
    Path(path).write_text(json.dumps(result, indent=2) + "\n")
