"""The step figures: one controller step, one plant step, the Pinocchio floor, by k and n.

* ``controller_step_us``: one controller step (p50, p99, p999 over many states of a run);
* ``floor_us``: the Pinocchio calls that one controller step needs, timed alone: the floor
  that the Python overhead sits on (``overhead_ratio`` = p50 / floor);
* ``plant_step_us``: one RK4 plant step with the grasp check (and projection where needed),
  from states and torques of a run;
* ``controller_step_us_by_k``: k = 2, 3, 4, 8 Pandas around one load, and
  ``plant_step_us_by_k`` for the same systems (``controller_k8_over_k2``);
* ``controller_step_us_by_joints``: two planar arms of 3 to 8 links.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from coopadapt.bench.stats import percentiles, time_calls
from coopadapt.bench.systems import bench_load, controller_and_state, pandas_around_load
from coopadapt.model.library import planar_robot
from coopadapt.model.system import CooperativeSystem
from coopadapt.plant import Sensors
from coopadapt.sim import run_closed_loop
from coopadapt.spatial import se3

__all__ = ["measure", "describe", "controller_and_plant_step"]


def controller_and_plant_step(system, q, pose, load, n: int) -> tuple[dict, dict]:
    """Percentiles of ``n`` controller steps and of some plant steps, on states of a run."""
    plant, state, controller, estimates = controller_and_state(system, q, pose, load)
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
    return percentiles(samples), percentiles(plant_samples)


def floor_us(system, q, n: int) -> float:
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

    return float(np.median(time_calls(calls, n)) * 1e6)


def _planar_pair(links: int):
    """Two planar arms of ``links`` links facing each other, their joint angles and load pose."""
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
    pose = se3(0.5 * (tips[0] + tips[1]))
    return CooperativeSystem.from_configuration(arms, q_arm, pose), q_arm, pose


def measure(quick: bool = False) -> dict:
    """The step figures above, as a dict."""
    n = 300 if quick else 3000
    load = bench_load()
    out: dict = {}
    system, q, pose = pandas_around_load(2)
    out["controller_step_us"], out["plant_step_us"] = controller_and_plant_step(
        system, q, pose, load, n
    )
    out["floor_us"] = floor_us(system, q, n)
    out["overhead_ratio"] = out["controller_step_us"]["p50"] / out["floor_us"]
    by_k, plant_by_k = {}, {}
    for k in (2, 3, 4, 8):
        sys_k, q_k, pose_k = pandas_around_load(k)
        ctrl, plant_t = controller_and_plant_step(sys_k, q_k, pose_k, load, max(100, n // 5))
        by_k[str(k)], plant_by_k[str(k)] = ctrl["p50"], plant_t["p50"]
    out["controller_step_us_by_k"] = by_k
    out["plant_step_us_by_k"] = plant_by_k
    out["controller_k8_over_k2"] = by_k["8"] / by_k["2"]
    by_joints = {}
    for links in (3, 4, 6, 8):
        sys_j, q_j, pose_j = _planar_pair(links)
        ctrl, _ = controller_and_plant_step(sys_j, q_j, pose_j, load, max(100, n // 5))
        by_joints[str(links)] = ctrl["p50"]
    out["controller_step_us_by_joints"] = by_joints
    return out


def describe(result: dict) -> list[str]:
    """The step figures as table lines."""
    c, p = result["controller_step_us"], result["plant_step_us"]
    return [
        f"controller step (2 Pandas)     p50 {c['p50']:8.1f} us  p99 {c['p99']:8.1f} us  "
        f"p999 {c['p999']:8.1f} us",
        f"Pinocchio floor of that step   {result['floor_us']:8.1f} us  "
        f"(controller / floor = {result['overhead_ratio']:.1f})",
        f"plant step (RK4, 2 ms)         p50 {p['p50']:8.1f} us  p99 {p['p99']:8.1f} us",
        "controller step by k (us)      "
        + "  ".join(f"k={k}: {v:.0f}" for k, v in result["controller_step_us_by_k"].items())
        + f"   (k=8 / k=2 = {result['controller_k8_over_k2']:.2f})",
        "plant step by k (us)           "
        + "  ".join(f"k={k}: {v:.0f}" for k, v in result["plant_step_us_by_k"].items()),
        "controller step by joints (us) "
        + "  ".join(f"n={k}: {v:.0f}" for k, v in result["controller_step_us_by_joints"].items()),
    ]
