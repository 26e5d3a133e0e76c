"""The Panda's D, C qdot and G against MuJoCo, an independent implementation."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import coopadapt as ca
from conftest import builtin_robot
from coopadapt.model.library import robot_data_path

mujoco = pytest.importorskip("mujoco")

PANDA_URDF = "panda_description/urdf/panda.urdf"


def _stripped_urdf(tmp_path):
    """The Panda URDF without <visual>/<collision> (MuJoCo cannot resolve package:// meshes)."""
    tree = ET.parse(robot_data_path() / PANDA_URDF)
    root = tree.getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", {"fusestatic": "false", "discardvisual": "true"})
    path = tmp_path / "panda_bare.urdf"
    tree.write(path)
    return path


@pytest.fixture(scope="module")
def mujoco_panda(tmp_path_factory):
    path = _stripped_urdf(tmp_path_factory.mktemp("urdf"))
    model = mujoco.MjModel.from_xml_path(str(path))
    model.opt.gravity[:] = (0.0, 0.0, -9.81)
    return model, path


def _mujoco_terms(model, q, v):
    data = mujoco.MjData(model)
    data.qpos[:] = q
    data.qvel[:] = v
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    bias = data.qfrc_bias.copy()  # C qdot + G
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    return full, bias, data.qfrc_bias.copy()


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_full_panda_dynamics_match_mujoco(mujoco_panda, seed):
    mj_model, path = mujoco_panda
    robot = ca.Robot.from_urdf(path, "panda_hand_tcp", locked_joints=())  # fingers move too
    assert robot.nv == mj_model.nv == 9
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.lower_limits, robot.upper_limits)
    v = rng.standard_normal(robot.nv)
    d_mj, bias_mj, g_mj = _mujoco_terms(mj_model, q, v)
    data = robot.create_data()
    np.testing.assert_allclose(robot.mass_matrix(data, q), d_mj, rtol=0, atol=1e-9)
    np.testing.assert_allclose(robot.gravity_torque(data, q), g_mj, rtol=0, atol=1e-9)
    cqd = robot.coriolis_matrix(data, q, v) @ v
    np.testing.assert_allclose(cqd, bias_mj - g_mj, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1])
def test_builtin_panda_with_locked_fingers_matches_mujoco_arm_block(mujoco_panda, seed):
    """Locking the fingers at 0 must give the 7x7 arm block of the full model."""
    mj_model, _ = mujoco_panda
    robot = builtin_robot("panda")
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.lower_limits, robot.upper_limits)
    v = rng.standard_normal(7)
    d_mj, bias_mj, g_mj = _mujoco_terms(mj_model, np.r_[q, 0.0, 0.0], np.r_[v, 0.0, 0.0])
    data = robot.create_data()
    np.testing.assert_allclose(robot.mass_matrix(data, q), d_mj[:7, :7], rtol=0, atol=1e-9)
    np.testing.assert_allclose(robot.bias_torque(data, q, v), bias_mj[:7], rtol=0, atol=1e-9)
    np.testing.assert_allclose(robot.gravity_torque(data, q), g_mj[:7], rtol=0, atol=1e-9)
