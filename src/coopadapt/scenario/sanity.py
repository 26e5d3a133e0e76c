"""Scene checks at the start of a run: grasps on the load's body, arms clear of each other.

A scenario can be valid key by key and still describe a scene no robot could hold: a grasp
in mid-air beside the load, or two arms passing through each other. Neither stops the
simulation (the closed-chain model has no contacts), so each is reported as one warning
(``logging.getLogger("coopadapt.scenario.sanity")``) naming the robot, and the run goes on.

* **Grasp off the body**: the grasp point, in the load frame, lies outside the load's box or
  cylinder grown by ``GRASP_TOLERANCE`` times its largest half dimension (a gripper's
  fingers hold a surface from outside, so a point on or a little off the surface is fine;
  10 % of the body's size is a centimetre or two for the example loads). A load given only
  by its inertia ("custom") has no shape to check against.
* **Arms in collision**: Pinocchio's collision geometry of each URDF robot (coal, the
  collision library Pinocchio is built with) and the drawn links of code-built robots
  (capsules of radius :data:`coopadapt.viz.robot_geometry.LINK_RADIUS`) are tested pair by
  pair between different robots at the initial joint positions. Parts that no joint moves
  are skipped for two arms of one robot (Baxter's torso carries both). Self-collision of one
  arm and arm-load contact are not checked: URDFs list no allowed contacts without an SRDF,
  and the gripper always touches the load.
"""

from __future__ import annotations

import logging

import numpy as np
import pinocchio as pin

from coopadapt.model.system import CooperativeSystem

__all__ = ["check_scene", "GRASP_TOLERANCE"]

_log = logging.getLogger("coopadapt.scenario.sanity")

GRASP_TOLERANCE = 0.1  # of the load's largest half dimension


def _grasp_warnings(scenario, system: CooperativeSystem) -> list[str]:
    from coopadapt.viz.scene import LoadShape

    if scenario.load.shape == "custom":
        return []
    shape = LoadShape.of(scenario.load)
    tolerance = GRASP_TOLERANCE * shape.extent
    out = []
    for robot, grasp in zip(system.robots, system.transform_grasp_to_load, strict=True):
        point = grasp.translation.copy()
        if not system.task.is_full:
            point[2] = 0.0  # a planar scene: the load's depth is not drawn or held
        if not shape.contains(point, tolerance):
            size = " x ".join(f"{2 * s:.3g}" for s in shape.size)
            body = f"box ({size} m)" if shape.kind == "box" else f"cylinder (r, l/2 = {size} m)"
            out.append(
                f"robot {robot.name!r} grasps the load at {np.round(point, 3).tolist()} m "
                f"(load frame), outside its {body} by more than {tolerance:.3g} m; check its "
                "initial_guess, grasp_on_load or the load's size"
            )
    return out


def _collision_objects(system: CooperativeSystem, q: np.ndarray):
    """Per robot: (coal geometry, coal transform, moved by a joint) of each part at q."""
    import coal

    from coopadapt.viz.robot_geometry import LINK_RADIUS, link_segments, urdf_parts

    parts = urdf_parts(list(system.robots), kind="collision")
    out = []
    for robot, robot_parts, s in zip(system.robots, parts, system.slices, strict=True):
        data = robot.create_data()
        objects = []
        if robot_parts:
            pin.forwardKinematics(robot.model, data, q[s])
            for part in robot_parts:
                placement = (
                    part.placement if part.joint == 0 else data.oMi[part.joint] * part.placement
                )
                transform = coal.Transform3s(placement.rotation, placement.translation)
                objects.append((part.geometry, transform, part.joint != 0))
        else:
            points, _ = link_segments(robot, data, q[s])
            for a, b in zip(points[:-1], points[1:], strict=True):
                axis = b - a
                length = float(np.linalg.norm(axis))
                if length < 1e-9:
                    continue
                z = axis / length
                x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
                x /= np.linalg.norm(x)
                rotation = np.column_stack([x, np.cross(z, x), z])
                transform = coal.Transform3s(rotation, 0.5 * (a + b))
                objects.append((coal.Capsule(LINK_RADIUS, length), transform, True))
        out.append(objects)
    return out


def _collision_warnings(system: CooperativeSystem, q: np.ndarray) -> list[str]:
    import coal

    from coopadapt.viz.robot_geometry import machine_keys

    objects = _collision_objects(system, q)
    keys = machine_keys(list(system.robots))
    request, out = coal.CollisionRequest(), []
    robots = system.robots
    for i in range(len(robots)):
        for j in range(i + 1, len(robots)):
            moving_only = keys[i] is not None and keys[i] == keys[j]
            hit = False
            for geom_a, tf_a, moves_a in objects[i]:
                if moving_only and not moves_a:
                    continue
                for geom_b, tf_b, moves_b in objects[j]:
                    if moving_only and not moves_b:
                        continue
                    result = coal.CollisionResult()
                    if coal.collide(geom_a, tf_a, geom_b, tf_b, request, result):
                        hit = True
                        break
                if hit:
                    break
            if hit:
                out.append(
                    f"robots {robots[i].name!r} and {robots[j].name!r} start in collision "
                    "(their links overlap at the initial joint positions); move a base or "
                    "change an initial_guess"
                )
    return out


def check_scene(scenario, system: CooperativeSystem, q: np.ndarray) -> list[str]:
    """Warn (one log line each) about grasps off the load's body and arms in collision.

    Returns the warnings' texts. ``q`` is the initial joint vector of all robots, (n,).
    """
    warnings = _grasp_warnings(scenario, system) + _collision_warnings(system, q)
    for text in warnings:
        _log.warning(text)
    return warnings
