"""Built-in robots: 7-DOF arms of example-robot-data, planar nR arms and the paper's PPP robot.

=============== ====================================================== ==================
name            model                                                  default grasp frame
=============== ====================================================== ==================
``panda``       Franka Panda, fingers locked (7 joints)                ``panda_hand_tcp``
``xarm7``       UFactory xArm7 (7 joints)                              ``link_eef``
``baxter_left`` Baxter's left arm; head, grippers, right arm locked    ``left_gripper``
``baxter_right``Baxter's right arm; head, grippers, left arm locked    ``right_gripper``
``planar``      n revolute links in the vertical x-y plane             ``tool``
``ppp``         three prismatic joints in the x-y plane (Figure 1)     ``tool``
=============== ====================================================== ==================

example-robot-data's Kinova is a 6-DOF Jaco, not redundant, so it is not offered here; any
URDF can be loaded by path with :meth:`coopadapt.Robot.from_urdf`.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from coopadapt.errors import ModelError, ParameterError, UnknownRobotError, UrdfNotFoundError
from coopadapt.model.robot import Robot
from coopadapt.model.task import PLANAR, PLANAR_TRANSLATION, task_space

__all__ = ["BUILTIN_ROBOTS", "load_robot", "planar_robot", "ppp_robot", "robot_data_path"]

_BAXTER_ARM = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
_BAXTER_OTHERS = (
    "head_pan",
    "l_gripper_l_finger_joint",
    "l_gripper_r_finger_joint",
    "r_gripper_l_finger_joint",
    "r_gripper_r_finger_joint",
)

# name -> (URDF path inside example-robot-data's robots folder, grasp frame, locked joints)
_URDF_ARMS: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        ("panda_finger_joint1", "panda_finger_joint2"),
    ),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_eef", ()),
    "baxter_left": (
        "baxter_description/urdf/baxter.urdf",
        "left_gripper",
        _BAXTER_OTHERS + tuple(f"right_{j}" for j in _BAXTER_ARM),
    ),
    "baxter_right": (
        "baxter_description/urdf/baxter.urdf",
        "right_gripper",
        _BAXTER_OTHERS + tuple(f"left_{j}" for j in _BAXTER_ARM),
    ),
}

BUILTIN_ROBOTS: dict[str, str] = {
    "panda": "Franka Emika Panda, 7 revolute joints, fingers locked (example-robot-data)",
    "xarm7": "UFactory xArm7, 7 revolute joints (example-robot-data)",
    "baxter_left": "Rethink Baxter, left arm, 7 revolute joints (example-robot-data)",
    "baxter_right": "Rethink Baxter, right arm, 7 revolute joints (example-robot-data)",
    "planar": "planar arm of n revolute links in the vertical x-y plane (lengths, masses given)",
    "ppp": "planar robot with three prismatic joints, the paper's Figure 1",
}


def robot_data_path() -> Path:
    """Folder of example-robot-data's robot descriptions (its URDFs)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as err:
        raise ModelError(
            "example-robot-data is not installed; install coopadapt with pip to get it"
        ) from err
    root = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not root.is_dir():
        raise ModelError(f"example-robot-data has no robots folder at {str(root)!r}; reinstall it")
    return root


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
    loaded by path takes ``locked_joints`` and needs ``grasp_frame``.
    """
    common = {"base": base, "grasp_offset": grasp_offset, "gravity": gravity}
    if name.endswith(".urdf"):
        if not Path(name).is_file():
            raise UrdfNotFoundError(name)
        if grasp_frame is None:
            raise ParameterError("grasp_frame", None, "the name of a frame of the URDF")
        return Robot.from_urdf(
            name,
            grasp_frame,
            name=label,
            locked_joints=tuple(options.pop("locked_joints", ())),
            task=task_space(options.pop("task", "spatial")),
            **common,
        )
    if name in _URDF_ARMS:
        relative, default_frame, locked = _URDF_ARMS[name]
        if options:
            raise ParameterError(f"options of robot {name!r}", sorted(options), "empty")
        return Robot.from_urdf(
            robot_data_path() / relative,
            grasp_frame or default_frame,
            name=label or name,
            locked_joints=locked,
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
