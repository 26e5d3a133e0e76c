"""The recorder: row k of trajectory.h5 is the controller's output on the file's sample k.

Rebuilds the measurement of a few recorded samples from the file alone (t, q, qdot, the load
pose and twist, the wrenches) and the estimates of that row, runs the controller on them and
compares with what the row holds; checks the plant's own wrenches against the sensed ones
(exact sensors), the dissipation integral against its trapezoid, and the shapes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tomllib

from coopadapt.analysis import independent
from coopadapt.api import simulate
from coopadapt.control import ControllerState
from coopadapt.plant.sensors import Measurement
from coopadapt.results import read_trajectory
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module", params=["planar_4r.toml", "default.toml"])
def recorded(request, tmp_path_factory):
    scenario = tomllib.loads((ROOT / "scenarios" / request.param).read_text())
    scenario["simulation"]["duration"] = 0.4
    scenario["outputs"] = {"report": False}
    out = tmp_path_factory.mktemp("run")
    simulate(scenario, out)
    built = build(load_scenario(out / "scenario.toml"))
    return built, read_trajectory(out / "trajectory.h5")


def _task(built, six):
    k = built.system.n_robots
    return np.asarray(six).reshape(k, 6)[:, list(built.system.task.rows)].ravel()


@pytest.mark.parametrize("k", [0, 1, 57, -1])
def test_each_row_is_the_controllers_output_on_that_rows_measurement(recorded, k):
    built, data = recorded
    task = built.system.task
    x = data["x"][k]
    rotation = independent.rotation_from_quaternion(x[None, 3:])[0]
    meas = Measurement(
        float(data["t"][k]),
        data["q"][k],
        data["qd"][k],
        x[:3],
        rotation,
        task.select(data["xd"][k]),
        _task(built, data["F_e"][k]),
    )
    out = built.controller.compute(meas, ControllerState(data["P_r_hat"][k], data["P_o_hat"][k]))
    # agree to 1e-12 (checked; the quaternion round trip); 1e-9 allowed
    for name, value in (
        ("tau", out.tau),
        ("v_r", out.reference_velocity),
        ("v_o", out.load_reference_velocity),
        ("e", out.error),
        ("s_r", out.joint_velocity_error),
        ("s_o", out.load_velocity_error),
        ("null_grad", out.null_gradient),
    ):
        np.testing.assert_allclose(data[name][k], value, rtol=1e-9, atol=1e-9, err_msg=name)
    np.testing.assert_allclose(_task(built, data["F_I"][k]), out.internal_force, atol=1e-9)
    np.testing.assert_allclose(
        _task(built, data["F_I_des"][k]), out.internal_force_desired, atol=1e-9
    )
    assert data["w"][k] == pytest.approx(out.weight, rel=1e-14)
    desired = built.controller.trajectory.sample(float(data["t"][k]))
    np.testing.assert_allclose(data["x_des"][k][:3], desired.position, atol=1e-14)
    np.testing.assert_allclose(data["xd_des"][k], desired.twist, atol=1e-14)


def test_the_plants_wrenches_and_the_dissipation_integral_are_recorded_as_they_are(recorded):
    built, data = recorded
    # exact sensors: the sensed wrench is the plant's own
    np.testing.assert_array_equal(data["F_e_true"], data["F_e"])
    rows = list(built.system.task.rows)
    k_r, k_o = built.controller.velocity_gains
    w, _ = independent.weighting_law(data["t"], **{
        "kind": built.controller.weighting.kind,
        "rate": built.controller.weighting.rate,
        "w_max": built.controller.weighting.w_max,
    })  # fmt: skip
    rate = independent.dissipation_rate(
        w, data["qd"] - data["v_r"], data["xd"][:, rows] - data["v_o"], k_r, k_o
    )
    expected = data["V"] + independent.cumulative_integral(data["t"], rate)
    np.testing.assert_allclose(data["V_balance"], expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.diff(data["t"]), built.control_period, rtol=1e-9)
    assert data["t"][0] == 0.0
    # the wrenches are embedded six rows a grasp: zero outside the task rows
    k = built.system.n_robots
    outside = [c for c in range(6) if c not in rows]
    assert not np.any(data["F_e"].reshape(-1, k, 6)[:, :, outside])


def test_the_rows_in_memory_hold_each_samples_own_state_which_a_replay_gives():
    """The loop's rows hold the sample's arrays, not copies: each its own state, bit for bit.

    The plant steps again from the run's initial state under the logged torques; every row's
    q and qdot must equal a copy of the replayed state at its sample, bit for bit (the
    replay factors at each state inside the step, the run in the sensors' solve: the same
    numbers). A plant that reused one array for its end states (tried: ``KktChain`` keeping
    one ``end``) leaves every row holding the last state, up to 0.022 rad off over these
    0.2 s; so would anything writing into a state after its sample.
    """
    scenario = load_scenario(DEFAULT_SCENARIO).with_updates({"simulation.duration": 0.2})
    built = build(scenario)
    log = built.run()
    state, period = built.initial_state, built.control_period
    replayed = []  # copies, taken as the replay reaches each sample
    for row in log.rows:
        replayed.append((state.q.copy(), state.qdot.copy()))
        state = built.plant.advance(state, row["tau"], period)
    assert len(replayed) == 101
    for row, (q, qdot) in zip(log.rows, replayed, strict=True):
        assert np.array_equal(row["q"], q) and np.array_equal(row["qd"], qdot)
    assert np.abs(replayed[-1][0] - replayed[0][0]).max() > 1e-4  # it moved (rad)
