"""Assumption A4 at one threshold everywhere, and non-finite measurements refused.

A state is refused when a robot's grasp Jacobian (task rows) has its smallest singular
value below ``SINGULAR_THRESHOLD``, by the controller, the plant (both backends) and the
grasp projection alike; each is checked against NumPy's SVD of Pinocchio's Jacobian.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from coopadapt.errors import NonFiniteError, SingularJacobianError
from coopadapt.kernels.closed_chain import position_steps, velocity_steps
from coopadapt.model.system import SINGULAR_THRESHOLD
from coopadapt.plant import Measurement, PlantState
from coopadapt.scenario import build, load_scenario
from coopadapt.sim import run_closed_loop

ROOT = Path(__file__).resolve().parents[1]
THRESHOLD = SINGULAR_THRESHOLD
MARGIN = 1e-6  # states within a relative 1e-6 of the threshold are left out: round-off


def _near_threshold(sigma: float) -> bool:
    return abs(sigma / THRESHOLD - 1.0) < MARGIN


def test_the_compiled_eigenvalue_test_agrees_with_numpys_svd():
    from coopadapt.kernels.linalg import eigenvalues_above

    bound = THRESHOLD**2
    rng = np.random.default_rng(8)
    checked = 0
    for _ in range(3000):
        m = int(rng.choice([2, 3, 6]))
        n = m + int(rng.integers(0, 3))
        u, _ = np.linalg.qr(rng.standard_normal((m, m)))
        v, _ = np.linalg.qr(rng.standard_normal((n, n)))
        s = rng.uniform(0.1, 2.0, m)
        s[0] = 10 ** rng.uniform(-6, -1)  # the smallest, around the threshold (1e-3)
        jac = u @ np.diag(s) @ v[:m]
        sigma = np.linalg.svd(jac, compute_uv=False).min()
        if _near_threshold(sigma):
            continue
        assert eigenvalues_above(jac @ jac.T, bound) == (sigma > THRESHOLD), sigma
        checked += 1
    assert checked > 2900
    assert not eigenvalues_above(np.full((3, 3), np.nan), bound)


@pytest.fixture(scope="module")
def planar():
    data = load_scenario(ROOT / "scenarios" / "planar_4r.toml").resolved()
    data["simulation"]["duration"] = 0.1
    return build(load_scenario(data))


def _states(built, count: int, seed: int):
    """States whose first robot is near its straight (singular) configuration.

    Yields ``(q, qdot, sigma_min per robot)``, the sigmas by NumPy's SVD of Pinocchio's
    task-row grasp Jacobian: the independent reference.
    """
    rng = np.random.default_rng(seed)
    system = built.system
    q0 = built.initial_state.q
    for _ in range(count):
        q = q0.copy()
        s = system.slices[0]
        q[s] = np.r_[rng.uniform(-1, 1), 10 ** rng.uniform(-6, -0.5) * rng.standard_normal(3)]
        qdot = 0.1 * rng.standard_normal(system.nv)
        sigmas = [
            np.linalg.svd(r.grasp_jacobian(r.create_data(), q[sl]), compute_uv=False).min()
            for r, sl in zip(system.robots, system.slices, strict=True)
        ]
        if not any(_near_threshold(x) for x in sigmas):
            yield q, qdot, sigmas


def _measurement(system, q, qdot, **changes):
    m, k = system.task.dim, system.n_robots
    fields = {
        "t": 0.0,
        "q": q,
        "qdot": qdot,
        "load_position": np.array([0.0, 0.6, 0.0]),
        "load_rotation": np.eye(3),
        "load_twist": np.zeros(m),
        "wrenches": np.zeros(m * k),
    }
    fields.update(changes)
    return Measurement(**fields)


def test_the_controller_refuses_exactly_the_states_below_the_threshold(planar):
    # On main, 17 772 of 34 909 such states gave finite torques (some of 1e16 N m).
    refused = accepted = 0
    for q, qdot, sigmas in _states(planar, 300, seed=1):
        meas = _measurement(planar.system, q, qdot)
        if min(sigmas) < THRESHOLD:
            with pytest.raises(SingularJacobianError) as err:
                planar.controller.compute(meas, planar.estimates)
            assert err.value.robot == "left" and err.value.sigma_min < THRESHOLD
            refused += 1
        else:
            out = planar.controller.compute(meas, planar.estimates)
            assert np.isfinite(out.tau).all()
            accepted += 1
    assert refused > 50 and accepted > 50, (refused, accepted)


@pytest.mark.parametrize(
    "call",
    [
        pytest.param(lambda plant, state, tau: plant.accelerations(state, tau).qdd, id="a-solve"),
        # the compiled RK4 step tests its start (robots_regular), as the one solve does
        pytest.param(lambda plant, state, tau: plant.step(state, tau, 1e-3).q, id="an-rk4-step"),
    ],
)
def test_the_plant_refuses_the_same_states(planar, call):
    refused = 0
    for q, qdot, sigmas in _states(planar, 150, seed=2):
        state = PlantState(0.0, q, qdot)
        tau = np.zeros(planar.system.nv)
        if min(sigmas) < THRESHOLD:
            with pytest.raises(SingularJacobianError):
                call(planar.plant, state, tau)
            refused += 1
        else:
            assert np.isfinite(call(planar.plant, state, tau)).all()
    assert refused > 30


def test_the_pinocchio_backend_refuses_a_singular_panda():
    data = load_scenario(ROOT / "scenarios" / "default.toml").resolved()
    data["simulation"]["duration"] = 0.1
    data["simulation"]["backend"] = "pinocchio"
    built = build(load_scenario(data))
    system, plant = built.system, built.plant
    q0 = built.initial_state.q
    straight = q0.copy()
    straight[system.slices[0]] = 0.0  # the Panda's zero configuration: arm straight up
    tau = np.zeros(system.nv)
    seen = set()
    for alpha in np.geomspace(1e-6, 1.0, 25):  # from singular towards the working pose
        q = straight + alpha * (q0 - straight)
        robot, s = system.robots[0], system.slices[0]
        sigma = np.linalg.svd(robot.grasp_jacobian(robot.create_data(), q[s]), compute_uv=False)
        if _near_threshold(sigma.min()):
            continue
        state = PlantState(0.0, q, np.zeros(system.nv))
        if sigma.min() < THRESHOLD:
            with pytest.raises(SingularJacobianError):
                plant.accelerations(state, tau)
            seen.add("refused")
        else:
            plant.accelerations(state, tau)
            seen.add("accepted")
    assert seen == {"refused", "accepted"}


def test_the_grasp_projection_refuses_the_same_states(planar):
    system = planar.system
    rows = np.array(system.task.rows, dtype=np.int64)
    starts = np.array([0] + [s.stop for s in system.slices], dtype=np.int64)
    rng = np.random.default_rng(3)
    refused = 0
    s0, s1 = system.slices
    for q, qdot, _ in _states(planar, 150, seed=4):
        q = np.r_[q[s1], q[s0]]  # the near-singular arm is now robot 1, the one projected
        jac6 = np.zeros((6, system.nv))
        for r, sl in zip(system.robots, system.slices, strict=True):
            jac6[:, sl] = pin.computeFrameJacobian(
                r.model, r.create_data(), q[sl], r.grasp_frame_id, pin.LOCAL_WORLD_ALIGNED
            )
        sigma = np.linalg.svd(jac6[rows][:, system.slices[1]], compute_uv=False).min()
        if _near_threshold(sigma):
            continue
        errors = np.zeros((2, rows.size))
        errors[1] = 1e-6 * rng.standard_normal(rows.size)  # robot 1 must move
        _, _, ok_position = position_steps(rows, starts, jac6, errors, 1e-13, THRESHOLD**2)
        assert ok_position == (sigma > THRESHOLD), sigma
        refused += not ok_position
        grasp0 = np.eye(4)
        _, ok_velocity = velocity_steps(
            rows, starts, qdot, jac6, grasp0, np.eye(4), system.grasp_points, 0.0,
            THRESHOLD**2,
        )  # fmt: skip
        assert ok_velocity == (sigma > THRESHOLD), sigma
    assert refused > 30


FIELDS = ["q", "qdot", "load_position", "load_rotation", "load_twist", "wrenches"]
NAMES = {
    "q": "measured q",
    "qdot": "measured qdot",
    "load_position": "measured load position",
    "load_rotation": "measured load rotation",
    "load_twist": "measured load twist",
    "wrenches": "measured wrenches F_e",
}


@pytest.mark.parametrize("bad", [np.nan, np.inf], ids=["nan", "inf"])
@pytest.mark.parametrize("field", FIELDS)
def test_a_non_finite_measurement_is_refused_by_name(planar, field, bad):
    # main: NaN torques and no error for the load pose, twist and wrenches
    state = planar.initial_state
    meas = _measurement(planar.system, state.q.copy(), state.qdot.copy())
    value = np.array(getattr(meas, field), dtype=float)
    value.flat[1] = bad
    with pytest.raises(NonFiniteError, match=NAMES[field]):
        planar.controller.compute(meas._replace(**{field: value}), planar.estimates)


class _FailingWrenchSensor:
    """A force sensor that starts reading NaN at t = 0.05 s (a broken cable)."""

    def __init__(self, sensors):
        self.sensors = sensors

    def measure(self, state, tau):
        meas = self.sensors.measure(state, tau)
        if meas.t >= 0.05 - 1e-12:
            return meas._replace(wrenches=np.full_like(meas.wrenches, np.nan))
        return meas


def test_the_loop_reports_a_non_finite_measurement_as_a_divergence(planar):
    log = run_closed_loop(
        planar.plant, planar.controller, planar.initial_state, planar.estimates, 0.1,
        planar.control_period, sensors=_FailingWrenchSensor(planar.sensors),
    )  # fmt: skip
    assert log.failure is not None and len(log) == 25  # t = 0 ... 0.048 s recorded
    assert "diverged at t = 0.05 s" in log.failure and "measured wrenches F_e" in log.failure
