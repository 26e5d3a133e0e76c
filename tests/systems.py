"""Small cooperative systems shared by the plant and controller tests."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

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


def true_estimates(system, load):
    """The controller state holding the true parameters (for the exact-parameter claims)."""
    from coopadapt.control import ControllerState

    return ControllerState(np.concatenate([r.parameters for r in system.robots]), load.parameters)


def wrong_estimates(system, relative=0.3, load_mass=1.0):
    """Robot parameters off by up to ``relative`` and a 1 kg box guess for the load."""
    from coopadapt.control import ControllerState

    robots = np.concatenate(
        [r.perturbed_parameters(relative, seed=i) for i, r in enumerate(system.robots)]
    )
    return ControllerState(robots, ca.RigidLoad.box(load_mass, (0.1, 0.2, 0.1)).parameters)


def two_ppp_robots() -> tuple[CooperativeSystem, np.ndarray, pin.SE3]:
    """Two of the paper's Figure 1 PPP robots, bases 1 m apart, holding a load between them."""
    left = ca.ppp_robot(base=se3((-0.5, 0.0, 0.0)), name="left")
    right = ca.ppp_robot(base=se3((0.5, 0.0, 0.0)), name="right")
    q_left = np.array([0.2, 0.1, 0.1])
    q_right = np.array([-0.2, 0.1, -0.1])
    q = np.r_[q_left, q_right]
    tips = [
        r.grasp_pose(r.create_data(), qq).translation
        for r, qq in ((left, q_left), (right, q_right))
    ]
    load_pose = se3(0.5 * (tips[0] + tips[1]))
    return CooperativeSystem.from_configuration([left, right], q, load_pose), q, load_pose


def run_loop(
    system,
    q,
    load_pose,
    *,
    trajectory,
    duration,
    period,
    load=None,
    estimates=None,
    gains=None,
    weighting=None,
    costs=None,
    variant="adaptive",
    internal_force=None,
    plant_step=None,
    record_lyapunov=True,
    composite=None,
):
    """Build the plant and controller and run the closed loop; returns (log, controller).

    ``composite`` (a :class:`coopadapt.control.Composite`) runs the composite law instead.
    """
    from coopadapt.control import AdaptiveController, CompositeController, Gains, Weighting
    from coopadapt.plant import Plant
    from coopadapt.sim import run_closed_loop

    load = box_load() if load is None else load
    plant = Plant(system, load, step=period if plant_step is None else plant_step)
    state = plant.initial_state(load_pose, q)
    law = {"variant": variant} if composite is None else {"composite": composite}
    controller = (AdaptiveController if composite is None else CompositeController)(
        system,
        trajectory,
        gains or Gains(),
        weighting or Weighting(),
        costs=costs,
        internal_force=internal_force,
        control_period=period,
        **law,
    )
    estimates = true_estimates(system, load) if estimates is None else estimates
    log = run_closed_loop(
        plant, controller, state, estimates, duration, period, record_lyapunov=record_lyapunov
    )
    return log, controller


def squeeze_wrenches(system, newtons):
    """Push each grasp towards the load frame origin (load-frame axes), (m k,)."""
    m = system.task.dim
    out = np.zeros(m * system.n_robots)
    for i, g in enumerate(system.transform_grasp_to_load):
        direction = -g.translation / np.linalg.norm(g.translation)
        out[i * m : i * m + 2] = newtons * direction[:2]
    return out


def rich_weighting():
    """The capped weighting of the rich-condition runs: lambda = 1.5/s until w = 2.5 (0.61 s)."""
    return ca.control.Weighting("capped", 1.5, 2.5)


def run_rich(system, q, pose, *, period, duration, gains, wrong=True, costs=True, composite=None):
    """A run in rich conditions; returns (log, controller).

    A moving target (4 to 5 cm and, in 6-D, 0.1 to 0.2 rad about every axis), the capped
    weighting on both sides of its cap, a quadratic plus joint-limit cost (``costs``), a
    10 N squeeze, wrong estimates (``wrong``); ``composite`` runs the composite law.
    """
    from coopadapt.control import CostSum, JointLimitCost, QuadraticCost
    from coopadapt.trajectory import Waypoints

    turn = (0.1, -0.1, 0.2) if system.task.is_full else (0.0, 0.0, 0.2)
    target = pose * se3((0.04, -0.03, 0.03 if system.task.is_full else 0.0), rpy=turn)
    terms = [
        CostSum((QuadraticCost(q[s] + 0.2), JointLimitCost(q[s] - 2.5, q[s] + 2.5, 0.1)))
        for s in system.slices
    ]
    return run_loop(
        system,
        q,
        pose,
        trajectory=Waypoints((0.0, duration), (pose, target)),
        duration=duration,
        period=period,
        estimates=wrong_estimates(system) if wrong else None,
        gains=gains,
        weighting=rich_weighting(),
        costs=terms if costs else None,
        internal_force=squeeze_wrenches(system, 10.0),
        composite=composite,
    )


def branching_tree(parents=(0, 1, 2, 1, 4, 0, 6, 3, 8)) -> pin.Model:
    """A branching tree of every one-velocity joint kind, with off-axis bodies and gravity.

    ``parents``: each joint's parent (joint i + 1's); by default 3 and 4 branch off 1, 6 is
    a second root, and 8 hangs off 3 after other branches (not in depth-first order).
    """
    rng = np.random.default_rng(7)
    model = pin.Model()
    kinds = [
        pin.JointModelRX(), pin.JointModelPY(),
        pin.JointModelRevoluteUnaligned(np.array([0.6, 0.0, 0.8])),
        pin.JointModelPrismaticUnaligned(np.array([0.0, 0.6, 0.8])),
        pin.JointModelRUBZ(), pin.JointModelRZ(), pin.JointModelPX(),
        pin.JointModelHelicalUnaligned(np.array([0.8, 0.6, 0.0]), 0.05), pin.JointModelHZ(-0.1),
    ]  # fmt: skip
    for i, (kind, parent) in enumerate(zip(kinds, parents, strict=True)):
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        joint = model.addJoint(parent, kind, placement, f"j{i}")
        inertia = pin.Inertia(
            rng.uniform(0.5, 2.0), 0.2 * rng.normal(size=3), np.diag(rng.uniform(0.1, 0.3, 3))
        )
        model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    model.gravity = pin.Motion(np.array([0.3, -0.2, -9.81]), np.zeros(3))
    return model


#: the three systems the kernel tests run on, as pytest parameters (each a maker of
#: ``(system, q, load_pose)``)
SYSTEMS = [
    pytest.param(two_pandas, id="pandas"),
    pytest.param(two_planar_arms, id="planar-3R"),
    pytest.param(two_ppp_robots, id="ppp"),
]
