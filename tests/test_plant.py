"""The closed-chain plant: energy, static hold, grasp residual, closure and failure reports."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import coopadapt as ca
from coopadapt.errors import DivergenceError, SingularJacobianError, UnreachablePoseError
from coopadapt.model.system import CooperativeSystem
from coopadapt.plant import NoiseModel, Plant, PlantState, Sensors
from coopadapt.spatial import se3
from systems import box_load, two_pandas, two_planar_arms

HANGING_Q_LEFT = np.array([-1.9, 0.3, 0.4, 0.3])  # rad: two 4R arms hanging, holding a box


def hanging_planar_system():
    """Two 4R arms hanging from bases 1 m apart, a box held below: at rest under gravity."""
    lengths, masses = [0.4, 0.35, 0.3, 0.2], [2.0, 1.5, 1.0, 0.5]
    left = ca.planar_robot(lengths, masses, base=se3((-0.5, 0, 0)), name="left")
    right = ca.planar_robot(lengths, masses, base=se3((0.5, 0, 0), rpy=(0, 0, np.pi)), name="right")
    q = np.r_[HANGING_Q_LEFT, -HANGING_Q_LEFT]
    tips = [
        r.grasp_pose(r.create_data(), q[s]).translation
        for r, s in zip((left, right), (slice(0, 4), slice(4, 8)), strict=True)
    ]
    load_pose = se3(0.5 * (tips[0] + tips[1]))
    return CooperativeSystem.from_configuration([left, right], q, load_pose), q, load_pose


def _energy_drift(system, q, load_pose, twist, step, duration):
    plant = Plant(system, box_load(), step=step)
    state = plant.initial_state(load_pose, q, twist)
    e0 = plant.energy(state)
    end = plant.advance(state, np.zeros(system.nv), duration)
    return abs(plant.energy(end) - e0) / abs(e0), plant.grasp_residual(end)


def test_energy_is_conserved_at_rest_under_gravity_and_error_falls_at_fourth_order():
    # 0.5 s of free swing: the right arm passes within sigma_min = 1e-3 of its straight
    # (singular) configuration at t = 0.58 s, where the plant stops (assumption A4).
    # Measured: fine 5.7e-10, coarse / fine 15.3.
    system, q, load_pose = hanging_planar_system()
    coarse, _ = _energy_drift(system, q, load_pose, None, 4e-3, 0.5)
    fine, residual = _energy_drift(system, q, load_pose, None, 2e-3, 0.5)
    assert fine < 1e-6
    assert residual < 1e-12
    # order 4: halving the step divides the error by 16; allow for the constant's variation
    assert coarse / fine > 10.0


def test_energy_is_conserved_for_two_pandas_moving_without_gravity():
    system, q, load_pose = two_pandas(gravity=np.zeros(3))
    twist = np.array([0.1, -0.05, 0.08, 0.3, -0.2, 0.4])  # m/s, rad/s
    drift, residual = _energy_drift(system, q, load_pose, twist, 2e-3, 2.0)
    assert drift < 1e-6
    assert residual < 1e-12


def test_energy_error_falls_at_fourth_order_without_gravity():
    system, q, load_pose = two_planar_arms(4, gravity=np.zeros(3))
    twist = np.array([0.3, -0.2, 0.5])
    coarse, _ = _energy_drift(system, q, load_pose, twist, 8e-3, 1.0)
    fine, _ = _energy_drift(system, q, load_pose, twist, 4e-3, 1.0)
    assert 10.0 < coarse / fine < 40.0


@pytest.mark.parametrize("squeeze", [0.0, 10.0, 40.0], ids=["no-squeeze", "10N", "40N"])
def test_static_hold_keeps_still_with_the_chosen_internal_force(squeeze):
    system, q, load_pose = two_pandas()
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    # squeeze along the line between the grasps (world y), moments zero
    wanted = np.r_[0.0, squeeze, 0.0, 0.0, 0.0, 0.0, 0.0, -squeeze, 0.0, 0.0, 0.0, 0.0]
    tau = plant.holding_torques(state, wanted)
    acc = plant.accelerations(state, tau)
    np.testing.assert_allclose(acc.qdd, 0.0, atol=1e-9)
    grasp = system.grasp_matrix(load_pose.rotation)
    g_pinv = ca.grasp_matrix_pinv(grasp)
    internal = ca.internal_force_projector(grasp, g_pinv) @ acc.wrenches
    np.testing.assert_allclose(internal, wanted, atol=1e-8)
    # the load's weight is carried: G F_e = G_l (the robots push up with m g)
    weight = plant.load.gravity_wrench(load_pose.rotation, system.gravity)
    np.testing.assert_allclose(grasp @ acc.wrenches, weight, atol=1e-9)
    assert weight[2] == pytest.approx(2.5 * 9.81)
    end = plant.advance(state, tau, 0.5)
    assert np.abs(end.q - state.q).max() < 1e-9
    assert np.abs(end.qdot).max() < 1e-8


def test_grasp_residual_stays_below_1e_9_over_20_s_of_driven_motion():
    system, q, load_pose = two_planar_arms(4)
    plant = Plant(system, box_load(), step=5e-3)
    state = plant.initial_state(load_pose, q)
    worst, moved = 0.0, 0.0
    for _ in range(1000):  # 20 s in 20 ms periods: gravity held, damped, pushed sinusoidally
        hold = plant.holding_torques(state, np.zeros(6))
        tau = hold - 0.5 * state.qdot + 1.5 * np.sin(0.7 * state.t + np.arange(system.nv))
        state = plant.advance(state, tau, 0.02)
        worst = max(worst, plant.grasp_residual(state))
        moved = max(moved, np.abs(state.q - q).max())
    assert state.t == pytest.approx(20.0)
    assert worst < 1e-9
    assert moved > 0.05  # it really moved


def test_non_finite_state_is_reported_not_propagated():
    system, q, load_pose = two_planar_arms(3)
    plant = Plant(system, box_load(), step=1e-3)
    state = plant.initial_state(load_pose, q)
    with pytest.raises(DivergenceError, match="non-finite") as err:
        plant.advance(state, np.full(system.nv, np.nan), 0.01)
    assert err.value.time == 0.0
    broken = PlantState(0.0, state.q, np.full(system.nv, 1e200))
    with pytest.raises(DivergenceError, match="at t = 0.001 s"):
        plant.advance(broken, np.zeros(system.nv), 0.001)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reachable_poses_close_to_1e_12(seed):
    system, q, load_pose = two_pandas()
    rng = np.random.default_rng(seed)
    moved = load_pose * se3(rng.uniform(-0.05, 0.05, 3), rpy=rng.uniform(-0.2, 0.2, 3))
    q_closed = system.close(moved, q + rng.uniform(-0.1, 0.1, q.size))
    datas = system.create_data()
    for robot, data, s, target in zip(
        system.robots, datas, system.slices, system.grasp_targets(moved), strict=True
    ):
        pose = robot.grasp_pose(data, q_closed[s])
        assert np.abs(pose.translation - target.translation).max() < 1e-12
        assert np.abs(pin.log3(pose.rotation @ target.rotation.T)).max() < 1e-12
        assert np.all(q_closed[s] >= robot.lower_limits)
        assert np.all(q_closed[s] <= robot.upper_limits)


def test_unreachable_pose_names_the_robot():
    system, q, load_pose = two_pandas()
    far = load_pose * se3((0.0, 0.0, 2.0))
    with pytest.raises(UnreachablePoseError) as err:
        system.close(far, q)
    assert err.value.robot == "left"
    assert "robot 'left' cannot reach its grasp pose" in str(err.value)


def test_singular_start_is_reported():
    arm = ca.planar_robot([0.5, 0.5, 0.5, 0.5], [1.0] * 4, name="stretched")
    system = CooperativeSystem((arm,), (pin.SE3.Identity(),))
    tip = arm.grasp_pose(arm.create_data(), np.zeros(4))  # fully stretched: rank 2 of 3
    with pytest.raises(SingularJacobianError) as err:
        system.close(tip, np.zeros(4))
    assert err.value.robot == "stretched" and err.value.sigma_min < 1e-3


def test_sensors_are_exact_by_default_and_noise_is_seeded():
    system, q, load_pose = two_planar_arms(3)
    plant = Plant(system, box_load())
    state = plant.initial_state(load_pose, q, np.array([0.1, 0.0, 0.2]))
    tau = plant.holding_torques(state, np.zeros(6))
    exact = Sensors(plant).measure(state, tau)
    np.testing.assert_array_equal(exact.q, state.q)
    np.testing.assert_allclose(exact.load_twist, [0.1, 0.0, 0.2], atol=1e-12)
    np.testing.assert_allclose(exact.wrenches, plant.accelerations(state, tau).wrenches)
    noise = NoiseModel(joint_velocity_std=0.01, wrench_std=0.5, wrench_bias=1.0, seed=3)
    a = Sensors(plant, noise).measure(state, tau)
    b = Sensors(plant, noise).measure(state, tau)
    np.testing.assert_array_equal(a.qdot, b.qdot)
    assert 0.0 < np.abs(a.qdot - state.qdot).max() < 0.1
    assert np.mean(a.wrenches - exact.wrenches) == pytest.approx(1.0, abs=0.6)


@pytest.mark.parametrize("seed", [0, 1])
def test_pinocchio_and_kkt_backends_agree_along_a_run(seed):
    system, q, load_pose = two_pandas()
    rng = np.random.default_rng(seed)
    plants = [Plant(system, box_load(), step=2e-3, backend=b) for b in ("kkt", "pinocchio")]
    twist = 0.3 * rng.standard_normal(6)
    states = [p.initial_state(load_pose, q, twist) for p in plants]
    tau = plants[0].holding_torques(states[0], np.zeros(12)) + rng.standard_normal(14)
    acc = [p.accelerations(s, tau) for p, s in zip(plants, states, strict=True)]
    for a, b in zip(acc[0], acc[1], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(a).max()))
    ends = [p.advance(s, tau, 0.2) for p, s in zip(plants, states, strict=True)]
    np.testing.assert_allclose(ends[0].q, ends[1].q, atol=1e-9)
    np.testing.assert_allclose(ends[0].qdot, ends[1].qdot, atol=1e-8)
