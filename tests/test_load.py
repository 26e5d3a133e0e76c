"""The rigid load: Newton-Euler against Pinocchio's free body, P1, P3 and its regressor."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import coopadapt as ca
from coopadapt.kernels.geometry import load_bias6_into
from coopadapt.model.load import load_regressor

GRAVITY = np.array([0.0, 0.0, -9.81])


def _random_load(seed) -> ca.RigidLoad:
    rng = np.random.default_rng(seed)
    base = ca.RigidLoad.box(
        rng.uniform(0.5, 3.0), rng.uniform(0.05, 0.4, 3), com=rng.uniform(-0.1, 0.1, 3)
    )
    rot = pin.exp3(rng.standard_normal(3))
    return ca.RigidLoad(base.mass, base.com, rot @ base.inertia_com @ rot.T)


def _random_motion(seed):
    rng = np.random.default_rng(100 + seed)
    return pin.exp3(rng.standard_normal(3)), rng.standard_normal(6), rng.standard_normal(6)


LOADS = [pytest.param(s, id=f"load{s}") for s in range(3)]


@pytest.mark.parametrize("seed", LOADS)
def test_equations_of_motion_match_pinocchio_free_body(seed):
    """M xdd + N xdot + G_l equals Pinocchio's RNEA of a free-flyer with the same inertia."""
    load = _random_load(seed)
    rotation, twist, accel = _random_motion(seed)
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "load")
    model.appendBodyToJoint(
        joint, pin.Inertia(load.mass, load.com, load.inertia_com), pin.SE3.Identity()
    )
    model.gravity = pin.Motion(GRAVITY, np.zeros(3))
    q = np.r_[np.zeros(3), pin.Quaternion(rotation).coeffs()]
    # world twist about the frame origin -> body twist, and its body-frame derivative
    v_body = np.r_[rotation.T @ twist[:3], rotation.T @ twist[3:]]
    a_body = np.r_[
        rotation.T @ accel[:3] - np.cross(v_body[3:], v_body[:3]), rotation.T @ accel[3:]
    ]
    wrench_body = pin.rnea(model, model.createData(), q, v_body, a_body)
    expected = np.r_[rotation @ wrench_body[:3], rotation @ wrench_body[3:]]
    got = (
        load.mass_matrix(rotation) @ accel
        + load.coriolis_matrix(rotation, twist) @ twist
        + load.gravity_wrench(rotation, GRAVITY)
    )
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("seed", LOADS)
def test_regressor_times_parameters_equals_dynamics(seed):
    load = _random_load(seed)
    rotation, twist, accel = _random_motion(seed)
    v_ref = np.random.default_rng(seed).standard_normal(6)
    y = load.regressor(rotation, twist, v_ref, accel, GRAVITY)
    expected = (
        load.mass_matrix(rotation) @ accel
        + load.coriolis_matrix(rotation, twist) @ v_ref
        + load.gravity_wrench(rotation, GRAVITY)
    )
    assert y.shape == (6, 10)
    np.testing.assert_allclose(y @ load.parameters, expected, rtol=1e-12, atol=1e-12)
    # the regressor never depends on the load's own parameters
    other = _random_load(seed + 10)
    np.testing.assert_array_equal(y, load_regressor(rotation, twist, v_ref, accel, GRAVITY))
    assert not np.allclose(y @ other.parameters, expected)


@pytest.mark.parametrize("gravity", [GRAVITY, np.zeros(3)], ids=["gravity", "no-gravity"])
@pytest.mark.parametrize("seed", LOADS)
def test_the_plants_closed_form_bias_is_coriolis_and_gravity(seed, gravity):
    """``load_bias6_into`` (the plant's factorisation) equals ``N(xdot) xdot + G_l``.

    Measured: 3e-17 of the largest entry over ten seeds with gravity; without it the
    velocity terms alone are compared, so a wrong sign or factor in any of them moves it
    O(1).
    """
    load = _random_load(seed)
    rotation, twist, _ = _random_motion(seed)
    got = np.empty(6)
    load_bias6_into(rotation, twist, gravity, load.parameters, got)
    coriolis = load.coriolis_matrix(rotation, twist) @ twist
    expected = coriolis + load.gravity_wrench(rotation, gravity)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14 * np.abs(expected).max())


@pytest.mark.parametrize("seed", LOADS)
def test_mass_matrix_rate_minus_twice_coriolis_is_skew(seed):
    """P3, with Mdot a finite difference of M(R) along R(t) = exp(w t) R."""
    load = _random_load(seed)
    rotation, twist, _ = _random_motion(seed)
    h = 1e-6
    w = twist[3:]
    m_dot = (
        load.mass_matrix(pin.exp3(h * w) @ rotation) - load.mass_matrix(pin.exp3(-h * w) @ rotation)
    ) / (2 * h)
    skew_part = m_dot - 2 * load.coriolis_matrix(rotation, twist)
    assert np.abs(skew_part + skew_part.T).max() < 1e-8


@pytest.mark.parametrize("seed", LOADS)
def test_mass_matrix_is_symmetric_positive_definite(seed):
    """P1 for the load."""
    m = _random_load(seed).mass_matrix(_random_motion(seed)[0])
    np.testing.assert_allclose(m, m.T, atol=1e-15)
    assert np.linalg.eigvalsh(m).min() > 0.0


def test_parameters_round_trip_and_box_inertia():
    box = ca.RigidLoad.box(2.5, (0.3, 0.2, 0.1), com=(0.01, -0.02, 0.03))
    again = ca.RigidLoad.from_parameters(box.parameters)
    np.testing.assert_allclose(again.com, box.com, atol=1e-14)
    np.testing.assert_allclose(again.inertia_com, box.inertia_com, atol=1e-14)
    np.testing.assert_allclose(
        np.diag(box.inertia_com), 2.5 / 12 * np.array([0.05, 0.1, 0.13]), rtol=1e-14
    )
    cyl = ca.RigidLoad.cylinder(1.0, 0.1, 0.4, axis="x")
    np.testing.assert_allclose(np.diag(cyl.inertia_com), [0.005, (0.03 + 0.16) / 12, 0.19 / 12])


def test_energy_rate_equals_power_of_the_applied_wrench():
    """dE/dt = xdot^T F_o along a motion integrated from the equations of motion (P3 again)."""
    load = _random_load(4)
    rotation, twist, _ = _random_motion(4)
    wrench = np.array([1.0, -2.0, 30.0, 0.1, 0.2, -0.3])

    def accel(rot, tw):
        rhs = wrench - load.coriolis_matrix(rot, tw) @ tw - load.gravity_wrench(rot, GRAVITY)
        return np.linalg.solve(load.mass_matrix(rot), rhs)

    def energy(pos, rot, tw):
        return load.kinetic_energy(rot, tw) + load.potential_energy(pos, rot, GRAVITY)

    h = 1e-5
    pos = np.zeros(3)
    acc = accel(rotation, twist)

    # second-order step forward and back in time
    def step(sign):
        tw_mid = twist + sign * 0.5 * h * acc
        a_mid = accel(pin.exp3(sign * 0.5 * h * twist[3:]) @ rotation, tw_mid)
        return (
            pos + sign * h * tw_mid[:3],
            pin.exp3(sign * h * tw_mid[3:]) @ rotation,
            twist + sign * h * a_mid,
        )

    rate = (energy(*step(+1)) - energy(*step(-1))) / (2 * h)
    assert rate == pytest.approx(twist @ wrench, rel=1e-6)
