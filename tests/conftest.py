"""Shared fixtures: built-in robots (built once per session) and seeded random states."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import coopadapt as ca

ROBOT_NAMES = ["panda", "xarm7", "baxter_left", "baxter_right", "planar", "ppp"]


@functools.cache
def builtin_robot(name: str) -> ca.Robot:
    """A built-in robot, cached: Robot is immutable."""
    return ca.load_robot(name)


def random_state(robot: ca.Robot, seed: int):
    """A random configuration inside the joint limits and random velocity/acceleration."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower_limits, robot.upper_limits
    q = rng.uniform(lo, hi)
    v = rng.standard_normal(robot.nv)
    w = rng.standard_normal(robot.nv)
    a = rng.standard_normal(robot.nv)
    return q, v, w, a


@pytest.fixture(params=ROBOT_NAMES)
def robot(request) -> ca.Robot:
    return builtin_robot(request.param)
