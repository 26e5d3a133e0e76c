"""Shared fixtures: built-in robots (built once per session) and seeded random states."""

from __future__ import annotations

import functools
import logging

import numpy as np
import pytest

import coopadapt as ca
from notices import NoticeLog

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


@pytest.fixture
def notices():
    """The notices logged during a test, on the ``coopadapt`` logger itself.

    (pytest's caplog listens at the root logger, which the CLI's ``configure_logging``
    cuts off by setting ``propagate = False``.)
    """
    handler = NoticeLog()
    logger = logging.getLogger("coopadapt")
    level = logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    yield handler
    logger.removeHandler(handler)
    logger.setLevel(level)
