"""The bench's systems: k Pandas around one box, and a controller at a state of it."""

from __future__ import annotations

import numpy as np

from coopadapt.control import AdaptiveController, ControllerState, Gains, QuadraticCost, Weighting
from coopadapt.model.library import load_robot
from coopadapt.model.load import RigidLoad
from coopadapt.model.system import CooperativeSystem
from coopadapt.plant import Plant
from coopadapt.spatial import se3
from coopadapt.trajectory import Hold

__all__ = ["PANDA_Q0", "bench_load", "pandas_around_load", "controller_and_state"]

PANDA_Q0 = np.array([0.0, -0.4, 0.0, -2.2, 0.0, 1.8, 0.785])  # rad, hands down


def bench_load() -> RigidLoad:
    """The default scenario's box: 2.5 kg, 0.15 x 0.232 x 0.1 m, centre of mass off-centre."""
    return RigidLoad.box(2.5, (0.15, 0.232, 0.1), com=(0.01, 0.0, -0.01))


def pandas_around_load(k: int):
    """K Pandas on a circle of radius 0.55 m facing the centre, hands down, and their load."""
    robots, guesses = [], []
    for i in range(k):
        angle = 2.0 * np.pi * i / k - np.pi / 2
        base = se3((0.55 * np.cos(angle), 0.55 * np.sin(angle), 0.0), rpy=(0, 0, angle + np.pi))
        robots.append(load_robot("panda", base=base, label=f"panda{i}"))
        guesses.append(PANDA_Q0)
    q = np.concatenate(guesses)
    tips = [r.grasp_pose(r.create_data(), PANDA_Q0).translation for r in robots]
    pose = se3(np.mean(tips, axis=0))
    return CooperativeSystem.from_configuration(robots, q, pose), q, pose


def controller_and_state(system, q, pose, load):
    """A 2 ms plant at (q, pose), the paper's controller and wrong estimates.

    The controller holds a pose 2 cm and 3 cm away; the robots' estimates are 30 % off and
    the load's are a 1 kg box's (for the 2.5 kg one).
    """
    plant = Plant(system, load, step=2e-3)
    state = plant.initial_state(pose, q)
    costs = [QuadraticCost(q[s]) for s in system.slices]
    controller = AdaptiveController(
        system, Hold(pose * se3((0.02, 0.0, 0.03))), Gains(), Weighting(), costs=costs
    )
    estimates = ControllerState(
        np.concatenate([r.perturbed_parameters(0.3, seed=i) for i, r in enumerate(system.robots)]),
        RigidLoad.box(1.0, (0.2, 0.2, 0.1)).parameters,
    )
    return plant, state, controller, estimates
