"""Built-in robots: the arms of example-robot-data, planar nR arms and the paper's PPP robot.

=============== =================================================== =======================
name            model (example-robot-data URDF), moving joints      grasp frame
=============== =================================================== =======================
``panda``       Franka Panda, fingers locked (7)                    panda_hand_tcp
``xarm7``       UFactory xArm7 (7)                                  link_eef
``baxter_left`` Baxter's left arm, the rest locked (7)              left_gripper
``baxter_right``Baxter's right arm (7)                              right_gripper
``ur3``, ...    Universal Robots UR3, UR5, UR10 (6: no redundancy)  tool0
``kinova``      Kinova Jaco j2s6s200 (6, three continuous)          j2s6s200_end_effector
``z1``          Unitree Z1, gripper locked (6)                      gripperStator
``talos_left``  TALOS's arm from the pelvis (7); also ``_right``    gripper_left_base_link
``tiago_left``  TIAGo dual's arm from the floor (7); also ``_right`` hand_left_grasping_frame
``pr2_left``    PR2's arm from the floor (7, two continuous)        l_gripper_tool_frame
``planar``      n revolute links in the vertical x-y plane          tool
``ppp``         three prismatic joints in the x-y plane (Figure 1)  tool
=============== =================================================== =======================

The arms of bigger robots are chains (:meth:`coopadapt.Robot.from_urdf`'s ``chain``): their
base is the chain's root frame (the pelvis for TALOS, the footprint on the floor for TIAGo
and PR2), every other joint is locked (at zero, or mid-range where zero is outside the
limits). Any other URDF loads by path, or ``erd:<path>`` inside example-robot-data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coopadapt.errors import ParameterError, UnknownRobotError
from coopadapt.model.robot import Robot
from coopadapt.model.task import PLANAR, PLANAR_TRANSLATION, task_space
from coopadapt.model.urdf import ERD_PREFIX, robot_data_path

__all__ = ["BUILTIN_ROBOTS", "load_robot", "planar_robot", "ppp_robot", "robot_data_path"]


@dataclass(frozen=True)
class _UrdfArm:
    """A built-in arm: a URDF of example-robot-data and how to cut the arm out of it."""

    path: str  # inside example-robot-data's robots folder
    grasp_frame: str
    about: str
    locked: tuple[str, ...] = ()
    chain: tuple[str, str] | None = None


_BAXTER_ARM = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
_BAXTER_OTHERS = (
    "head_pan",
    "l_gripper_l_finger_joint",
    "l_gripper_r_finger_joint",
    "r_gripper_l_finger_joint",
    "r_gripper_r_finger_joint",
)
_ERD = "(example-robot-data)"


def _baxter(side: str, other: str) -> _UrdfArm:
    return _UrdfArm(
        "baxter_description/urdf/baxter.urdf",
        f"{side}_gripper",
        f"Rethink Baxter, {side} arm, 7 revolute joints {_ERD}",
        _BAXTER_OTHERS + tuple(f"{other}_{j}" for j in _BAXTER_ARM),
    )


def _ur(size: str) -> _UrdfArm:
    return _UrdfArm(
        f"ur_description/urdf/ur{size}_robot.urdf",
        "tool0",
        f"Universal Robots UR{size}, 6 revolute joints: not redundant {_ERD}",
    )


def _talos(side: str) -> _UrdfArm:
    return _UrdfArm(
        "talos_data/robots/talos_reduced.urdf",
        f"gripper_{side}_base_link",
        f"PAL TALOS, {side} arm from the pelvis, torso and legs locked, 7 joints {_ERD}",
        ("torso_1_joint", "torso_2_joint"),
        ("base_link", f"gripper_{side}_base_link"),
    )


def _tiago(side: str) -> _UrdfArm:
    return _UrdfArm(
        "tiago_description/robots/tiago_dual.urdf",
        f"hand_{side}_grasping_frame",
        f"PAL TIAGo dual, {side} arm from the floor, torso locked, 7 joints {_ERD}",
        ("torso_lift_joint",),
        ("base_footprint", f"hand_{side}_grasping_frame"),
    )


def _pr2(side: str) -> _UrdfArm:
    return _UrdfArm(
        "pr2_description/urdf/pr2.urdf",
        f"{side[0]}_gripper_tool_frame",
        f"Willow Garage PR2, {side} arm from the floor, torso locked, 7 joints "
        f"(2 continuous) {_ERD}",
        ("torso_lift_joint",),
        ("base_footprint", f"{side[0]}_gripper_tool_frame"),
    )


_URDF_ARMS: dict[str, _UrdfArm] = {
    "panda": _UrdfArm(
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        f"Franka Emika Panda, 7 revolute joints, fingers locked {_ERD}",
        ("panda_finger_joint1", "panda_finger_joint2"),
    ),
    "xarm7": _UrdfArm(
        "xarm_description/urdf/xarm7.urdf", "link_eef", f"UFactory xArm7, 7 revolute joints {_ERD}"
    ),
    "baxter_left": _baxter("left", "right"),
    "baxter_right": _baxter("right", "left"),
    "ur3": _ur("3"),
    "ur5": _ur("5"),
    "ur10": _ur("10"),
    "kinova": _UrdfArm(
        "kinova_description/robots/kinova.urdf",
        "j2s6s200_end_effector",
        f"Kinova Jaco j2s6s200, 6 revolute joints (3 continuous): not redundant {_ERD}",
    ),
    "z1": _UrdfArm(
        "z1_description/urdf/z1.urdf",
        "gripperStator",
        f"Unitree Z1, 6 revolute joints, gripper locked: not redundant {_ERD}",
        ("jointGripper",),
    ),
    "talos_left": _talos("left"),
    "talos_right": _talos("right"),
    "tiago_left": _tiago("left"),
    "tiago_right": _tiago("right"),
    "pr2_left": _pr2("left"),
    "pr2_right": _pr2("right"),
}

BUILTIN_ROBOTS: dict[str, str] = {name: arm.about for name, arm in _URDF_ARMS.items()} | {
    "planar": "planar arm of n revolute links in the vertical x-y plane (lengths, masses given)",
    "ppp": "planar robot with three prismatic joints, the paper's Figure 1",
}


def builtin_source(name: str) -> tuple[str, dict]:
    """The URDF (``erd:`` path) of a built-in arm and the loading options it uses."""
    arm = _URDF_ARMS[name]
    options = {"grasp_frame": arm.grasp_frame, "locked_joints": arm.locked}
    if arm.chain is not None:
        options["chain"] = arm.chain
    return ERD_PREFIX + arm.path, options


def load_robot(
    name: str,
    *,
    base: pin.SE3 | None = None,
    grasp_frame: str | None = None,
    grasp_offset: pin.SE3 | None = None,
    gravity: np.ndarray | None = None,
    label: str | None = None,
    **options,
) -> Robot:
    """Build a built-in robot by name, or load a URDF when ``name`` ends in ``.urdf``.

    ``options`` go to the planar builders (``lengths``, ``masses``, ``axis_angle``); a URDF
    loaded by path (or ``erd:<path>``) takes ``locked_joints``, ``chain`` and ``task``, and
    ``grasp_frame`` defaults to the chain's tip or the arm's tool frame.
    """
    common = {"base": base, "grasp_offset": grasp_offset, "gravity": gravity}
    if name.endswith(".urdf"):
        return Robot.from_urdf(
            name,
            grasp_frame,
            name=label,
            locked_joints=options.pop("locked_joints", None),
            chain=options.pop("chain", None),
            task=task_space(options.pop("task", "spatial")),
            **common,
        )
    if name in _URDF_ARMS:
        if options:
            raise ParameterError(f"options of robot {name!r}", sorted(options), "empty")
        path, defaults = builtin_source(name)
        return Robot.from_urdf(
            path,
            grasp_frame or defaults["grasp_frame"],
            name=label or name,
            locked_joints=defaults["locked_joints"],
            chain=defaults.get("chain"),
            **common,
        )
    if name == "planar":
        return planar_robot(
            grasp_frame=grasp_frame or "tool", name=label or name, **common, **options
        )
    if name == "ppp":
        return ppp_robot(grasp_frame=grasp_frame or "tool", name=label or name, **common, **options)
    raise UnknownRobotError(name, list(BUILTIN_ROBOTS))


def _positive_list(name: str, values: Sequence[float], size: int | None = None) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size == 0 or (size is not None and arr.size != size):
        want = f"{size} numbers" if size else "a non-empty list of numbers"
        raise ParameterError(name, list(np.atleast_1d(arr)), want)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ParameterError(name, arr.tolist(), "positive")
    return arr


def planar_robot(
    lengths: Sequence[float] = (0.4, 0.4, 0.3, 0.2),
    masses: Sequence[float] = (2.0, 1.5, 1.0, 0.5),
    *,
    link_width: float = 0.05,
    name: str = "planar",
    grasp_frame: str = "tool",
    **common,
) -> Robot:
    """A planar arm of revolute links about world z, each a uniform bar (m, kg).

    Link i has length ``lengths[i]`` along its x axis and mass ``masses[i]`` spread as a bar
    of square section ``link_width``; the frame ``tool`` is at the tip of the last link. Joint
    limits are +-pi rad; effort limits 200 N m.
    """
    lengths = _positive_list("planar link lengths", lengths)
    masses = _positive_list("planar link masses", masses, size=lengths.size)
    model = pin.Model()
    model.name = name
    parent, offset = 0, 0.0
    for i, (length, mass) in enumerate(zip(lengths, masses, strict=True), start=1):
        placement = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        joint = model.addJoint(
            parent,
            pin.JointModelRZ(),
            placement,
            f"joint{i}",
            np.array([200.0]),
            np.array([10.0]),
            np.array([-np.pi]),
            np.array([np.pi]),
        )
        across = mass * link_width**2 / 6.0
        along = mass * (length**2 + link_width**2) / 12.0
        inertia = pin.Inertia(
            mass, np.array([length / 2, 0.0, 0.0]), np.diag([across, along, along])
        )
        model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
        model.addFrame(pin.Frame(f"link{i}", joint, pin.SE3.Identity(), pin.FrameType.BODY), False)
        parent, offset = joint, length
    tip = pin.SE3(np.eye(3), np.array([lengths[-1], 0.0, 0.0]))
    model.addFrame(pin.Frame("tool", parent, tip, pin.FrameType.OP_FRAME), False)
    return Robot.from_model(model, grasp_frame, name=name, task=PLANAR, **common)


def ppp_robot(
    masses: Sequence[float] = (3.0, 2.0, 1.0),
    *,
    axis_angle: float = np.pi / 4,
    travel: float = 2.0,
    name: str = "ppp",
    grasp_frame: str = "tool",
    **common,
) -> Robot:
    """The paper's Figure 1 robot: prismatic joints along x, y and a third planar axis.

    The third axis is at ``axis_angle`` (rad) from x, so for a fixed tool position the joints
    can still move along a straight line in joint space: the self-motion manifold. Joint
    travel is +-``travel`` m, effort limits 500 N. Task: planar translation ``[vx, vy]``.
    """
    masses = _positive_list("PPP link masses", masses, size=3)
    axes = [
        np.array([1.0, 0.0, 0.0]),
        np.array([0.0, 1.0, 0.0]),
        np.array([np.cos(axis_angle), np.sin(axis_angle), 0.0]),
    ]
    if abs(np.sin(axis_angle)) < 1e-3 or abs(np.cos(axis_angle)) < 1e-3:
        raise ParameterError("PPP axis_angle", axis_angle, "away from 0 and pi/2 (rad)")
    model = pin.Model()
    model.name = name
    parent = 0
    for i, (axis, mass) in enumerate(zip(axes, masses, strict=True), start=1):
        joint = model.addJoint(
            parent,
            pin.JointModelPrismaticUnaligned(axis),
            pin.SE3.Identity(),
            f"joint{i}",
            np.array([500.0]),
            np.array([2.0]),
            np.array([-travel]),
            np.array([travel]),
        )
        box = 0.01 * mass
        model.appendBodyToJoint(
            joint, pin.Inertia(mass, np.zeros(3), np.eye(3) * box), pin.SE3.Identity()
        )
        model.addFrame(pin.Frame(f"link{i}", joint, pin.SE3.Identity(), pin.FrameType.BODY), False)
        parent = joint
    model.addFrame(pin.Frame("tool", parent, pin.SE3.Identity(), pin.FrameType.OP_FRAME), False)
    return Robot.from_model(model, grasp_frame, name=name, task=PLANAR_TRANSLATION, **common)
