"""Desired paths: velocities and accelerations are the derivatives of the poses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coopadapt.spatial import se3
from coopadapt.trajectory import Circle, FigureEight, Hold, Waypoints

START = se3((0.1, 0.2, 0.3), rpy=(0.1, -0.2, 0.3))
PATHS = [
    pytest.param(
        Waypoints(
            (0.0, 1.0, 2.5),
            (
                START,
                START * se3((0.1, 0, 0.05), rpy=(0, 0, 0.4)),
                START * se3((0, 0.1, 0), rpy=(0.2, 0, 0)),
            ),
        ),
        id="waypoints",
    ),
    pytest.param(Circle(START, 0.05, 2.0, (0, 2), ramp=0.5), id="circle"),
    pytest.param(FigureEight(START, 0.1, 3.0, (0, 1), ramp=0.7), id="figure-eight"),
    pytest.param(Hold(START), id="hold"),
]


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("t", [0.3, 0.6, 1.2, 2.0])
def test_twist_and_acceleration_are_derivatives_of_the_pose(path, t):
    h = 1e-6
    a, b, mid = path.sample(t - h), path.sample(t + h), path.sample(t)
    v = (b.position - a.position) / (2 * h)
    w = pin.log3(b.rotation @ a.rotation.T) / (2 * h)
    np.testing.assert_allclose(mid.twist, np.r_[v, w], atol=1e-7)
    np.testing.assert_allclose(mid.acceleration, (b.twist - a.twist) / (2 * h), atol=1e-5)


def test_paths_start_at_the_start_pose_and_at_rest():
    for path in (p.values[0] for p in PATHS):
        s = path.sample(0.0)
        np.testing.assert_allclose(s.position, START.translation, atol=1e-15)
        np.testing.assert_allclose(s.twist, 0.0, atol=1e-15)
