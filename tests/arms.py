"""Every arm of example-robot-data in the standard cooperative scenario (shared by the test
over every arm and docs/experiments/every_arm_table.py).

The standard scenario: two copies of the arm facing each other (the second turned by pi
about the vertical and placed so that, at the same joint positions, the two grasps are
``WIDTH`` apart along x), no initial guess (coopadapt's default start, the same for both),
holding a 2 kg box between the grasps with robot parameters off by up to 30 % and a 1 kg
guess for the load, lifting it 2 cm; gains moderate enough for light wrists at 500 Hz.
Dual-arm robots also hold a box with both of their arms on one base, and two of the
example scenarios run shortened. SO-100 and SO-101 (five joints once the gripper is
locked) and the whole TIAGo URDF (a tree) must be refused up front.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import coopadapt as ca
from coopadapt.model.start import find_start

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

WIDTH = 0.3  # m: between the two grasps
DURATION = 0.3  # s of simulated time per case
SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

CONTROLLER = {
    "k_r": 3.0,  # N m s/rad
    "k_o": [40.0, 40.0, 40.0, 4.0, 4.0, 4.0],  # N s/m and N m s/rad: light loads, light wrists
    "k_f": 0.5,
    "squeeze": 5.0,
    "weighting": {"kind": "capped", "rate": 0.5, "w_max": 3.0},
}
LOAD = {
    "shape": "box",
    "mass": 2.0,
    "size": [WIDTH, 0.3, 0.2],
    "estimate": {"shape": "box", "mass": 1.0, "size": [WIDTH, 0.35, 0.25]},
}


@dataclass(frozen=True)
class ArmCase:
    """One case: an id, the scenario (dict or file), and the refusal expected, if any."""

    id: str
    models: tuple[str, ...]
    scenario: dict
    refused: str | None = None  # a fragment of the one-line refusal


def _scenario(name: str, robots: list[dict], load: dict | None = None) -> dict:
    return {
        "name": name,
        "robots": robots,
        "load": load or LOAD,
        "trajectory": {
            "kind": "waypoints",
            "waypoints": [{"time": DURATION, "translation": [0.0, 0.0, 0.02]}],
        },
        "controller": CONTROLLER,
        "simulation": {"duration": DURATION, "control_rate": 500.0},
        "outputs": {"report": False},
    }


def pair_scenario(model: str) -> dict:
    """Two copies of ``model`` facing each other, grasps ``WIDTH`` apart (see the module)."""
    try:
        grasp = find_start(ca.load_robot(model)).grasp_position
    except ca.CoopAdaptError:  # refused: any placement shows it
        grasp = np.zeros(3)
    centre = grasp[0] + WIDTH / 2
    second = {"position": [2.0 * centre, 2.0 * grasp[1], 0.0], "rpy": [0.0, 0.0, np.pi]}
    robots = [{"model": model, "name": "a"}, {"model": model, "name": "b", "base": second}]
    return _scenario(f"two {model}", robots)


def both_arms_scenario(left: str, right: str) -> dict:
    """Both arms of one robot (one base) hold a box between their default grasps."""
    robots = [{"model": left, "name": "left"}, {"model": right, "name": "right"}]
    return _scenario(f"{left} and {right}", robots)


def file_scenario(name: str) -> dict:
    """An example scenario, shortened to ``DURATION`` and without its report."""
    data = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
    for robot in data["robots"]:  # its URDF paths are relative to scenarios/
        model = robot["model"]
        if model.endswith(".urdf") and not model.startswith("erd:"):
            robot["model"] = str(SCENARIOS / model)
    data["simulation"]["duration"] = DURATION  # the start of its trajectory
    data["outputs"] = {"report": False}
    return data


BUILTIN_ARMS = (
    "panda",
    "xarm7",
    "baxter_left",
    "baxter_right",
    "ur3",
    "ur5",
    "ur10",
    "kinova",
    "z1",
    "talos_left",
    "talos_right",
    "tiago_left",
    "tiago_right",
    "pr2_left",
    "pr2_right",
)
SO_100 = "erd:so_arm_description/urdf/so100.urdf"
SO_101 = "erd:so_arm_description/urdf/so101.urdf"
Z1_URDF = "erd:z1_description/urdf/z1.urdf"
TIAGO_URDF = "erd:tiago_description/robots/tiago_dual.urdf"

ARM_CASES = (
    *(ArmCase(f"{name}-pair", (name, name), pair_scenario(name)) for name in BUILTIN_ARMS),
    ArmCase("z1-urdf-pair", (Z1_URDF,) * 2, pair_scenario(Z1_URDF)),
    ArmCase(
        "so100-refused",
        (SO_100,) * 2,
        pair_scenario(SO_100),
        "has 5 joints, fewer than the 6 rows of the spatial task",
    ),
    ArmCase(
        "so101-refused",
        (SO_101,) * 2,
        pair_scenario(SO_101),
        "has 5 joints, fewer than the 6 rows of the spatial task",
    ),
    ArmCase("tiago-whole-refused", (TIAGO_URDF,) * 2, pair_scenario(TIAGO_URDF), "name a chain"),
    ArmCase(
        "pr2-both-arms", ("pr2_left", "pr2_right"), both_arms_scenario("pr2_left", "pr2_right")
    ),
    ArmCase(
        "tiago-both-arms",
        ("tiago_left", "tiago_right"),
        both_arms_scenario("tiago_left", "tiago_right"),
    ),
    ArmCase(
        "talos-both-arms",
        ("talos_left", "talos_right"),
        both_arms_scenario("talos_left", "talos_right"),
    ),
    ArmCase(
        "tiago_arm_and_panda.toml", ("tiago chain", "panda"), file_scenario("tiago_arm_and_panda")
    ),
    ArmCase("two_ur5.toml", ("ur5 urdf", "ur5 urdf"), file_scenario("two_ur5")),
)
