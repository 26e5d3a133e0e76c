"""Desired paths: velocities and accelerations are the derivatives of the poses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coopadapt.kernels.paths import path_sample_into
from coopadapt.spatial import se3
from coopadapt.trajectory import Circle, FigureEight, Hold, Waypoints, pack_desired, unpack_desired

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


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("t", [-0.1, 0.3, 1.0, 2.0, 3.0])
def test_packed_samples_hold_the_samples_numbers_in_new_arrays(path, t):
    packed = path.sample_packed(t)
    sample = path.sample(t)
    # the fields one by one, each from the plain sample (the controller's kernel reads these)
    assert np.array_equal(packed[:3], sample.position)
    assert np.array_equal(packed[3:12].reshape(3, 3), sample.rotation)
    assert np.array_equal(packed[12:18], sample.twist)
    assert np.array_equal(packed[18:24], sample.acceleration)
    assert np.array_equal(pack_desired(sample), packed)
    assert sample.rotation.shape == (3, 3) and sample.rotation.flags.c_contiguous
    # each call a new array: a caller that keeps one is not overwritten by the next
    again = path.sample_packed(t)
    assert again is not packed and not np.shares_memory(again, packed)
    assert np.array_equal(unpack_desired(packed).rotation, sample.rotation)
    # what the controller's kernel samples itself from the path's input: the same numbers
    path_input = path.path_input(t)
    out = np.full(24, np.nan)
    path_sample_into(t, path_input, out)
    assert np.array_equal(out, packed)
    assert path_input[0] in (0.0, 1.0)  # packed, or a leg sampled in the kernel
