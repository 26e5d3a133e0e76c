"""Reading a URDF as coopadapt uses it: angles for continuous joints, unique names, locks.

* **Paths.** ``erd:<path>`` names a file inside example-robot-data's ``robots`` folder
  (``erd:ur_description/urdf/ur5_robot.urdf``); other paths are files (a scenario's relative
  paths are taken from the scenario file's folder, see :func:`coopadapt.load_scenario`).
* **Continuous joints** (revolute without limits: Kinova's, PR2's roll joints) are built as
  *unbounded revolute* joints, one angle each (nq = nv = 1, limits -inf and +inf), not as
  Pinocchio's default unit-circle joints (nq = 2, nv = 1). Every array of joint positions in
  coopadapt (initial guesses, the controller's costs, the integrator, ``q`` in
  ``trajectory.h5``) is an angle per joint; the dynamics are periodic in the angle, so the
  only difference is that the angle is not wrapped to (-pi, pi].
* **Frame names** are made unique (:func:`coopadapt.model.frames.make_frame_names_unique`).
* **Locking.** :func:`reduce_model` removes joints at given positions (Pinocchio's
  ``buildReducedModel``, which welds the bodies of a locked joint onto its parent, so a
  locked hand still weighs on the wrist). A joint locked without a value is locked at zero,
  or at the middle of its range when zero is outside its limits.

Parsed models are cached per file (path, size and modification time), so two arms from one
URDF parse it once; callers copy before they modify.
"""

from __future__ import annotations

import functools
import importlib.metadata
import logging
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from coopadapt.errors import (
    LockedJointError,
    MissingInertiaError,
    ModelError,
    UnknownFrameError,
    UrdfNotFoundError,
)
from coopadapt.model.frames import (
    chain_joint_ids,
    closest_first,
    gripper_joints,
    make_frame_names_unique,
)

__all__ = [
    "ERD_PREFIX",
    "UrdfSource",
    "CutUrdf",
    "cut_urdf",
    "urdf_configuration",
    "ParsedUrdf",
    "read_urdf",
    "reduce_model",
    "resolve_urdf_path",
    "robot_data_path",
    "log_renamed_frames",
    "default_lock_position",
    "joint_kind",
]

ERD_PREFIX = "erd:"
_log = logging.getLogger("coopadapt.model.urdf")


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


def resolve_urdf_path(model: str | Path, relative_to: Path | None = None) -> Path:
    """The file a robot's ``model`` names: ``erd:`` inside example-robot-data, else a path.

    A relative path is taken from ``relative_to`` when it is given (a scenario's folder),
    else from the current directory.
    """
    text = str(model)
    if text.startswith(ERD_PREFIX):
        return robot_data_path() / text[len(ERD_PREFIX) :].lstrip("/")
    path = Path(text)
    if relative_to is not None and not path.is_absolute():
        path = Path(relative_to) / path
    return path


@dataclass(frozen=True)
class UrdfSource:
    """Where a URDF robot came from, so that its meshes and viewers can be loaded again.

    A viewer that parses ``path`` itself (with Pinocchio's defaults, so continuous joints
    have nq = 2) gets its configuration from :meth:`Robot.urdf_configuration`, and places
    the URDF's root at ``base * urdf_root_in_base`` (``base``: :attr:`Robot.base`).

    Attributes
    ----------
    path : pathlib.Path
        The URDF file.
    locked_joints : tuple of (str, float)
        The joints removed from the model and the positions (rad or m) they are locked at
        (joints with more than one coordinate, locked at their neutral, are not listed).
    chain : tuple of (str, str) or None
        The root and tip frames of the chain the robot was cut from, or None for the whole
        URDF.
    continuous_joints : tuple of str
        The URDF's continuous joints (coopadapt: unbounded revolute, one angle each).
    urdf_root_in_base : pinocchio.SE3
        Placement of the URDF's root (its world frame) in the robot's base frame: the
        identity, except for a chain whose root frame is not the URDF's root.
    """

    path: Path
    locked_joints: tuple[tuple[str, float], ...] = ()
    chain: tuple[str, str] | None = None
    continuous_joints: tuple[str, ...] = ()
    urdf_root_in_base: pin.SE3 = field(default_factory=pin.SE3.Identity)


@dataclass(frozen=True, eq=False)
class ParsedUrdf:
    """A URDF parsed once: the full model (shared: copy before changing it) and its facts.

    Attributes
    ----------
    path : pathlib.Path
        The file, resolved.
    model : pinocchio.Model
        Every joint of the URDF, continuous ones as unbounded revolute joints, unique frame
        names.
    continuous_joints : tuple of str
        The joints the URDF declares continuous.
    renamed_frames : tuple of (str, str)
        Frames renamed to keep names unique, ``(old, new)``.
    bare_links : dict
        Movable joint name -> its child link, for child links without ``<inertial>``.
    """

    path: Path
    model: pin.Model
    continuous_joints: tuple[str, ...]
    renamed_frames: tuple[tuple[str, str], ...]
    bare_links: dict[str, str]


def read_urdf(path: str | Path) -> ParsedUrdf:
    """Parse a URDF as coopadapt uses it (see the module's notes); cached per file."""
    path = Path(path)
    if not path.is_file():
        raise UrdfNotFoundError(str(path))
    resolved = path.resolve()
    stat = resolved.stat()
    return _read_urdf(str(resolved), stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=16)
def _read_urdf(path: str, size: int, mtime_ns: int) -> ParsedUrdf:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ModelError(f"cannot parse URDF {path!r}: {err}") from err
    continuous, no_limits = [], []
    for joint in root.iter("joint"):
        if joint.get("type") != "continuous":
            continue
        continuous.append(joint.get("name"))
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            no_limits.append(joint.get("name"))
            limit = ET.SubElement(joint, "limit", effort="0", velocity="0")
        limit.set("lower", str(-math.pi))  # placeholders: the model's limits are set below
        limit.set("upper", str(math.pi))
    try:
        model = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    except (RuntimeError, ValueError) as err:
        raise ModelError(f"cannot parse URDF {path!r}: {err}") from err
    for name in continuous:
        index = model.idx_qs[model.getJointId(name)]
        model.lowerPositionLimit[index] = -np.inf
        model.upperPositionLimit[index] = np.inf
    for name in no_limits:  # as Pinocchio reads a continuous joint without <limit>
        index = model.idx_vs[model.getJointId(name)]
        model.effortLimit[index] = np.inf
        model.velocityLimit[index] = np.inf
    renamed = make_frame_names_unique(model)
    return ParsedUrdf(Path(path), model, tuple(continuous), tuple(renamed), _bare_links(root))


def _bare_links(root: ET.Element) -> dict[str, str]:
    """Map each movable joint whose child link has no <inertial> to that link's name."""
    bare = {link.get("name") for link in root.iter("link") if link.find("inertial") is None}
    return {
        joint.get("name"): joint.find("child").get("link")
        for joint in root.iter("joint")
        if joint.get("type") != "fixed"
        and joint.find("child") is not None
        and joint.find("child").get("link") in bare
    }


def joint_kind(model: pin.Model, joint_id: int) -> str:
    """``revolute``, ``prismatic``, ``unbounded revolute`` or Pinocchio's short name."""
    short = model.joints[joint_id].shortname()
    if short.startswith("JointModelR") and model.nqs[joint_id] == 1:
        lo = model.lowerPositionLimit[model.idx_qs[joint_id]]
        hi = model.upperPositionLimit[model.idx_qs[joint_id]]
        return "revolute" if np.isfinite(lo) and np.isfinite(hi) else "unbounded revolute"
    if short.startswith("JointModelP") and model.nqs[joint_id] == 1:
        return "prismatic"
    return short.removeprefix("JointModel")


def default_lock_position(model: pin.Model, joint_id: int) -> float:
    """Zero, or the middle of the range when zero is outside the joint's limits."""
    index = model.idx_qs[joint_id]
    lo, hi = model.lowerPositionLimit[index], model.upperPositionLimit[index]
    if lo <= 0.0 <= hi:
        return 0.0
    return float(0.5 * (lo + hi))


def reduce_model(
    model: pin.Model,
    robot: str,
    *,
    keep: Sequence[int] | None = None,
    locked: Sequence[str] | Mapping[str, float | None] = (),
) -> tuple[pin.Model, tuple[tuple[str, float], ...]]:
    """Lock every joint outside ``keep`` (None: keep all) and the ``locked`` ones.

    ``locked`` names joints, or maps them to positions (rad or m; None: the default);
    unnamed joints outside ``keep`` are locked at :func:`default_lock_position`. Returns the
    reduced model and the locked joints with their positions, in the model's joint order.
    """
    names = list(model.names)[1:]
    values = dict(locked) if isinstance(locked, Mapping) else dict.fromkeys(locked)
    for name in values:
        if not model.existJointName(name):
            raise UnknownFrameError(name, robot, closest_first(name, names), kind="joint")
    kept = set(range(1, model.njoints)) if keep is None else set(keep)
    lock_ids = [j for j in range(1, model.njoints) if j not in kept or model.names[j] in values]
    q_ref = pin.neutral(model)
    out = []
    for joint_id in lock_ids:
        name = model.names[joint_id]
        value = values.get(name)
        if model.nqs[joint_id] != 1 or model.nvs[joint_id] != 1:
            if value is not None:
                raise LockedJointError(name, robot, value, "omitted (it is not one angle)")
            continue  # locked at its neutral configuration
        value = default_lock_position(model, joint_id) if value is None else float(value)
        index = model.idx_qs[joint_id]
        lo, hi = model.lowerPositionLimit[index], model.upperPositionLimit[index]
        if not (np.isfinite(value) and lo <= value <= hi):
            raise LockedJointError(
                name, robot, value, f"a finite number within its limits [{lo:.6g}, {hi:.6g}]"
            )
        q_ref[index] = value
        out.append((name, value))
    if not lock_ids:
        return model, ()
    work = _joint_frames_named_like_joints(model, lock_ids)
    try:
        reduced = pin.buildReducedModel(work, lock_ids, q_ref)
    except (RuntimeError, ValueError) as err:  # pragma: no cover - names are unique by now
        raise ModelError(f"cannot lock the joints of {robot!r}: {err}") from err
    return reduced, tuple(out)


def _joint_frames_named_like_joints(model: pin.Model, joint_ids: Sequence[int]) -> pin.Model:
    """The model (a copy if needed) where each given joint bears its joint frame's name.

    Locking a joint makes a frame of the joint's name, which clashes with a link of that
    name (SO-100's ``gripper``); the joint frame was renamed apart
    (:func:`make_frame_names_unique`), so the locked joint takes that name for the
    reduction: both disappear from the reduced model's joints.
    """
    clashes = [
        j
        for j in joint_ids
        if model.existFrame(model.names[j])
        and model.frames[model.getFrameId(model.names[j])].type != pin.FrameType.JOINT
    ]
    if not clashes:
        return model
    work = pin.Model(model)
    for j in clashes:
        work.names[j] = next(
            f.name for f in model.frames if f.type == pin.FrameType.JOINT and f.parentJoint == j
        )
    return work


def log_renamed_frames(parsed: ParsedUrdf, robot: str) -> None:
    """Say which frames were renamed to keep names unique (one notice)."""
    if parsed.renamed_frames:
        pairs = ", ".join(f"{old!r} -> {new!r}" for old, new in parsed.renamed_frames[:6])
        more = len(parsed.renamed_frames) - 6
        _log.info(
            "robot %r: %s names a link and a joint alike; frames renamed to stay apart: %s%s",
            robot,
            parsed.path.name,
            pairs,
            f" (and {more} more)" if more > 0 else "",
        )


@dataclass(frozen=True, eq=False)
class CutUrdf:
    """The part of a URDF a robot keeps: its reduced model and where it came from."""

    name: str
    model: pin.Model
    source: UrdfSource


def cut_urdf(
    path: str | Path,
    name: str | None,
    chain: tuple[str, str] | None,
    locked_joints: Sequence[str] | Mapping[str, float] | None,
) -> CutUrdf:
    """Parse a URDF, keep the chain's joints (all if None), lock the rest and the named ones.

    ``locked_joints=None`` locks the gripper's joints (:func:`gripper_joints`, with a
    notice); an empty sequence locks nothing more. The chain's root frame is welded to the
    world once everything above it is locked; its placement there gives
    :attr:`UrdfSource.urdf_root_in_base`.
    """
    parsed = read_urdf(resolve_urdf_path(path))
    label = name or parsed.path.stem
    log_renamed_frames(parsed, label)
    full = parsed.model
    keep = None if chain is None else chain_joint_ids(full, chain[0], chain[1], label)
    if locked_joints is None:
        moving = set(range(1, full.njoints)) if keep is None else set(keep)
        grippers = [full.names[j] for j in gripper_joints(full) if j in moving]
        locked_joints = grippers
        if grippers:
            shown = ", ".join(grippers[:4]) + (
                f", ... ({len(grippers) - 4} more)" if len(grippers) > 4 else ""
            )
            _log.info(
                "robot %r: locked its gripper joints (%s) at zero or mid-range; give "
                "locked_joints to choose which joints to lock",
                label,
                shown,
            )
    reduced, locked = reduce_model(full, label, keep=keep, locked=locked_joints)
    for joint_id in range(1, reduced.njoints):
        joint = reduced.names[joint_id]
        if reduced.inertias[joint_id].mass <= 0.0 and joint in parsed.bare_links:
            raise MissingInertiaError(parsed.bare_links[joint], joint, str(parsed.path))
    root_in_base = pin.SE3.Identity()
    if chain is not None:
        root_in_base = reduced.frames[reduced.getFrameId(chain[0])].placement.inverse()
    chain = None if chain is None else (str(chain[0]), str(chain[1]))
    source = UrdfSource(parsed.path, locked, chain, parsed.continuous_joints, root_in_base)
    return CutUrdf(label, reduced, source)


def urdf_configuration(
    urdf_model: pin.Model,
    source: UrdfSource,
    joint_names: Sequence[str],
    q: np.ndarray,
    robot: str,
) -> np.ndarray:
    """The configuration of ``urdf_model`` (Pinocchio's parse of the URDF) for a robot's q.

    Locked joints take their locked positions, the robot's joints the values of ``q``
    (continuous joints as cos/sin pairs where ``urdf_model`` has nq = 2), the rest their
    neutral.
    """
    values = dict(source.locked_joints)
    values.update(zip(joint_names, np.asarray(q, dtype=float).tolist(), strict=True))
    out = pin.neutral(urdf_model)
    for joint_name, value in values.items():
        if not urdf_model.existJointName(joint_name):
            raise UnknownFrameError(joint_name, robot, list(urdf_model.names)[1:], kind="joint")
        joint = urdf_model.getJointId(joint_name)
        start = urdf_model.idx_qs[joint]
        if urdf_model.nqs[joint] == 2:  # a unit-circle (continuous) joint
            out[start : start + 2] = np.cos(value), np.sin(value)
        else:
            out[start] = value
    return out
