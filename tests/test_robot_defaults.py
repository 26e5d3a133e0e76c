"""Defaults for a robot a scenario leaves open: the start, the grasps, the redundancy notice;
and the ways a scenario names a robot (erd:, relative paths, chains, lock tables)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import coopadapt as ca
from coopadapt.cli import main as cli_main
from coopadapt.model.library import robot_data_path
from coopadapt.model.start import START_SIGMA, NoStartError, find_start
from coopadapt.model.system import pose_error_world
from coopadapt.scenario import ScenarioError, build, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _sigma_min(robot: ca.Robot, q: np.ndarray) -> float:
    return float(np.linalg.svd(robot.grasp_jacobian(robot.create_data(), q), compute_uv=False)[-1])


@pytest.mark.parametrize("name", ["ur5", "kinova", "panda", "tiago_left", "planar", "pr2_left"])
def test_default_start_is_inside_the_limits_and_well_conditioned(name):
    robot = ca.load_robot(name)
    start = find_start(robot)
    b = robot.bounded
    assert np.all(start.q[b] > robot.lower_limits[b]) and np.all(start.q[b] < robot.upper_limits[b])
    assert _sigma_min(robot, start.q) >= START_SIGMA  # measured 0.10 to 0.30 (>= 0.01)


def test_the_ur5_mid_range_is_singular_and_the_default_start_is_not():
    robot = ca.load_robot("ur5")
    assert _sigma_min(robot, robot.neutral()) < 1e-12  # q = 0: the arm stretched out
    assert _sigma_min(robot, find_start(robot).q) > 0.1  # measured 0.186


def test_default_start_reaches_a_given_grasp_pose_or_a_point():
    robot = ca.load_robot("panda", base=ca.spatial.se3((0.0, -0.5, 0.0), rpy=(0, 0, np.pi / 2)))
    data = robot.create_data()
    target = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0.0, 0.3), np.array([0.1, 0.0, 0.35]))
    q = find_start(robot, target=target).q
    assert np.abs(pose_error_world(target, robot.grasp_pose(data, q))).max() < 1e-12
    point = np.array([0.05, -0.1, 0.5])
    q = find_start(robot, point=point).q
    assert np.linalg.norm(robot.grasp_pose(data, q).translation - point) < 1e-6
    with pytest.raises(NoStartError) as err:
        find_start(robot, point=np.array([3.0, 0.0, 0.0]))
    assert "out of reach" in str(err.value) and "\n" not in str(err.value)


def test_grasps_default_to_the_centres_of_the_faces_towards_the_arms(notices):
    # two_ur5.toml: bases at y = -/+ 0.5 m, a 0.2 x 0.3 x 0.15 m box at (0, 0, 0.3)
    built = build(load_scenario(SCENARIOS / "two_ur5.toml"))
    system, state = built.system, built.initial_state
    for robot, s, y in zip(system.robots, system.slices, (-0.15, 0.15), strict=True):
        grasp = robot.grasp_pose(robot.create_data(), state.q[s]).translation
        np.testing.assert_allclose(grasp, [0.0, y, 0.3], atol=1e-9)
    assert "robot 'left': no initial_guess given" in notices.text
    assert (
        "robot 'left' has 6 joints for the 6 rows of the spatial task: no redundancy"
        in notices.text
    )
    assert "chose 'tool0', the tool frame" in notices.text


def _planar_scenario(lengths):
    return {
        "robots": [
            {"model": "planar", "lengths": lengths, "masses": [1.0] * len(lengths)},
            {
                "model": "planar",
                "lengths": lengths,
                "masses": [1.0] * len(lengths),
                "base": {"position": [1.0, 0.0, 0.0], "rpy": [0.0, 0.0, np.pi]},
            },
        ],
        "load": {"shape": "box", "mass": 1.0, "size": [0.3, 0.05, 0.05]},
        "simulation": {"duration": 0.1},
    }


def test_too_few_joints_for_the_task_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(ScenarioError) as err:
        build(load_scenario(_planar_scenario([0.5, 0.4])))
    text = str(err.value)
    assert text.startswith("scenario key 'robots[0]': robot 'robot0' has 2 joints, fewer than")
    assert "the 3 rows of the planar task" in text and "\n" not in text
    import tomli_w

    path = tmp_path / "two_links.toml"
    path.write_text(tomli_w.dumps(_planar_scenario([0.5, 0.4])))
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "coopadapt",
            "run",
            str(path),
            "--out",
            str(tmp_path / "o"),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert (
        proc.stderr.startswith("error: scenario key 'robots[0]'") and proc.stderr.count("\n") == 1
    )
    assert not (tmp_path / "o").exists()


def test_scenario_urdf_paths_erd_chains_and_lock_tables(tmp_path):
    shutil.copy(robot_data_path() / "ur_description/urdf/ur5_robot.urdf", tmp_path / "arm.urdf")
    (tmp_path / "sub").mkdir()
    chain = {"root": "base_footprint", "tip": "hand_left_grasping_frame"}
    tiago = "erd:tiago_description/robots/tiago_dual.urdf"
    data = {
        "robots": [
            {"model": "../arm.urdf", "name": "relative"},
            {"model": tiago, "chain": chain, "locked_joints": {"torso_lift_joint": 0.3}},
            {"model": tiago, "chain": chain, "locked_joints": ["torso_lift_joint"]},
        ],
        "load": {"shape": "box", "mass": 1.0, "size": [0.2, 0.2, 0.2]},
    }
    import tomli_w

    path = tmp_path / "sub" / "scenario.toml"
    path.write_text(tomli_w.dumps(data))
    scenario = load_scenario(path)
    assert scenario.robots[0].model == str(tmp_path / "sub" / "../arm.urdf")
    assert scenario.robots[1].model == tiago  # erd: stays portable
    built = build(scenario)
    relative, raised, lowered = built.system.robots
    assert relative.source.path == (tmp_path / "arm.urdf").resolve()
    assert dict(raised.source.locked_joints)["torso_lift_joint"] == 0.3
    assert dict(lowered.source.locked_joints)["torso_lift_joint"] == 0.0
    assert raised.source.chain == ("base_footprint", "hand_left_grasping_frame")


def _cli(monkeypatch, capsys, *args):
    monkeypatch.setattr(sys, "argv", ["coopadapt", "robots", *args])
    code = 0
    try:
        cli_main()
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_robots_command_lists_and_inspects(monkeypatch, capsys):
    code, out, _ = _cli(monkeypatch, capsys)
    assert code == 0 and "tiago_left" in out and "pr2_right" in out and "erd:" in out
    code, out, _ = _cli(monkeypatch, capsys, "kinova")
    assert code == 0 and out.count("unbounded revolute") == 3 + 1  # three rows, one note
    assert "spatial task (6 rows): 0 (no self-motion)" in out and "verdict      accepted" in out
    code, out, err = _cli(monkeypatch, capsys, "erd:so_arm_description/urdf/so100.urdf")
    assert code == 0 and "refused: robot 'so100' has 5 joints, fewer than the 6" in out
    assert "locked       gripper = 0" in out
    tiago = ("erd:tiago_description/robots/tiago_dual.urdf", "--root", "base_footprint")
    code, out, _ = _cli(
        monkeypatch,
        capsys,
        *tiago,
        "--tip",
        "hand_left_grasping_frame",
        "--lock",
        "torso_lift_joint=0.1",
    )
    assert code == 0 and "7 moving, 94 locked" in out and "torso_lift_joint = 0.1" in out
    code, _, err = _cli(monkeypatch, capsys, "nosuch")
    assert code == 2 and err.startswith("error: unknown robot 'nosuch'") and err.count("\n") == 1


def test_mid_range_and_joint_limit_costs_on_continuous_joints():
    import arms

    scenario = arms.pair_scenario("kinova")
    scenario["controller"] = arms.CONTROLLER | {
        "costs": [{"kind": "quadratic", "q_c": "mid_range"}, {"kind": "joint_limits"}]
    }
    built = build(load_scenario(scenario))
    robot = built.system.robots[0]
    quadratic, limits = built.controller.costs[0].terms
    q0 = built.initial_state.q[built.system.slices[0]]
    b = robot.bounded
    np.testing.assert_array_equal(quadratic.q_c[~b], q0[~b])  # no range: where it starts
    np.testing.assert_allclose(
        quadratic.q_c[b], 0.5 * (robot.lower_limits[b] + robot.upper_limits[b])
    )
    assert np.isfinite(limits.value(q0)) and np.all(limits.gradient(q0)[~b] == 0.0)
    result = ca.simulate(scenario)
    assert result.failure is None and np.all(np.isfinite(result["H"]))
