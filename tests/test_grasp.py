"""Grasp geometry: G G^+ = I, internal forces, T_i^T on twists, planar = spatial restricted."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import coopadapt as ca

TASKS = [
    pytest.param(ca.SPATIAL, id="spatial"),
    pytest.param(ca.PLANAR, id="planar"),
    pytest.param(ca.PLANAR_TRANSLATION, id="planar_translation"),
]


def _offsets(k, task, seed=0):
    rng = np.random.default_rng(seed)
    r = rng.uniform(-0.5, 0.5, (k, 3))
    if task is not ca.SPATIAL:
        r[:, 2] = 0.0
    return r


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("k", [2, 3, 4])
@pytest.mark.parametrize("weighted", [False, True], ids=["plain", "weighted"])
def test_grasp_matrix_right_inverse_and_internal_forces(task, k, weighted):
    g = ca.grasp_matrix(_offsets(k, task), task)
    m = task.dim
    assert g.shape == (m, m * k)
    weight = None
    if weighted:
        a = np.random.default_rng(k).standard_normal((m * k, m * k))
        weight = a @ a.T + np.eye(m * k)
    g_pinv = ca.grasp_matrix_pinv(g, weight)
    np.testing.assert_allclose(g @ g_pinv, np.eye(m), atol=1e-12)
    proj = ca.internal_force_projector(g, g_pinv)
    forces = np.random.default_rng(1).standard_normal((m * k, 5))
    np.testing.assert_allclose(g @ proj @ forces, 0.0, atol=1e-12)
    np.testing.assert_allclose(proj @ proj, proj, atol=1e-12)
    if weight is None:
        np.testing.assert_allclose(g_pinv, np.linalg.pinv(g), atol=1e-12)


def test_transform_transpose_maps_load_twist_to_grasp_point_velocity():
    """FD of the grasp point of a rigidly moving load equals T_i^T xdot."""
    rng = np.random.default_rng(3)
    rotation0 = pin.exp3(rng.standard_normal(3))
    position0 = rng.standard_normal(3)
    offset_body = np.array([0.2, -0.1, 0.05])
    twist = rng.standard_normal(6)
    h = 1e-6

    def grasp_pose(t):
        rot = pin.exp3(twist[3:] * t) @ rotation0
        return position0 + twist[:3] * t + rot @ offset_body, rot

    (p_plus, r_plus), (p_minus, r_minus) = grasp_pose(h), grasp_pose(-h)
    fd = np.r_[(p_plus - p_minus) / (2 * h), pin.log3(r_plus @ r_minus.T) / (2 * h)]
    t_i = ca.grasp_transform(rotation0 @ offset_body)
    np.testing.assert_allclose(t_i.T @ twist, fd, atol=1e-8)


def test_planar_grasp_matrix_is_the_spatial_one_restricted():
    offsets = _offsets(3, ca.PLANAR)
    spatial = ca.grasp_matrix(offsets, ca.SPATIAL)
    planar = ca.grasp_matrix(offsets, ca.PLANAR)
    rows = [0, 1, 5]
    cols = [6 * i + r for i in range(3) for r in rows]
    np.testing.assert_array_equal(planar, spatial[np.ix_(rows, cols)])
    # an in-plane wrench set maps to the same load wrench either way
    f_planar = np.random.default_rng(0).standard_normal(9)
    f_spatial = np.zeros(18)
    f_spatial[cols] = f_planar
    np.testing.assert_allclose((spatial @ f_spatial)[rows], planar @ f_planar, atol=1e-14)
    # and in-plane internal forces of the planar problem are internal in 3-D too
    proj = ca.internal_force_projector(planar, ca.grasp_matrix_pinv(planar))
    f_spatial[cols] = proj @ f_planar
    np.testing.assert_allclose(spatial @ f_spatial, 0.0, atol=1e-12)


@pytest.mark.parametrize("task", TASKS)
def test_grasp_matrix_is_the_row_of_grasp_transforms(task):
    offsets = _offsets(3, task, seed=5)
    expected = np.hstack([ca.grasp_transform(r, task) for r in offsets])
    np.testing.assert_array_equal(ca.grasp_matrix(offsets, task), expected)
