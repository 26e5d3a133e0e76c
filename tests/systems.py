"""Small cooperative systems shared by the plant and controller tests."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import coopadapt as ca
from coopadapt.model.system import CooperativeSystem
from coopadapt.spatial import se3

PANDA_Q0 = np.array([0.0, -0.4, 0.0, -2.2, 0.0, 1.8, 0.785])  # rad, NOTES section 9


def two_pandas(gravity=None) -> tuple[CooperativeSystem, np.ndarray, pin.SE3]:
    """Two Pandas facing each other 1.1 m apart, hands down, grasping a load between them.

    Returns the system, the joint configuration it was built at, and the load pose there
    (the TCPs' midpoint, world-aligned).
    """
    left = ca.load_robot(
        "panda", base=se3((0, -0.55, 0), rpy=(0, 0, np.pi / 2)), gravity=gravity, label="left"
    )
    right = ca.load_robot(
        "panda", base=se3((0, 0.55, 0), rpy=(0, 0, -np.pi / 2)), gravity=gravity, label="right"
    )
    q = np.r_[PANDA_Q0, PANDA_Q0]
    tcp_left = left.grasp_pose(left.create_data(), PANDA_Q0).translation
    tcp_right = right.grasp_pose(right.create_data(), PANDA_Q0).translation
    load_pose = se3(0.5 * (tcp_left + tcp_right))
    return CooperativeSystem.from_configuration([left, right], q, load_pose), q, load_pose


def two_planar_arms(n_links=3, gravity=None) -> tuple[CooperativeSystem, np.ndarray, pin.SE3]:
    """Two planar arms of ``n_links`` links, bases 1.2 m apart, holding a bar between them."""
    lengths = [0.5, 0.4, 0.3, 0.2][:n_links]
    masses = [2.0, 1.5, 1.0, 0.5][:n_links]
    left = ca.planar_robot(
        lengths, masses, base=se3((-0.6, 0.0, 0.0)), gravity=gravity, name="left"
    )
    right = ca.planar_robot(
        lengths,
        masses,
        base=se3((0.6, 0.0, 0.0), rpy=(0, 0, np.pi)),
        gravity=gravity,
        name="right",
    )
    q_left = np.array([1.2, -0.9, -0.6, -0.3][:n_links])
    q_right = -q_left
    q = np.r_[q_left, q_right]
    tip_left = left.grasp_pose(left.create_data(), q_left).translation
    tip_right = right.grasp_pose(right.create_data(), q_right).translation
    load_pose = se3(0.5 * (tip_left + tip_right))
    return CooperativeSystem.from_configuration([left, right], q, load_pose), q, load_pose


def box_load() -> ca.RigidLoad:
    """A 2.5 kg box with an off-centre centre of mass (kg, m)."""
    return ca.RigidLoad.box(2.5, (0.1, 0.232, 0.1), com=(0.01, 0.0, -0.02))
