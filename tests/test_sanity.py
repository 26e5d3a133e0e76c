"""Scene checks: grasps off the load's body and arms that start in collision are reported."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from coopadapt.scenario import build, load_scenario
from coopadapt.scenario.sanity import GRASP_TOLERANCE
from coopadapt.viz.robot_geometry import LINK_RADIUS, link_segments
from coopadapt.viz.scene import LoadShape

ROOT = Path(__file__).resolve().parents[1]
CROSSED = {"left": [1.2, -0.9, -0.6, -0.3], "right": [-1.2, 0.9, 0.6, 0.3]}  # the old example


def _planar(guesses=None):
    data = load_scenario(ROOT / "scenarios" / "planar_4r.toml").resolved()
    if guesses:
        for robot in data["robots"]:
            robot["initial_guess"] = guesses[robot["name"]]
    return load_scenario(data)


def _segment_distance(a0, a1, b0, b1, samples: int = 400) -> float:
    """Smallest distance between two segments, by dense sampling (independent of coal)."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    pa, pb = a0 + s * (a1 - a0), b0 + s * (b1 - b0)
    return float(np.min(np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2)))


def _closest_links(built) -> float:
    system, q = built.system, built.initial_state.q
    chains = [
        link_segments(r, r.create_data(), q[s])[0]
        for r, s in zip(system.robots, system.slices, strict=True)
    ]
    return min(
        _segment_distance(a0, a1, b0, b1)
        for a0, a1 in zip(chains[0][:-1], chains[0][1:], strict=True)
        for b0, b1 in zip(chains[1][:-1], chains[1][1:], strict=True)
    )


@pytest.mark.parametrize(
    "guesses, crossed", [(None, False), (CROSSED, True)], ids=["example", "old-crossed"]
)
def test_planar_arms_warn_exactly_when_their_links_overlap(guesses, crossed, caplog):
    with caplog.at_level(logging.WARNING, logger="coopadapt.scenario.sanity"):
        built = build(_planar(guesses))
    distance = _closest_links(built)
    # measured: the crossed arms' links intersect (sampled distance 1e-4 m); the example's
    # closest links are 0.5 m apart (the bar between them), far from two link radii (0.05 m)
    assert (distance < 2 * LINK_RADIUS) == crossed
    collisions = [r.getMessage() for r in caplog.records if "collision" in r.getMessage()]
    assert len(collisions) == int(crossed)
    if crossed:
        assert "'left'" in collisions[0] and "'right'" in collisions[0]


def test_grasps_off_the_bar_are_named_and_the_fixed_example_grasps_its_ends(caplog):
    with caplog.at_level(logging.WARNING, logger="coopadapt.scenario.sanity"):
        built = build(_planar(CROSSED))
    off = [r.getMessage() for r in caplog.records if "grasps the load" in r.getMessage()]
    assert len(off) == 2 and any("'left'" in m for m in off) and any("'right'" in m for m in off)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="coopadapt.scenario.sanity"):
        built = build(_planar())
    assert not caplog.records
    half = 0.25  # the 0.5 m bar
    for grasp in built.system.transform_grasp_to_load:
        assert abs(abs(grasp.translation[0]) - half) < 0.01  # at an end
        assert abs(grasp.translation[1]) < 1e-6


@pytest.mark.parametrize("name", ["default", "figure1_ppp", "three_arms_plate", "payload_change"])
def test_example_scenes_are_clean(name, caplog):
    with caplog.at_level(logging.WARNING, logger="coopadapt.scenario.sanity"):
        build(load_scenario(ROOT / "scenarios" / f"{name}.toml"))
    assert not caplog.records, [r.getMessage() for r in caplog.records]


def test_body_containment_uses_the_tolerance_from_the_body_size():
    box = LoadShape("box", np.array([0.25, 0.025, 0.025]))
    tolerance = GRASP_TOLERANCE * box.extent  # 0.025 m
    assert box.contains([0.25, 0.0, 0.0], tolerance)  # on the end face
    assert box.contains([0.27, 0.0, 0.0], tolerance)
    assert not box.contains([0.28, 0.0, 0.0], tolerance)
    cylinder = LoadShape("cylinder", np.array([0.2, 0.01]), axis=2)
    assert cylinder.contains([0.15 * np.cos(1.0), 0.15 * np.sin(1.0), 0.0], 0.0)
    assert not cylinder.contains([0.21, 0.0, 0.0], 0.0)
    assert not cylinder.contains([0.0, 0.0, 0.02], 0.0)


def test_a_urdf_whose_meshes_are_missing_is_checked_as_its_chain(tmp_path, caplog):
    from coopadapt.model.library import robot_data_path
    from coopadapt.viz.robot_geometry import urdf_parts

    text = (robot_data_path() / "panda_description/urdf/panda.urdf").read_text()
    copy = tmp_path / "panda.urdf"  # meshes named by a package nobody has
    copy.write_text(text.replace("package://example-robot-data/", "package://nowhere/"))
    data = load_scenario(ROOT / "scenarios" / "default.toml").resolved()
    for robot in data["robots"]:
        robot["model"] = str(copy)
        robot["grasp_frame"] = "panda_hand_tcp"
        robot["locked_joints"] = ["panda_finger_joint1", "panda_finger_joint2"]
    with caplog.at_level(logging.INFO, logger="coopadapt"):
        built = build(load_scenario(data))
    assert urdf_parts(list(built.system.robots)) == [[], []]
    assert any("chain of joints" in r.getMessage() for r in caplog.records)
