"""The controller's output at general samples against an independent oracle (tests/oracle.py).

General: q and qdot off the reference and off the grasp closure, the load pose and twist
random, a moving desired path with nonzero velocity and acceleration (angular too), a
squeeze with K_f > 0, exponential, capped and constant weighting with lambda != 0, every
redundancy cost, per-joint gains and adaptation rates. Random states by hypothesis with a
fixed derandomised seed.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopadapt.control import (
    AdaptiveController,
    ControllerState,
    CostSum,
    Gains,
    JointLimitCost,
    ManipulabilityCost,
    QuadraticCost,
    Weighting,
)
from coopadapt.plant.sensors import Measurement
from coopadapt.spatial import se3
from coopadapt.trajectory import Waypoints
from oracle import Oracle, richardson, weighting
from systems import two_pandas, two_planar_arms

# Worst relative mismatch measured over 64 samples (8 per system, weighting and cost), and
# the tolerance (about 10 to 30 times above it): exact formulas agree to 1e-12; what goes
# through a difference of the manipulability gradient (itself a difference) to 1e-9. A
# dropped term, a flipped sign or a transposed matrix moves them by 1e-4 and more.
TOLERANCE = {
    "tau": 1e-10,  # measured 2.6e-12
    "robot_parameter_rate": 1e-9,  # 7.1e-11
    "load_parameter_rate": 1e-11,  # 2.3e-13
    "error": 1e-13,  # 4.3e-16
    "joint_velocity_error": 1e-10,  # 6.1e-13
    "load_velocity_error": 1e-13,  # 3.8e-16
    "reference_velocity": 1e-10,  # 1.8e-12
    "reference_velocity_rate": 1e-8,  # 8.6e-10
    "reference_acceleration": 1e-8,  # 8.6e-10
    "load_reference_velocity": 1e-13,  # 1.1e-15
    "load_reference_velocity_rate": 1e-11,  # 6.6e-13
    "internal_force": 1e-13,  # 1.8e-15
    "internal_force_desired": 1e-13,  # 2.3e-15
    "null_gradient": 1e-9,  # 9.0e-11
}


@functools.cache
def _system(name):
    return two_planar_arms(4) if name == "planar" else two_pandas()


def _costs(kind, system, q):
    out = []
    for robot, s in zip(system.robots, system.slices, strict=True):
        n = robot.nv
        rng = np.random.default_rng(n)
        a = rng.standard_normal((n, n))
        quadratic = QuadraticCost(q[s] + 0.3, m_h=a @ a.T + n * np.eye(n), weight=0.7)
        lo, hi = robot.lower_limits, robot.upper_limits
        lo = np.where(np.isfinite(lo) & (lo > -10), lo, -4.0)
        hi = np.where(np.isfinite(hi) & (hi < 10), hi, 4.0)
        limits = JointLimitCost(np.minimum(lo, q[s] - 1.0), np.maximum(hi, q[s] + 1.0), 0.3)
        manip = ManipulabilityCost(robot, weight=0.2)
        out.append(
            {
                "quadratic": quadratic,
                "joint_limits": limits,
                "manipulability": manip,
                "sum": CostSum((quadratic, limits, manip)),
            }[kind]
        )
    return out


def _trajectory(system, pose):
    if system.task.is_full:
        target = pose * se3((0.06, -0.04, 0.05), rpy=(0.3, -0.2, 0.5))
    else:
        target = pose * se3((0.06, -0.04, 0.0), rpy=(0.0, 0.0, 0.5))
    return Waypoints((0.0, 2.0), (pose, target))


def _sample(system, q0, pose, rng, t):
    n, m, k = system.nv, system.task.dim, system.n_robots
    q = q0 + 0.15 * rng.standard_normal(n)
    qdot = rng.standard_normal(n)
    if system.task.is_full:
        dp, rv = 0.02 * rng.standard_normal(3), 0.1 * rng.standard_normal(3)
    else:
        dp, rv = np.r_[0.02 * rng.standard_normal(2), 0.0], np.r_[0.0, 0.0, 0.1 * rng.normal()]
    rotation = pose.rotation @ se3(rpy=tuple(rv)).rotation
    return Measurement(
        t,
        q,
        qdot,
        pose.translation + dp,
        rotation,
        0.3 * rng.standard_normal(m),
        5.0 * rng.standard_normal(m * k),
    )


def _controller_and_oracle(name, law, cost_kind, seed):
    system, q0, pose = _system(name)
    rng = np.random.default_rng(seed)
    n, m, k = system.nv, system.task.dim, system.n_robots
    p = sum(r.n_parameters for r in system.robots)
    gains = Gains(
        gamma=2.5,
        k_r=rng.uniform(5.0, 15.0, n),
        k_o=rng.uniform(20.0, 60.0, m),
        k_f=rng.uniform(0.2, 0.8, m * k),
        adaptation_robot=rng.uniform(0.01, 0.1, p),
        adaptation_load=rng.uniform(0.2, 1.0, 10),
        null_space_gain=rng.uniform(0.5, 3.0, k),
    )
    costs = _costs(cost_kind, system, q0)
    squeeze = rng.uniform(-10.0, 10.0, m * k)
    trajectory = _trajectory(system, pose)
    controller = AdaptiveController(
        system, trajectory, gains, law, costs=costs, internal_force=squeeze
    )
    oracle = Oracle(
        system,
        trajectory,
        gains,
        lambda t: weighting(law.kind, law.rate, law.w_max, t),
        costs,
        squeeze,
    )
    estimates = ControllerState(
        np.concatenate(
            [r.perturbed_parameters(0.4, seed=seed + i) for i, r in enumerate(system.robots)]
        ),
        np.array([1.3, 0.02, -0.01, 0.03, 0.02, 0.001, 0.03, -0.002, 0.001, 0.025]),
    )
    return system, q0, pose, controller, oracle, estimates, rng


def _relative(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-12))


WEIGHTINGS = {
    "exponential": Weighting("exponential", 0.7),
    "capped": Weighting("capped", 0.9, 2.0),  # caps at t = 0.77 s: samples on both sides
    "constant": Weighting("constant"),
}


@pytest.mark.parametrize(
    ("name", "law", "cost_kind"),
    [
        pytest.param("planar", "exponential", "quadratic", id="planar-exponential-quadratic"),
        pytest.param("planar", "capped", "joint_limits", id="planar-capped-joint-limits"),
        pytest.param("planar", "constant", "manipulability", id="planar-constant-manipulability"),
        pytest.param("planar", "capped", "sum", id="planar-capped-sum"),
        pytest.param("pandas", "exponential", "sum", id="pandas-exponential-sum"),
        pytest.param("pandas", "capped", "quadratic", id="pandas-capped-quadratic"),
        pytest.param("pandas", "constant", "joint_limits", id="pandas-constant-joint-limits"),
    ],
)
@settings(max_examples=6, derandomize=True, deadline=None)
@given(seed=st.integers(0, 2**16), t=st.floats(0.3, 1.7))
def test_controller_matches_the_independent_oracle_at_general_samples(
    name, law, cost_kind, seed, t
):
    system, q0, pose, controller, oracle, estimates, rng = _controller_and_oracle(
        name, WEIGHTINGS[law], cost_kind, seed
    )
    meas = _sample(system, q0, pose, rng, t)
    out = controller.compute(meas, estimates)._asdict()
    expected = oracle(meas, estimates)
    assert expected["weight_rate"] != 0.0 or law != "exponential"
    worst = {key: _relative(out[key], expected[key]) for key in TOLERANCE}
    failed = {key: v for key, v in worst.items() if v > TOLERANCE[key]}
    assert not failed, (failed, worst)
    assert out["weight"] == pytest.approx(expected["weight"], rel=1e-15)
    assert out["weight_rate"] == expected["weight_rate"]


@pytest.mark.parametrize("name", ["planar", "pandas"])
def test_reference_rates_are_the_time_derivatives_of_the_controllers_own_references(name):
    """vdot_r, vdot_o from q, qdot only equal d/dt of the controller's v_r, v_o along the
    sample's motion (q + h qdot, the load moved by its twist, t + h): catches a rate bug
    even where the oracle and the controller would share a misreading of the paper."""
    system, q0, pose, controller, _, estimates, rng = _controller_and_oracle(
        name, WEIGHTINGS["exponential"], "sum", 5
    )
    meas = _sample(system, q0, pose, rng, 0.9)
    twist6 = system.task.embed(meas.load_twist)
    from scipy.spatial.transform import Rotation

    def moved(h):
        return meas._replace(
            t=meas.t + h,
            q=meas.q + h * meas.qdot,
            load_position=meas.load_position + h * twist6[:3],
            load_rotation=Rotation.from_rotvec(h * twist6[3:]).as_matrix() @ meas.load_rotation,
        )

    out = controller.compute(meas, estimates)
    for value, rate in (
        ("reference_velocity", "reference_velocity_rate"),
        ("load_reference_velocity", "load_reference_velocity_rate"),
    ):
        fd = richardson(
            lambda h, v=value: getattr(controller.compute(moved(h), estimates), v), 1e-3
        )
        # measured 3.7e-12 (planar) and 2.8e-12 (Pandas) relative for vdot_r, 3e-13 and
        # 2e-13 for vdot_o; tolerance 1e-10
        assert _relative(getattr(out, rate), fd) < 1e-10, rate
