"""The two baselines: object impedance and the task-space QP, through the same loop and plant.

What could fail: the impedance law's sign or scale (the load must obey M_d e'' + D_d e' +
K_d e = 0 with exact parameters, to first order in the period), the QP's constraints (the
plant's own closed-chain solve must move the load at the task acceleration; torques must
stay within the limits when the limits bind), the wiring through the scenario file, the
loop and the verdicts.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import coopadapt as ca
from coopadapt.analysis import read_conditions
from coopadapt.control import (
    CONTROLLER_VARIANTS,
    AdaptiveController,
    Controller,
    Impedance,
    ObjectImpedanceController,
    QPSettings,
    QuadraticCost,
    TaskSpaceQPController,
    check_controller,
)
from coopadapt.errors import ParameterError
from coopadapt.kernels.nominal import chain_blocks, grasp_terms, load_terms
from coopadapt.plant import Plant, PlantState, Sensors
from coopadapt.plant.faults import PlantFaults
from coopadapt.scenario import ScenarioError, build, load_scenario
from coopadapt.sim import run_closed_loop
from coopadapt.spatial import se3
from coopadapt.trajectory import Hold
from systems import box_load, true_estimates, two_pandas, two_planar_arms, wrong_estimates

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
# every example scenario with a spatial task: the faults (and payload_change, planar_4r,
# figure1_ppp) are planar
SPATIAL = ("default", "baxter_box", "three_arms_plate", "tiago_arm_and_panda", "two_ur5")
BAR = ca.RigidLoad.box(1.0, (0.5, 0.05, 0.05))
# M_d = 2 so that a law that forgot M_d (D_d, K_d used as rates) shows; D_d/M_d = 40 1/s,
# K_d/M_d = 400 1/s^2: critically damped at 20 rad/s
IMPEDANCE = Impedance(mass=2.0, damping=80.0, stiffness=800.0)


def _system(name):
    if name == "pandas":
        system, q, pose = two_pandas()
        return system, q, pose, box_load(), pose * se3((0.02, 0.01, -0.01), rpy=(0.03, 0, 0.05))
    system, q, pose = two_planar_arms(4)
    return system, q, pose, BAR, pose * se3((0.02, 0.01, 0.0), rpy=(0, 0, 0.04))


def _impedance_residual(name: str, period: float) -> tuple[float, float]:
    """Max over a run of |d/dt dv + D/M dv + K/M e| (forward differences), and of |K/M e|.

    dv and e are rebuilt from the recorded poses and twists (the target is held, so
    ``dv = xdot`` and ``e = [p - p_d; log(R R_d^T)]``), not from the controller's signals.
    """
    system, q, pose, load, target = _system(name)
    plant = Plant(system, load, step=period)
    controller = ObjectImpedanceController(
        system, Hold(target), IMPEDANCE, costs=[QuadraticCost(q[s]) for s in system.slices]
    )
    log = run_closed_loop(
        plant, controller, plant.initial_state(pose, q), true_estimates(system, load), 0.3,
        period,
    )  # fmt: skip
    assert log.failure is None
    rows = list(system.task.rows)
    x = log.array("x")
    errors = []
    for pose7 in x:
        placed = pin.XYZQUATToSE3(pose7)
        e6 = np.r_[
            placed.translation - target.translation,
            pin.log3(placed.rotation @ target.rotation.T),
        ]
        errors.append(e6[rows])
    e = np.array(errors)
    dv = log.array("xd")[:, rows]
    residual = (dv[1:] - dv[:-1]) / period + 40.0 * dv[:-1] + 400.0 * e[:-1]
    return float(np.abs(residual).max()), float(np.abs(400.0 * e).max())


@pytest.mark.parametrize("name", ["planar", "pandas"])
def test_impedance_with_exact_parameters_gives_the_prescribed_error_dynamics(name):
    # measured: planar 8.7e-3 and 4.3e-3 m/s^2 (rad/s^2) at 2 and 1 ms (ratio 2.02), Pandas
    # 8.6e-3 and 4.2e-3 (ratio 2.04), against |K/M e| up to 16 and 20: first order in T. A
    # law without M_d (rates doubled), or with a flipped sign, misses by order 1 of the scale.
    coarse, scale = _impedance_residual(name, 2e-3)
    fine, _ = _impedance_residual(name, 1e-3)
    assert 1.8 < coarse / fine < 2.3
    assert coarse < 2e-3 * scale  # measured 5.5e-4 (planar), 4.3e-4 (Pandas) of the scale


def _sample_states(system, q, pose, load, n=4, seed=1):
    """Measurements at states off the rest: random joint velocities along the grasps."""
    rng = np.random.default_rng(seed)
    plant = Plant(system, load, step=2e-3)
    out = []
    for _ in range(n):
        state = plant.initial_state(pose, q, rng.uniform(-0.1, 0.1, system.task.dim))
        tau = plant.holding_torques(state, np.zeros(system.task.dim * system.n_robots))
        out.append((plant, state, Sensors(plant).measure(state, tau)))
    return out


@pytest.mark.parametrize("name", ["planar", "pandas"])
def test_qp_without_active_limits_reproduces_the_task_and_the_impedance_law(name):
    system, q, pose, load, target = _system(name)
    costs = [QuadraticCost(q[s] + 0.05) for s in system.slices]
    squeeze = np.tile(system.task.select(np.r_[5.0, 0, 0, 0, 0, 0]), system.n_robots)
    kwargs = {"costs": costs, "internal_force": squeeze, "k_f": 0.5, "null_space_gain": 2.0}
    impedance = ObjectImpedanceController(system, Hold(target), IMPEDANCE, **kwargs)
    qp = TaskSpaceQPController(system, Hold(target), QPSettings(kp=400.0, kd=40.0), **kwargs)
    exact = true_estimates(system, load)
    for plant, state, meas in _sample_states(system, q, pose, load):
        solution = qp.solve(meas, exact)
        # the plant's own closed-chain solve under the QP's torque moves the load at the
        # task acceleration: measured 3e-12 relative (pandas), tolerance 1e-8
        actual = plant.accelerations(state, solution.tau).load_acceleration
        scale = np.abs(solution.task_acceleration).max()
        np.testing.assert_allclose(actual, solution.task_acceleration, atol=1e-8 * scale)
        # the squeeze it asked for is the plant's internal wrench (with exact parameters)
        wrenches = plant.accelerations(state, solution.tau).wrenches
        terms = solution.terms
        internal = wrenches - terms.grasp_pinv @ (terms.grasp @ wrenches)
        np.testing.assert_allclose(internal, terms.internal_force_command, atol=1e-7)
        # and no limit active: the same torque as the closed-form impedance law (measured
        # 1.5e-11 N m of 50), a second implementation of the same inverse dynamics
        tau = impedance.compute(meas, exact).tau
        np.testing.assert_allclose(solution.tau, tau, atol=1e-8 * np.abs(tau).max())


def test_qp_torques_never_exceed_the_limits_where_they_bind():
    # two planar arms, the fault scenario's 28 N m limits lowered to 12 N m so that they
    # bind while the load is lifted: each sample's QP solution satisfies the closed chain
    # and stays within the limits (ProxQP's tolerance 1e-9), although the paper's law asks
    # for more
    system, q, pose = two_planar_arms(4)
    target = pose * se3((0.0, 0.08, 0.0))
    limits = np.full(system.nv, 12.0)
    qp = TaskSpaceQPController(system, Hold(target), QPSettings(), limits, k_f=0.5)
    plant = Plant(system, BAR, step=2e-3, faults=PlantFaults(torque_limits=limits))
    log = run_closed_loop(
        plant, qp, plant.initial_state(pose, q), wrong_estimates(system), 0.4, 2e-3,
        record_lyapunov=False,
    )  # fmt: skip
    assert log.failure is None
    tau = log.array("tau")
    np.testing.assert_array_equal(tau, log.array("tau_applied"))  # the plant never clipped
    assert np.abs(tau).max() == pytest.approx(12.0, abs=1e-9)  # and the limits bound
    sensors = Sensors(plant)
    binding = 0
    for i in range(0, len(log), 20):
        state = PlantState(log.rows[i]["t"], log.rows[i]["q"], log.rows[i]["qd"])
        solution = qp.solve(sensors.measure(state, tau[max(i - 1, 0)]), wrong_estimates(system))
        terms = solution.terms
        assert np.abs(solution.tau).max() <= 12.0 + 1e-8
        binding += np.abs(solution.tau).max() > 12.0 - 1e-6
        load_rows = terms.load_mass @ solution.load_acceleration + terms.load_bias
        np.testing.assert_allclose(load_rows, terms.grasp @ solution.wrenches, atol=1e-7)
        grasps = terms.grasp.T @ solution.load_acceleration + terms.grasp_drift
        np.testing.assert_allclose(terms.jacobian @ solution.joint_acceleration, grasps, atol=1e-7)
    assert binding >= 3  # measured 5 of 11 sampled states with a torque at its limit


def test_the_nominal_kernels_match_the_plain_formulas():
    system, q, pose = two_pandas()
    load = box_load()
    plant = Plant(system, load, step=2e-3)
    state = plant.initial_state(pose, q, np.array([0.05, -0.02, 0.03, 0.1, -0.2, 0.15]))
    meas = Sensors(plant).measure(state, np.zeros(system.nv))
    chain = ObjectImpedanceController(system, Hold(pose)).chain
    terms = chain.terms(meas, true_estimates(system, load))
    for robot, sl, i in zip(system.robots, system.slices, range(2), strict=True):
        data = robot.create_data()
        jac = robot.grasp_jacobian(data, meas.q[sl])
        block = slice(6 * i, 6 * i + 6)
        np.testing.assert_allclose(terms.jacobian[block, sl], jac, atol=1e-12)
        np.testing.assert_allclose(terms.jacobian_pinv[sl, block], np.linalg.pinv(jac), atol=1e-9)
        drift = robot.grasp_drift(data, meas.q[sl], meas.qdot[sl])  # Jdot qdot (Pinocchio)
        r = meas.load_rotation @ system.grasp_points[:, i]
        w = meas.load_twist[3:]
        centripetal = np.r_[np.cross(w, np.cross(w, r)), np.zeros(3)]
        np.testing.assert_allclose(terms.grasp_drift[block], centripetal - drift, atol=1e-10)
        np.testing.assert_allclose(
            terms.mass[sl, sl], robot.mass_matrix(data, meas.q[sl]), atol=1e-10
        )
    np.testing.assert_allclose(terms.grasp, system.grasp_matrix(meas.load_rotation), atol=1e-14)
    np.testing.assert_allclose(terms.load_mass, load.mass_matrix(meas.load_rotation), atol=1e-12)
    np.testing.assert_allclose(
        terms.load_bias,
        load.bias_wrench(meas.load_rotation, meas.load_twist, system.gravity),
        atol=1e-12,
    )
    # the kernels alone, on a singular Jacobian: the robot is named, not a NaN returned
    jac6 = np.zeros((6, system.nv))
    *_, singular = chain_blocks(
        jac6, jac6, meas.qdot, np.array([0, 7, 14]), np.arange(6), np.zeros((2, 3)),
        np.zeros(3), 1e-6,
    )  # fmt: skip
    assert singular == 0
    assert grasp_terms is not None and load_terms is not None


def test_every_controller_is_a_member_of_the_family():
    system, q, pose = two_planar_arms(3)
    for controller in (
        AdaptiveController(system, Hold(pose)),
        ObjectImpedanceController(system, Hold(pose)),
        TaskSpaceQPController(system, Hold(pose)),
    ):
        assert isinstance(controller, Controller)
        assert check_controller(controller) is controller
    assert not ObjectImpedanceController(system, Hold(pose)).has_lyapunov
    with pytest.raises(ParameterError, match="has_lyapunov"):
        check_controller(object())
    assert {"object_impedance", "task_space_qp", "adaptive"} <= set(CONTROLLER_VARIANTS)


def _spatial(name: str, variant: str, duration: float = 0.2) -> dict:
    from coopadapt.scenario.loading import read_toml

    path = ROOT / "scenarios" / f"{name}.toml"
    data = read_toml(path, lambda message: ScenarioError("(file)", message))
    for robot in data["robots"]:
        model = robot["model"]
        if model.endswith(".urdf") and not model.startswith("erd:"):
            robot["model"] = str(path.parent / model)
    data["controller"]["variant"] = variant
    data["simulation"]["duration"] = duration
    return data


@pytest.mark.parametrize("variant", ["object_impedance", "task_space_qp"])
@pytest.mark.parametrize("name", SPATIAL)
def test_both_baselines_run_on_every_spatial_example(name, variant):
    built = build(load_scenario(_spatial(name, variant)))
    assert built.controller.variant == variant and not built.crossed_limits
    log = built.run()
    assert log.failure is None and len(log) == 101
    assert np.all(np.isnan(log.array("V")))  # no Lyapunov function: NaN, not a number
    assert np.all(np.isfinite(log.array("tau")))
    assert log.array("grasp_residual").max() < 1e-9
    e = np.linalg.norm(log.array("e"), axis=1)
    assert e.max() < 0.05  # measured at most 2.2e-2 (two UR5s)


def test_a_baseline_run_records_its_parameters_and_its_verdicts(tmp_path):
    data = _spatial("default", "task_space_qp", 0.1)
    data["controller"]["qp"] = {"kp": 300.0, "kd": [35.0] * 6}
    result = ca.simulate(data, tmp_path / "run", report=False)
    cond = read_conditions(result.data.to_dict())
    assert cond["variant"] == "task_space_qp" and cond["has_lyapunov"] is False
    assert cond["qp"]["kp"] == [300.0] * 6 and cond["qp"]["kd"] == [35.0] * 6
    assert cond["qp"]["torque_limits"][:7] == [87.0] * 4 + [12.0] * 3  # the Panda's URDF
    claims = result.summary["claims"]
    for name in ("theorem1", "corollary1"):
        assert claims[name]["status"] == "not_applicable"
        assert "task_space_qp has no Lyapunov function" in claims[name]["reason"]
    assert "not the paper's law" in claims["proposition5"]["reason"]
    assert claims["theorem2"]["status"] in ("holds", "known_not_to_hold")  # judged


def test_a_baseline_sub_table_is_checked_against_the_task_rows():
    data = _spatial("default", "object_impedance")
    data["controller"]["impedance"] = {"stiffness": [400.0, 400.0]}
    with pytest.raises(ScenarioError, match=r"controller\.impedance\.stiffness.*6 numbers"):
        load_scenario(data)  # refused on reading (whichever variant runs), before any build
    data["controller"]["impedance"] = {"stifness": 400.0}
    with pytest.raises(ScenarioError, match="stifness"):
        load_scenario(data)
