"""Frames of a robot model: unique names, the chain between two frames, the tool frame.

Vendor URDFs often give a link and a joint the same name (Unitree's Z1: ``gripperStator``,
SO-100: ``gripper``). Pinocchio makes a frame for each, and then every lookup by name
(``getFrameId``, ``buildReducedModel``, ``appendModel``) fails with "Several frames match
the filter". :func:`make_frame_names_unique` keeps the name on the link's frame (links are
what users name as grasp or chain frames) and renames the other frames ``<name>_joint``
(or ``_frame``, ``_sensor``), so each robot's frames stay apart before it is reduced or
stacked with others.
"""

from __future__ import annotations

import difflib
import re
from collections import defaultdict

import pinocchio as pin

from coopadapt.errors import ModelError, UnknownFrameError

__all__ = [
    "make_frame_names_unique",
    "frame_candidates",
    "chain_joint_ids",
    "end_joints",
    "tool_frame",
    "gripper_joints",
    "closest_first",
    "TOOL_NAME_HINTS",
    "GRIPPER_NAME_HINTS",
]

_SUFFIX = {
    pin.FrameType.JOINT: "joint",
    pin.FrameType.FIXED_JOINT: "joint",
    pin.FrameType.BODY: "link",
    pin.FrameType.OP_FRAME: "frame",
    pin.FrameType.SENSOR: "sensor",
}
_USER_FRAMES = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)

#: Fragments of frame names that mark a tool frame, most telling first.
TOOL_NAME_HINTS = ("tcp", "tool", "grasp", "end_effector", "eef", "ee", "flange", "hand", "gripper")
#: Fragments of joint names that mark a gripper's or a hand's joints.
GRIPPER_NAME_HINTS = ("finger", "gripper", "jaw", "thumb", "hand")


def closest_first(name: str, names: list[str]) -> list[str]:
    """``names`` with those holding ``name`` and the closest spellings of it moved first."""
    lowered = name.lower()
    holding = [n for n in names if lowered and lowered in n.lower()][:3]
    close = holding + [
        n for n in difflib.get_close_matches(name, names, n=3, cutoff=0.6) if n not in holding
    ]
    return close + [n for n in names if n not in close]


def _hint_rank(name: str) -> int:
    """Position of the first tool hint in ``name`` (short hints as whole words only)."""
    lowered = name.lower()
    words = set(re.split(r"[^a-z0-9]+", lowered))
    for rank, hint in enumerate(TOOL_NAME_HINTS):
        if (hint in words) if len(hint) < 3 else (hint in lowered):
            return rank
    return len(TOOL_NAME_HINTS)


def make_frame_names_unique(model: pin.Model) -> list[tuple[str, str]]:
    """Rename frames in place so that no two share a name; return ``(old, new)`` pairs.

    Of frames sharing a name, a link's (BODY) frame keeps it, else the first; the others get
    a suffix for their type, numbered if that is taken too.
    """
    by_name: dict[str, list[int]] = defaultdict(list)
    for index, frame in enumerate(model.frames):
        by_name[frame.name].append(index)
    taken = set(by_name)
    renamed = []
    for name, indices in by_name.items():
        if len(indices) < 2:
            continue
        keep = next((i for i in indices if model.frames[i].type == pin.FrameType.BODY), indices[0])
        for index in indices:
            if index == keep:
                continue
            frame = model.frames[index]
            base = f"{name}_{_SUFFIX.get(frame.type, 'frame')}"
            new, count = base, 2
            while new in taken:
                new, count = f"{base}{count}", count + 1
            taken.add(new)
            frame.name = new
            model.frames[index] = frame
            renamed.append((name, new))
    return renamed


def _children_of_frames(model: pin.Model) -> set[int]:
    return {model.frames[i].parentFrame for i in range(1, len(model.frames))}


def end_joints(model: pin.Model) -> list[int]:
    """Moving joints that no other joint hangs from (the tips of the kinematic tree)."""
    parents = {model.parents[j] for j in range(1, model.njoints)}
    return [j for j in range(1, model.njoints) if j not in parents]


def frame_candidates(model: pin.Model) -> list[str]:
    """Frames a user would pick as a grasp or chain frame, the likeliest tool frames first.

    Links and operational frames moved by some joint: first those named like tool frames
    (:data:`TOOL_NAME_HINTS`, in that order), then the leaf frames on the end joints (the
    tips), then the others from the deepest joint back to the base.
    """
    has_child = _children_of_frames(model)
    tips = set(end_joints(model))
    depth = {j: len(model.supports[j]) for j in range(model.njoints)}
    frames = [
        (i, f) for i, f in enumerate(model.frames) if f.type in _USER_FRAMES and f.parentJoint != 0
    ]
    frames.sort(
        key=lambda item: (
            _hint_rank(item[1].name),
            not (item[1].parentJoint in tips and item[0] not in has_child),
            -depth[item[1].parentJoint],
            item[0] in has_child,
            item[0],
        )
    )
    return [f.name for _, f in frames]


def gripper_joints(model: pin.Model) -> list[int]:
    """Joints of a gripper or hand: named like one, with every joint after them too.

    A name holding one of :data:`GRIPPER_NAME_HINTS` marks a gripper joint (Panda's
    ``panda_finger_joint1``, Z1's ``jointGripper``, PR2's ``l_gripper_l_finger_joint``,
    TIAGo's ``hand_left_index_abd_joint``); a joint counts only if its whole subtree does,
    so no arm joint is ever taken for a gripper's.
    """

    def named(j):
        lowered = model.names[j].lower()
        return any(h in lowered for h in GRIPPER_NAME_HINTS)

    subtree_named = {}
    for j in reversed(range(1, model.njoints)):  # children come after their parents
        children = [c for c in range(j + 1, model.njoints) if model.parents[c] == j]
        subtree_named[j] = named(j) and all(subtree_named[c] for c in children)
    return [j for j in range(1, model.njoints) if subtree_named[j]]


def chain_joint_ids(model: pin.Model, root: str, tip: str, robot: str) -> list[int]:
    """The joints from frame ``root`` to frame ``tip`` (root an ancestor of tip), in order."""
    for name in (root, tip):
        if not model.existFrame(name):
            raise UnknownFrameError(name, robot, closest_first(name, frame_candidates(model)))
    root_joint = model.frames[model.getFrameId(root)].parentJoint
    tip_joint = model.frames[model.getFrameId(tip)].parentJoint
    above_root = list(model.supports[root_joint])
    to_tip = list(model.supports[tip_joint])
    if to_tip[: len(above_root)] != above_root:
        raise ModelError(
            f"robot {robot!r}: chain root {root!r} is not between the URDF's root and tip "
            f"{tip!r}; choose a root on the way to the tip (a link the tip's arm hangs from)"
        )
    path = to_tip[len(above_root) :]
    if not path:
        raise ModelError(
            f"robot {robot!r}: no moving joint between chain root {root!r} and tip {tip!r}; "
            "choose a root nearer the robot's base"
        )
    return path


def tool_frame(model: pin.Model, robot: str) -> str:
    """The tool frame at the end of a serial chain: the frame a grasp defaults to.

    Among the links and operational frames on the last joint, the first whose name holds a
    :data:`TOOL_NAME_HINTS` fragment (leaf frames before others), else the deepest leaf.

    Raises
    ------
    ModelError
        If the moving joints branch (several end joints): the end of the chain is ambiguous.
    """
    ends = end_joints(model)
    if len(ends) != 1:
        names = [model.names[j] for j in ends]
        tips = ", ".join(repr(f) for f in frame_candidates(model)[:4])
        raise ModelError(
            f"robot {robot!r} branches into {len(ends)} end joints ({', '.join(names[:6])}"
            f"{', ...' if len(names) > 6 else ''}), so the end of its arm is ambiguous; name a "
            f"chain: root {model.frames[1].name!r} (its root link) and a tip such as {tips}"
        )
    has_child = _children_of_frames(model)
    on_tip = [
        (i, f.name)
        for i, f in enumerate(model.frames)
        if f.type in _USER_FRAMES and f.parentJoint == ends[0]
    ]
    if not on_tip:  # pragma: no cover - Pinocchio gives every joint's child link a frame
        raise ModelError(f"robot {robot!r} has no link on its last joint; give a grasp_frame")

    def rank(item):
        index, name = item
        return (_hint_rank(name), index in has_child, -index)

    return min(on_tip, key=rank)[1]
