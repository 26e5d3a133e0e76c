"""Each model error: the right class, a one-line message that names the fix."""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np
import pytest

import coopadapt as ca
from coopadapt.errors import (
    MissingInertiaError,
    ParameterError,
    ShapeError,
    UnknownFrameError,
    UnknownRobotError,
    UrdfNotFoundError,
)

URDF_WITHOUT_INERTIA = """<?xml version="1.0"?>
<robot name="bare">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="forearm"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="arm"/><child link="forearm"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
</robot>
"""


def _one_line(err) -> str:
    text = str(err.value)
    assert "\n" not in text
    return text


def test_unknown_robot_lists_the_builtin_names():
    with pytest.raises(UnknownRobotError) as err:
        ca.load_robot("pandaa")
    text = _one_line(err)
    assert "'pandaa'" in text and "'panda'" in text and "'xarm7'" in text and "URDF" in text
    assert isinstance(err.value, ca.CoopAdaptError)


def test_missing_urdf_file_names_the_path(tmp_path):
    path = tmp_path / "nope.urdf"
    with pytest.raises(UrdfNotFoundError) as err:
        ca.load_robot(str(path), grasp_frame="tool")
    assert str(path) in _one_line(err) and "check the path" in _one_line(err)


def test_unknown_frame_lists_the_existing_frames():
    with pytest.raises(UnknownFrameError) as err:
        ca.load_robot("panda", grasp_frame="panda_hand_tpc")
    text = _one_line(err)
    assert "'panda_hand_tpc'" in text and "'panda_hand_tcp'" in text and "'panda_link7'" in text
    assert err.value.frame == "panda_hand_tpc"


def test_link_without_inertia_is_named(tmp_path):
    path = tmp_path / "bare.urdf"
    path.write_text(URDF_WITHOUT_INERTIA)
    with pytest.raises(MissingInertiaError) as err:
        ca.Robot.from_urdf(path, "forearm")
    text = _one_line(err)
    assert "'forearm'" in text and "'elbow'" in text and "<inertial>" in text
    # locking the joint that moves the bare link is the other fix, and it works
    robot = ca.Robot.from_urdf(path, "forearm", locked_joints=("elbow",))
    assert robot.nv == 1


def test_unknown_locked_joint_lists_the_joints(tmp_path):
    path = tmp_path / "bare.urdf"
    path.write_text(URDF_WITHOUT_INERTIA)
    with pytest.raises(UnknownFrameError) as err:
        ca.Robot.from_urdf(path, "forearm", locked_joints=("wrist",))
    assert re.search(r"no joint 'wrist'.*'shoulder', 'elbow'", _one_line(err))


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        pytest.param(
            lambda: ca.grasp_transform(np.zeros(2)),
            "grasp offset must have shape (3,)",
            id="grasp-offset",
        ),
        pytest.param(
            lambda: ca.grasp_matrix(np.zeros((2, 2))),
            "grasp offsets must have shape",
            id="grasp-offsets",
        ),
        pytest.param(
            lambda: ca.RigidLoad(1.0, com=np.zeros(2)),
            "load centre of mass must have shape (3,)",
            id="load-com",
        ),
        pytest.param(
            lambda: ca.RigidLoad(1.0, inertia_com=np.eye(2)),
            "load inertia must have shape (3, 3)",
            id="load-inertia",
        ),
        pytest.param(
            lambda: ca.load_robot("panda").with_parameters(np.ones(3)),
            "robot parameters must have shape (70,)",
            id="robot-parameters",
        ),
    ],
)
def test_bad_shapes_name_the_argument_and_the_shape(call, fragment):
    with pytest.raises(ShapeError) as err:
        call()
    assert fragment in _one_line(err)


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        pytest.param(
            lambda: ca.RigidLoad(-2.5), "load mass must be a positive number", id="negative-mass"
        ),
        pytest.param(
            lambda: ca.RigidLoad(1.0, inertia_com=-np.eye(3)),
            "load inertia must be positive semi-definite",
            id="negative-inertia",
        ),
        pytest.param(
            lambda: ca.RigidLoad.box(1.0, (0.1, 0.0, 0.1)), "box size must be three", id="flat-box"
        ),
        pytest.param(
            lambda: ca.planar_robot(lengths=(0.4, -0.1)),
            "planar link lengths must be positive",
            id="negative-length",
        ),
        pytest.param(
            lambda: ca.planar_robot(lengths=(0.4, 0.3), masses=(1.0,)),
            "planar link masses must be 2 numbers",
            id="masses-count",
        ),
        pytest.param(
            lambda: ca.model.task_space("3d"), "task space must be one of", id="task-space"
        ),
    ],
)
def test_bad_values_say_what_is_required(call, fragment):
    with pytest.raises(ParameterError) as err:
        call()
    assert fragment in _one_line(err)


@pytest.mark.parametrize(
    ("value", "fragment"),
    [(float("inf"), "expected a finite number"), ("x", "expected a number")],
    ids=["inf", "text"],
)
def test_a_bad_locked_joint_value_names_the_joint(value, fragment):
    # a key of a table of numbers is a key, not a union tag: the message names the joint
    sc = ca.load_scenario(Path(__file__).parents[1] / "scenarios/tiago_arm_and_panda.toml")
    with pytest.raises(ca.ScenarioError) as err:
        sc.with_updates({"robots[0].locked_joints.torso_lift_joint": value})
    assert str(err.value).startswith(
        f"scenario key 'robots[0].locked_joints.torso_lift_joint': {fragment}"
    )


def test_a_refused_build_logs_no_notice_and_an_accepted_one_logs_them_in_order(caplog):
    # planar_4r with its grasps moved off the bar: a sanity warning per robot; a k_r list
    # one entry short is refused after those checks ran, and must come alone
    from coopadapt.scenario import build

    sc = ca.load_scenario(Path(__file__).parents[1] / "scenarios/planar_4r.toml").with_updates(
        {"load.size": [0.2, 0.05, 0.05], "simulation.duration": 0.1}
    )
    with caplog.at_level(logging.INFO, logger="coopadapt"):
        build(sc)
    accepted = [r.getMessage() for r in caplog.records if r.name.startswith("coopadapt")]
    assert sum("outside its box" in m for m in accepted) == 2, accepted
    refused = sc.with_updates({"controller.k_r": [10.0] * 7})  # valid alone: a list of gains
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="coopadapt"), pytest.raises(ca.ScenarioError):
        build(refused)
    assert [r for r in caplog.records if r.name.startswith("coopadapt")] == []
