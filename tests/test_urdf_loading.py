"""Loading vendor URDFs: continuous joints, clashing names, chains of bigger robots, locks.

Each property is checked against Pinocchio's own model of the whole URDF, parsed with its
defaults (continuous joints as cos/sin pairs, nothing locked), an independent path.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import coopadapt as ca
from coopadapt.control import JointLimitCost
from coopadapt.errors import ModelError, ParameterError, UnknownFrameError
from coopadapt.model.library import robot_data_path
from coopadapt.model.system import StackedModel
from coopadapt.spatial import se3

KINOVA = "kinova_description/robots/kinova.urdf"
TIAGO = "tiago_description/robots/tiago_dual.urdf"
Z1 = "z1_description/urdf/z1.urdf"
SO100 = "so_arm_description/urdf/so100.urdf"
# Identical arithmetic along two paths: the differences measured are below 4e-15 (poses) and
# 2e-14 (mass matrix, gravity); 1e-10 is far below any modelling error (a lost body, a wrong
# locked value, a misplaced root) and far above rounding.
TOLERANCE = 1e-10


@functools.cache
def pinocchio_model(relative: str) -> pin.Model:
    """The whole URDF as Pinocchio parses it by default."""
    return pin.buildModelFromUrdf(str(robot_data_path() / relative))


def _full_q(model: pin.Model, values: dict[str, float]) -> np.ndarray:
    """Pinocchio's q for joint angles by name (cos/sin for its continuous joints)."""
    q = pin.neutral(model)
    for name, value in values.items():
        j = model.getJointId(name)
        start = model.idx_qs[j]
        if model.nqs[j] == 2:
            q[start : start + 2] = np.cos(value), np.sin(value)
        else:
            q[start] = value
    return q


def _frame_pose(model: pin.Model, q: np.ndarray, frame: str) -> pin.SE3:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(frame)]


def _random_q(robot: ca.Robot, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.where(robot.bounded, robot.lower_limits, -3 * np.pi)  # beyond one turn too
    hi = np.where(robot.bounded, robot.upper_limits, 3 * np.pi)
    return rng.uniform(lo, hi)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_continuous_joints_are_single_angles_with_the_unit_circle_joints_dynamics(seed):
    robot = ca.load_robot("kinova")
    assert robot.model.nq == robot.nv == 6
    unbounded = [n for n, b in zip(robot.joint_names, robot.bounded, strict=True) if not b]
    assert unbounded == ["j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6"]
    assert np.all(np.isinf(robot.lower_limits[~robot.bounded]))
    full = pinocchio_model(KINOVA)
    assert full.nq == 9 and full.nv == 6  # Pinocchio's default: cos/sin pairs
    q = _random_q(robot, seed)
    q_full = _full_q(full, dict(zip(robot.joint_names, q, strict=True)))
    data = robot.create_data()
    expected = _frame_pose(full, q_full, "j2s6s200_end_effector")
    np.testing.assert_allclose(
        robot.grasp_pose(data, q).homogeneous, expected.homogeneous, atol=TOLERANCE
    )
    full_data = full.createData()
    mass = pin.crba(full, full_data, q_full)
    mass = np.triu(mass) + np.triu(mass, 1).T
    np.testing.assert_allclose(robot.mass_matrix(data, q), mass, atol=TOLERANCE)
    full.gravity = robot.model.gravity
    gravity = pin.computeGeneralizedGravity(full, full.createData(), q_full)
    np.testing.assert_allclose(robot.gravity_torque(data, q), gravity, atol=TOLERANCE)


def test_joint_limit_cost_ignores_unbounded_joints_and_matches_the_bounded_ones_alone():
    robot = ca.load_robot("kinova")
    q = _random_q(robot, 4)
    q[~robot.bounded] = [7.0, -9.0, 20.0]  # rad: far beyond one turn, no limit to meet
    v = np.random.default_rng(5).standard_normal(robot.nv)
    cost = JointLimitCost(robot.lower_limits, robot.upper_limits)
    b = robot.bounded
    alone = JointLimitCost(robot.lower_limits[b], robot.upper_limits[b])
    assert cost.value(q) == pytest.approx(alone.value(q[b]), rel=1e-15)
    np.testing.assert_array_equal(cost.gradient(q)[~b], 0.0)
    np.testing.assert_allclose(cost.gradient(q)[b], alone.gradient(q[b]), rtol=1e-15)
    np.testing.assert_allclose(cost.hessian_times(q, v)[b], alone.hessian_times(q[b], v[b]))
    # and the gradient is the derivative of the value (central differences, step 1e-6:
    # measured agreement 4e-9 relative; a wrong sign or factor 2 would be off by order 1)
    step = 1e-6
    numeric = [
        (cost.value(q + step * e) - cost.value(q - step * e)) / (2 * step) for e in np.eye(robot.nv)
    ]
    np.testing.assert_allclose(cost.gradient(q), numeric, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("relative", [Z1, SO100], ids=["z1", "so100"])
def test_a_link_and_a_joint_sharing_a_name_stay_apart_when_reduced_and_stacked(relative):
    path = f"erd:{relative}"
    robot = ca.Robot.from_urdf(path)  # its gripper joint locked by default
    names = [f.name for f in robot.model.frames]
    assert len(names) == len(set(names))
    left = ca.Robot.from_urdf(path, name="left")
    right = ca.Robot.from_urdf(path, name="right", base=se3((0.6, 0.0, 0.0), rpy=(0, 0, np.pi)))
    stacked = StackedModel.of([left, right])
    q = np.r_[_random_q(left, 0), _random_q(right, 1)]
    data = stacked.model.createData()
    pin.framesForwardKinematics(stacked.model, data, q)
    for i, (robot, frame) in enumerate(zip((left, right), stacked.grasp_frame_ids, strict=True)):
        own = robot.grasp_pose(robot.create_data(), q[i * robot.nv : (i + 1) * robot.nv])
        np.testing.assert_allclose(data.oMf[frame].homogeneous, own.homogeneous, atol=TOLERANCE)


def test_a_chain_of_a_bigger_robot_moves_like_that_arm_of_the_whole_urdf():
    base = se3((0.4, -0.2, 0.05), rpy=(0.0, 0.0, 0.7))  # yaw only: gravity stays vertical
    robot = ca.Robot.from_urdf(
        f"erd:{TIAGO}",
        chain=("base_footprint", "hand_left_grasping_frame"),
        locked_joints={"torso_lift_joint": 0.2, "arm_right_4_joint": 1.0},
        base=base,
    )
    assert robot.joint_names == [f"arm_left_{i}_joint" for i in range(1, 8)]
    assert robot.grasp_frame == "hand_left_grasping_frame"
    locked = dict(robot.source.locked_joints)
    assert locked["torso_lift_joint"] == 0.2 and locked["arm_right_4_joint"] == 1.0
    assert locked["head_1_joint"] == 0.0 and len(locked) == 101 - 7
    full = pinocchio_model(TIAGO)
    q = _random_q(robot, 3)
    q_full = _full_q(full, locked | dict(zip(robot.joint_names, q, strict=True)))
    root = _frame_pose(full, q_full, "base_footprint")
    hand = _frame_pose(full, q_full, "hand_left_grasping_frame")
    data = robot.create_data()
    expected = base * root.inverse() * hand  # the base places the chain's root
    np.testing.assert_allclose(
        robot.grasp_pose(data, q).homogeneous, expected.homogeneous, atol=TOLERANCE
    )
    # the viewers' contract: the URDF's root at base * urdf_root_in_base, q from the robot's
    via_source = (
        base
        * robot.source.urdf_root_in_base
        * _frame_pose(full, robot.urdf_configuration(full, q), "hand_left_grasping_frame")
    )
    np.testing.assert_allclose(via_source.homogeneous, expected.homogeneous, atol=TOLERANCE)
    # the arm's dynamics are the arm block of the whole robot's (the hand welded on)
    arm = [full.idx_vs[full.getJointId(n)] for n in robot.joint_names]
    mass = pin.crba(full, full.createData(), q_full)
    mass = np.triu(mass) + np.triu(mass, 1).T
    np.testing.assert_allclose(robot.mass_matrix(data, q), mass[np.ix_(arm, arm)], atol=TOLERANCE)
    gravity = pin.computeGeneralizedGravity(full, full.createData(), q_full)[arm]
    np.testing.assert_allclose(robot.gravity_torque(data, q), gravity, atol=TOLERANCE)


def test_raising_the_locked_torso_lifts_the_hand_by_as_much():
    chain = ("base_footprint", "hand_left_grasping_frame")
    low = ca.Robot.from_urdf(f"erd:{TIAGO}", chain=chain, locked_joints={"torso_lift_joint": 0.0})
    high = ca.Robot.from_urdf(f"erd:{TIAGO}", chain=chain, locked_joints={"torso_lift_joint": 0.25})
    q = _random_q(low, 6)
    lift = (
        high.grasp_pose(high.create_data(), q).translation
        - low.grasp_pose(low.create_data(), q).translation
    )
    np.testing.assert_allclose(lift, [0.0, 0.0, 0.25], atol=TOLERANCE)


@pytest.mark.parametrize(
    ("options", "error", "fragments"),
    [
        pytest.param(
            {
                "chain": ("base_footprint", "hand_left_grasping_frame"),
                "locked_joints": {"torso_lift_joint": 0.5},
            },
            ParameterError,
            ("'torso_lift_joint'", "within its limits [0, 0.35]"),
            id="locked-out-of-range",
        ),
        pytest.param(
            {"locked_joints": {"torso_lift": 0.1}, "chain": ("base_footprint", "arm_left_7_link")},
            UnknownFrameError,
            ("no joint 'torso_lift'", "'torso_lift_joint'"),
            id="unknown-locked-joint",
        ),
        pytest.param(
            {"chain": ("arm_right_1_link", "hand_left_grasping_frame")},
            ModelError,
            ("chain root 'arm_right_1_link' is not between",),
            id="root-off-the-way",
        ),
        pytest.param(
            {"chain": ("base_footprint", "hand_left_grasp")},
            UnknownFrameError,
            ("no frame 'hand_left_grasp'", "'hand_left_tool_link'"),
            id="unknown-tip",
        ),
        pytest.param(
            {},
            ModelError,
            ("branches into", "name a chain: root 'base_footprint'", "'hand_left_tool_link'"),
            id="whole-tree",
        ),
    ],
)
def test_bad_chains_and_locks_are_refused_in_one_line_naming_the_fix(options, error, fragments):
    with pytest.raises(error) as err:
        ca.Robot.from_urdf(f"erd:{TIAGO}", **options)
    text = str(err.value)
    assert "\n" not in text and len(text) < 600, text
    for fragment in fragments:
        assert fragment in text, text


def test_unknown_grasp_frame_lists_tool_frames_first():
    with pytest.raises(UnknownFrameError) as err:
        ca.load_robot("ur5", grasp_frame="tool1")
    listed = str(err.value).split("frames are ")[1]
    assert listed.startswith("'tool0', 'ee_link'"), listed


def test_defaults_lock_the_gripper_and_pick_the_tool_frame_with_notices(notices):
    robot = ca.load_robot("erd:panda_description/urdf/panda.urdf")
    assert robot.nv == 7 and robot.grasp_frame == "panda_hand_tcp"
    assert dict(robot.source.locked_joints) == {
        "panda_finger_joint1": 0.0,
        "panda_finger_joint2": 0.0,
    }
    text = notices.text
    assert "locked its gripper joints (panda_finger_joint1, panda_finger_joint2)" in text
    assert "chose 'panda_hand_tcp', the tool frame" in text
    assert ca.load_robot("erd:ur_description/urdf/ur5_robot.urdf").grasp_frame == "tool0"
    everything = ca.Robot.from_urdf(
        "erd:panda_description/urdf/panda.urdf", "panda_hand_tcp", locked_joints=()
    )
    assert everything.nv == 9
    with pytest.raises(
        ModelError, match=r"joints \['panda_finger_joint1', 'panda_finger_joint2'\] do not move"
    ):
        ca.model.system.check_redundancy(everything)
