"""The shapes of the robots: URDF visual or collision geometry, or solid links for code-built arms.

A robot loaded from a URDF (``Robot.source``) gets its geometry from Pinocchio:
``pin.buildModelsFromUrdf`` with example-robot-data's package folder, reduced with the same
locked joints and values as the robot (``pin.buildReducedModel`` moves the geometry of
locked joints onto their parents). Each part is attached to a joint of ``Robot.model``
(matched by name, or by order when the names differ) or to the world; the base placement
folded into ``Robot.model`` is recovered from its first joint.

Robots that share one URDF and one base (Baxter's two arms) each model the whole robot with
the other arm locked. Each part is then drawn once: by the robot whose moving joint carries
it, and parts that no robot moves (Baxter's torso and head) by the first robot only.

A robot built in code (the planar and PPP robots) has no meshes: :func:`link_segments`
gives the chain of its joint origins, drawn as solid links.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from coopadapt.errors import ModelError
from coopadapt.model.robot import Robot

__all__ = [
    "Part",
    "urdf_parts",
    "part_placements",
    "link_segments",
    "machine_keys",
    "LINK_RADIUS",
]

_log = logging.getLogger("coopadapt.viz.robot_geometry")

LINK_RADIUS = 0.025  # m, the drawn (and checked) half-width of a code-built robot's links


@dataclass(frozen=True)
class Part:
    """One geometry object of a robot.

    Attributes
    ----------
    name : str
        The URDF geometry name.
    joint : int
        Joint of ``Robot.model`` that carries the part; 0 for the world (base parts).
    placement : pinocchio.SE3
        The part's frame in that joint's frame (for joint 0: in the world, base included).
    kind : str
        ``"mesh"``, ``"box"``, ``"cylinder"``, ``"sphere"`` or ``"capsule"``.
    size : numpy.ndarray
        Box: half extents (3,); cylinder and capsule: (radius, half length); sphere: (radius,).
    mesh_path : str or None
        The mesh file, for ``kind == "mesh"``.
    mesh_scale : numpy.ndarray
        (3,) scale of the mesh.
    rgba : numpy.ndarray
        The URDF colour (4,).
    own_colours : bool
        Whether the mesh file's materials win over ``rgba`` (URDF gives no material).
    geometry : object
        The coal collision geometry (for the scene checks).
    """

    name: str
    joint: int
    placement: pin.SE3
    kind: str
    size: np.ndarray
    mesh_path: str | None
    mesh_scale: np.ndarray
    rgba: np.ndarray
    own_colours: bool
    geometry: object


def _package_dirs(path: Path) -> list[str]:
    """Folders where the URDF's ``package://NAME/...`` URIs are looked up.

    Its ancestors, and example-robot-data's ``share/`` folder: its URDFs name
    ``package://example-robot-data/robots/...``, also from a copy elsewhere.
    """
    from coopadapt.model.library import robot_data_path

    folders = [str(folder) for folder in list(path.resolve().parents)[:5]]
    try:
        folders.append(str(robot_data_path().parent.parent))
    except ModelError:
        pass  # example-robot-data is missing: the URDF's own folders only
    return folders


@functools.lru_cache(maxsize=32)
def _reduced_geometry(path: str, locked: tuple, moving: tuple, kind: str):
    """Full model, reduced model, reduced geometry and each part's joint before the reduction.

    Every joint the robot does not move is locked: at its listed position (``locked``,
    from ``Robot.source``), else at its neutral (the joints of several coordinates that the
    source does not list). Where the robot's joint names are not all the URDF's, only the
    listed joints are locked. Cached per process: loading the meshes into Pinocchio costs
    0.1-2 s a robot.
    """
    geometry_type = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
    try:
        full, geometry = pin.buildModelsFromUrdf(
            path, package_dirs=_package_dirs(Path(path)), geometry_types=geometry_type
        )
    except (RuntimeError, ValueError) as err:
        raise ModelError(f"cannot load the {kind} geometry of {path!r}: {err}") from err
    values = dict(locked)
    names = list(full.names)
    if all(name in names for name in moving):
        lock_ids = [j for j in range(1, full.njoints) if names[j] not in moving]
    else:
        lock_ids = [full.getJointId(name) for name in values]
    q = pin.neutral(full)
    for joint in lock_ids:
        if names[joint] in values:
            q[full.idx_qs[joint]] = values[names[joint]]
    parents = {obj.name: obj.parentJoint for obj in geometry.geometryObjects}
    if lock_ids:
        reduced, reduced_geometry = pin.buildReducedModel(full, geometry, lock_ids, q)
    else:
        reduced, reduced_geometry = full, geometry
    return full, reduced, reduced_geometry, parents


def _loaded(robot: Robot, kind: str):
    """:func:`_reduced_geometry` for one robot."""
    source = robot.source
    return _reduced_geometry(
        str(source.path), tuple(source.locked_joints), tuple(robot.joint_names), kind
    )


def _joint_map(robot: Robot, reduced: pin.Model) -> list[int]:
    """For each joint of ``reduced``, the joint of ``robot.model`` it is (0 for the world)."""
    mine = list(reduced.names)
    theirs = list(robot.model.names)
    if len(mine) == len(theirs):
        return list(range(len(mine)))  # same joints under other names (prefixes)
    found = [0]
    for name in mine[1:]:
        hits = [j for j, other in enumerate(theirs) if j and other.endswith(name)]
        if len(hits) != 1:
            raise ModelError(f"cannot match joint {name!r} of {robot.name!r} to its URDF")
        found.append(hits[0])
    return found


def _base(robot: Robot, reduced: pin.Model, joint_map: list[int]) -> pin.SE3:
    """The base placement folded into ``robot.model``, from a joint attached to the world."""
    for j in range(1, reduced.njoints):
        if reduced.parents[j] == 0:
            theirs = robot.model.jointPlacements[joint_map[j]]
            return theirs * reduced.jointPlacements[j].inverse()
    return pin.SE3.Identity()


def _kind(geometry) -> tuple[str, np.ndarray]:
    name = type(geometry).__name__
    if name == "Box":
        return "box", np.array(geometry.halfSide, dtype=float)
    if name == "Cylinder":
        return "cylinder", np.array([geometry.radius, geometry.halfLength])
    if name == "Capsule":
        return "capsule", np.array([geometry.radius, geometry.halfLength])
    if name == "Sphere":
        return "sphere", np.array([geometry.radius])
    return "mesh", np.zeros(0)


def _ancestors(model: pin.Model, joint: int) -> set[str]:
    names = set()
    while joint > 0:
        names.add(model.names[joint])
        joint = model.parents[joint]
    return names


def _machine_key(robot: Robot, reduced: pin.Model, joint_map: list[int]) -> tuple:
    base = _base(robot, reduced, joint_map)
    return (str(robot.source.path), tuple(np.round(pin.SE3ToXYZQUAT(base), 9)))


def machine_keys(robots: list[Robot]) -> list[tuple | None]:
    """Per robot, (URDF path, base) or None for a code-built robot: equal keys, one machine."""
    out = []
    for robot in robots:
        key = None
        if robot.source is not None:
            try:
                _, reduced, _, _ = _loaded(robot, "collision")
                key = _machine_key(robot, reduced, _joint_map(robot, reduced))
            except ModelError:
                pass  # its geometry cannot be loaded: drawn as its chain of joints
        out.append(key)
    return out


def urdf_parts(robots: list[Robot], kind: str = "visual") -> list[list[Part]]:
    """Each robot's geometry parts (empty for a robot built in code); see the module text."""
    groups: dict[tuple, list[int]] = {}
    loaded = {}
    for i, robot in enumerate(robots):
        if robot.source is None:
            continue
        try:
            full, reduced, geometry, parents = _loaded(robot, kind)
            joint_map = _joint_map(robot, reduced)
        except ModelError as err:
            _log.info("robot %r: %s; drawn and checked as its chain of joints", robot.name, err)
            continue
        base = _base(robot, reduced, joint_map)
        loaded[i] = (full, geometry, parents, joint_map, base, set(list(reduced.names)[1:]))
        groups.setdefault(_machine_key(robot, reduced, joint_map), []).append(i)
    out: list[list[Part]] = [[] for _ in robots]
    for members in groups.values():
        moving = {m: loaded[m][5] for m in members}  # URDF names of the moving joints
        for i in members:
            full, geometry, parents, joint_map, base, _ = loaded[i]
            for obj in geometry.geometryObjects:
                chain = _ancestors(full, parents[obj.name])
                owners = [m for m in members if moving[m] & chain]
                if (owners and i not in owners) or (not owners and i != members[0]):
                    continue
                shape, size = _kind(obj.geometry)
                placement = obj.placement if obj.parentJoint else base * obj.placement
                out[i].append(
                    Part(
                        name=obj.name,
                        joint=joint_map[obj.parentJoint],
                        placement=placement.copy(),
                        kind=shape,
                        size=size,
                        mesh_path=obj.meshPath if shape == "mesh" else None,
                        mesh_scale=np.array(obj.meshScale, dtype=float),
                        rgba=np.array(obj.meshColor, dtype=float),
                        own_colours=not obj.overrideMaterial,
                        geometry=obj.geometry,
                    )
                )
    return out


def part_placements(robot: Robot, parts: list[Part], data: pin.Data) -> list[pin.SE3]:
    """World placements of ``parts`` after ``pin.forwardKinematics(robot.model, data, q)``."""
    return [p.placement if p.joint == 0 else data.oMi[p.joint] * p.placement for p in parts]


def link_segments(robot: Robot, data: pin.Data, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The chain of a code-built robot: points (p, 3) and which segments are prismatic (p-1,).

    The points are, for each joint, its fixed side (the parent's frame times the joint
    placement) and its moving side (``oMi``), then the grasp frame; repeated points (a
    revolute joint's two sides) are kept once. A prismatic joint's segment is its travel.
    """
    model = robot.model
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    points, prismatic = [], []
    for j in range(1, model.njoints):
        fixed = (data.oMi[model.parents[j]] * model.jointPlacements[j]).translation
        for point, slides in ((fixed, False), (data.oMi[j].translation, True)):
            if points and np.linalg.norm(point - points[-1]) < 1e-9:
                continue
            if points:
                prismatic.append(slides)
            points.append(point.copy())
    tip = data.oMf[robot.grasp_frame_id].translation
    if np.linalg.norm(tip - points[-1]) > 1e-9:
        points.append(tip.copy())
        prismatic.append(False)
    return np.array(points), np.array(prismatic, dtype=bool)
