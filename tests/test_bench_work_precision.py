"""The work-precision comparison: the MuJoCo chain is the plant's chain, and both converge.

The MuJoCo model is checked against coopadapt's system part by part (grasp poses, weld
residuals, each arm's mass matrix, the load's inertia), then both simulators replay the
default run's first 0.2 s of torques: coopadapt's error against its fine reference falls like
a 4th-order method's, and MuJoCo's errors fall like ``tc**2`` toward that same reference,
an independent check that the reference is the physics MuJoCo models too.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from coopadapt.bench.mujoco_peer import set_chain_state, welded_chain
from coopadapt.bench.work_precision import (
    LINES,
    cost_at,
    default_replay,
    mujoco_replay,
    path_errors,
    plant_replay,
)

mujoco = pytest.importorskip("mujoco")

HORIZON = 0.2  # s: 100 control periods of the default run


@pytest.fixture(scope="module")
def case():
    return default_replay(HORIZON)


@pytest.fixture(scope="module")
def reference(case):
    return plant_replay(case, 16)


@pytest.fixture(scope="module")
def chain_at_start(case):
    plant, s0 = case.plant, case.initial_state
    chain = welded_chain(plant.system, plant.load, timestep=1e-3, weld_timeconst=2e-3)
    set_chain_state(chain, s0.q, s0.qdot, plant.load_pose(s0), plant.load_twist(s0))
    return chain


def test_the_mujoco_chain_has_the_plants_geometry(case, chain_at_start):
    """Grasp frames where coopadapt's are, and both welds closed at the initial state.

    Measured: grasp positions and rotations agree to 2.5e-16, the weld residuals 1.7e-16; a
    grasp frame or weld pose off by 1 um or 1 urad is caught at the 1e-12 tolerance.
    """
    system, s0 = case.plant.system, case.initial_state
    model, data = chain_at_start.model, chain_at_start.data
    for i, (robot, s) in enumerate(zip(system.robots, system.slices, strict=True)):
        body = model.body(f"r{i}_{robot.grasp_frame}").id
        grasp = robot.grasp_pose(robot.create_data(), s0.q[s])
        np.testing.assert_allclose(data.xpos[body], grasp.translation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            data.xmat[body].reshape(3, 3), grasp.rotation, rtol=0, atol=1e-12
        )
    assert data.nefc == 6 * system.n_robots  # the welds only: no contacts, no limits
    assert np.abs(data.efc_pos).max() < 1e-12


def test_the_mujoco_chain_has_the_plants_masses(case, chain_at_start):
    """Each arm's mass matrix and the load's mass, centre of mass and inertia are the plant's.

    Measured: mass matrices agree to 1.3e-15 (the fingers, locked in coopadapt, are fixed
    bodies in MuJoCo), the load's inertia to 1e-17; joint damping from the URDF is zeroed
    (the plant has none). A 1e-6 relative change of any link's mass would show at 1e-9.
    """
    system, s0, load = case.plant.system, case.initial_state, case.plant.load
    model, data = chain_at_start.model, chain_at_start.data
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    for robot, s in zip(system.robots, system.slices, strict=True):
        expected = robot.mass_matrix(robot.create_data(), s0.q[s])
        np.testing.assert_allclose(full[s, s], expected, rtol=0, atol=1e-9)
    body = chain_at_start.load_body
    assert model.body_mass[body] == pytest.approx(load.mass, rel=1e-15)
    np.testing.assert_allclose(model.body_ipos[body], load.com, rtol=0, atol=1e-15)
    w, x, y, z = model.body_iquat[body]
    axes = pin.Quaternion(w, x, y, z).matrix()
    inertia = axes @ np.diag(model.body_inertia[body]) @ axes.T
    np.testing.assert_allclose(inertia, load.inertia_com, rtol=0, atol=1e-12)
    assert not model.dof_damping.any() and not model.dof_armature.any()


def test_the_reference_has_converged(case, reference):
    """Halving the reference's step moves the load by round-off only.

    Measured 1.7e-15 m over 0.2 s; coopadapt's coarsest point errs by 1.8e-13 m, so a
    reference 100 times worse than its self-convergence would still rank the points.
    """
    half = plant_replay(case, 8)
    assert path_errors(half, reference)[0] < 1e-14


def test_coopadapt_converges_like_a_fourth_order_method(case, reference):
    """The error at the period falls by 2^4 at half the period (RK4).

    Measured: 1.76e-13 and 9.9e-15 m, log2 of the ratio 4.15; a 3rd- or 5th-order method
    (3 or 5) falls outside [3.5, 4.8].
    """
    coarse = path_errors(plant_replay(case, 1), reference)[0]
    fine = path_errors(plant_replay(case, 2), reference)[0]
    assert 3.5 < np.log2(coarse / fine) < 4.8


def test_mujoco_converges_to_the_same_reference(case, reference):
    """MuJoCo RK4's error falls by 4 each time dt and its weld time constant halve.

    Its path tends to coopadapt's rigid one with no floor down to 5e-9 m (measured errors
    3.5e-7, 8.7e-8, 2.2e-8, 5.4e-9 m: log2 of the ratios 2.002, 2.001, 2.001). A MuJoCo
    load 1e-5 heavier than the plant's levels off at 4e-7 m (measured slopes 0.62, 0.21,
    0.06), far outside the [1.9, 2.1] band.
    """
    line = next(x for x in LINES if x.label == "MuJoCo RK4, weld tc = 2 dt")
    errors = [path_errors(mujoco_replay(case, line, d), reference)[0] for d in (1, 2, 4, 8)]
    slopes = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((slopes > 1.9) & (slopes < 2.1)), (errors, slopes)
    assert errors[-1] < 1e-8


def test_mujoco_soft_weld_error_is_the_weld_not_the_timestep(case, reference):
    """With RK4, MuJoCo's error depends on the weld time constant, not on dt.

    Measured over 0.2 s: tc 2 ms at dt 1 ms and at dt 0.5 ms give 8.67e-8 m both, within
    1.3e-5 of each other (tolerance 1e-3); halving tc instead divides the error by 4.
    """
    line = next(x for x in LINES if x.label == "MuJoCo RK4, weld tc = 2 dt")
    coarse = path_errors(mujoco_replay(case, line, 2), reference)[0]  # dt 1 ms, tc 2 ms
    finer_dt = dataclasses.replace(line, timeconst_per_step=4.0)
    same_tc = path_errors(mujoco_replay(case, finer_dt, 4), reference)[0]  # dt 0.5, tc 2 ms
    assert same_tc == pytest.approx(coarse, rel=1e-3)


def test_cost_at_interpolates_between_the_points_that_bracket_the_accuracy():
    points = [
        {"label": "a", "error_m": 1e-6, "us_per_sim_s": 10.0},
        {"label": "a", "error_m": 1e-8, "us_per_sim_s": 100.0},
        {"label": "b", "error_m": 1e-5, "us_per_sim_s": 1.0},
        {"label": "c", "error_m": 1e-12, "us_per_sim_s": 50.0},
    ]
    costs = cost_at(points, 1e-7)  # halfway in log between a's points: sqrt(10 * 100)
    assert costs["a"] == pytest.approx(np.sqrt(1000.0), rel=1e-12)
    assert costs["b"] is None and costs["c"] == 50.0
    assert cost_at(points, 1e-6)["a"] == 10.0
    assert cost_at(points, 1e-9) == {"a": None, "b": None, "c": 50.0}


@pytest.mark.parametrize("divisions", [1, 2], ids=["one-step-a-period", "two-steps-a-period"])
def test_mujocos_rollout_replay_gives_the_states_of_mj_step_bit_for_bit(case, divisions):
    """The bench's MuJoCo replay (one ``rollout`` call) is ``mj_step`` called step by step."""
    line = next(x for x in LINES if x.label == "MuJoCo RK4, weld tc = 2 dt")
    dt = case.period / divisions
    plant, s0 = case.plant, case.initial_state
    chain = welded_chain(plant.system, plant.load, timestep=dt, weld_timeconst=2.0 * dt,
                         integrator="RK4", solimp=line.solimp)  # fmt: skip
    set_chain_state(chain, s0.q, s0.qdot, plant.load_pose(s0), plant.load_twist(s0))
    n, expected = chain.nv_robots, []
    for tau in case.torques:
        chain.data.qfrc_applied[:n] = tau
        for _ in range(divisions):
            mujoco.mj_step(chain.model, chain.data)
        expected.append(chain.data.qpos[n : n + 3].copy())
    got = mujoco_replay(case, line, divisions).positions[1:]
    assert np.array_equal(got, np.array(expected))
