"""The closed-chain plant against Pinocchio's ``constraintDynamics``, an independent oracle.

Our plant solves its own KKT system (:mod:`coopadapt.plant.dynamics`), assembled from each
robot's D, C qdot + G, J_e, Jdot_e qdot and the load's Newton-Euler terms of
:mod:`coopadapt.model.load`. Here the two-Panda system is rebuilt as ONE Pinocchio model:
both arms (joint and frame names prefixed so that ``appendModel`` accepts them) and a
free-flyer joint carrying the load body. Each grasp is a bilateral 6-D constraint
(``RigidConstraintModel``, ``CONTACT_6D``, ``LOCAL``) between the arm's grasp frame (c1) and
the grasp placement on the load (c2), without Baumgarte correction, and ``constraintDynamics``
with ``mu = 0`` (an exact solve) gives the joint accelerations, the free-flyer acceleration
and the constraint forces.

Conventions of the oracle (each one is checked by a test below, not assumed):

* free flyer: ``q = [p, quaternion x y z w]``, ``v = [R^T v_o; R^T w]`` (body twist) and
  ``ddq`` is the time derivative of that body twist, so that the world-frame derivative of
  our load twist is ``a_o = R (a_lin + w_b x v_b)``, ``wdot = R a_ang``;
* contact force i (``contact_datas[i].contact_force``, also ``data.lambda_c[6i:6i+6]``): the
  wrench applied ON joint1's body (robot i's hand) BY joint2's body (the load), in the axes of
  c1 (robot i's grasp frame) and about its origin (the grasp point). The wrench applied by
  robot i on the load, world axes, about the grasp point, is therefore ``-[R_c1 f; R_c1 n]``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest

from coopadapt.plant.plant import Plant, PlantState
from coopadapt.spatial import se3
from systems import box_load, two_pandas

RTOL = 1e-9  # relative to max(1, largest entry of the reference)
SEEDS = [0, 1, 2]
GRAVITIES = {"gravity": None, "zero-gravity": np.zeros(3)}
_LOCAL = pin.ReferenceFrame.LOCAL


@dataclass(frozen=True)
class Oracle:
    """The combined Pinocchio model of the arms and the load, with one constraint per grasp."""

    model: pin.Model
    constraints: list  # pin.RigidConstraintModel, one per robot
    load_joint: int
    hand_frames: list[int]  # robot i's grasp frame (c1 of constraint i)
    load_frames: list[int]  # robot i's grasp placement on the load (c2 of constraint i)


@dataclass(frozen=True)
class OracleSolution:
    ddq: np.ndarray  # (nv + 6,)
    forces: list  # pin.Force per constraint, c1 axes, about c1's origin
    hand_placements: list  # oMc1 per constraint


def _prefixed(model: pin.Model, prefix: str) -> pin.Model:
    """A copy of ``model`` whose joint and frame names (not the universe's) start with prefix."""
    out = pin.Model(model)
    for joint in range(1, out.njoints):
        out.names[joint] = prefix + out.names[joint]
    for index in range(1, len(out.frames)):
        frame = out.frames[index]
        frame.name = prefix + frame.name
        out.frames[index] = frame
    return out


def _build_oracle(system, load) -> Oracle:
    model = _prefixed(system.robots[0].model, "r0_")
    for i, robot in enumerate(system.robots[1:], start=1):
        model = pin.appendModel(model, _prefixed(robot.model, f"r{i}_"), 0, pin.SE3.Identity())
    assert model.nv == system.nv  # the arms' joints come first, in the plant's order
    load_joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "load")
    model.appendBodyToJoint(
        load_joint, pin.Inertia(load.mass, load.com, load.inertia_com), pin.SE3.Identity()
    )
    model.gravity = pin.Motion(system.gravity, np.zeros(3))
    constraints, hand_frames, load_frames = [], [], []
    for i, (robot, grasp) in enumerate(
        zip(system.robots, system.transform_grasp_to_load, strict=True)
    ):
        hand = model.getFrameId(f"r{i}_{robot.model.frames[robot.grasp_frame_id].name}")
        on_load = model.addFrame(
            pin.Frame(f"load_grasp_{i}", load_joint, 0, grasp, pin.FrameType.OP_FRAME), False
        )
        frame = model.frames[hand]
        constraint = pin.RigidConstraintModel(
            pin.ContactType.CONTACT_6D,
            model,
            frame.parentJoint,
            frame.placement,
            load_joint,
            grasp,
            _LOCAL,
        )
        constraint.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(0.0, 0.0))
        constraints.append(constraint)
        hand_frames.append(hand)
        load_frames.append(on_load)
    return Oracle(model, constraints, load_joint, hand_frames, load_frames)


@functools.cache
def _case(gravity_id: str):
    """Plant, configuration, nominal load pose and oracle for one gravity (built once)."""
    system, q0, load_pose = two_pandas(gravity=GRAVITIES[gravity_id])
    load = box_load()
    return Plant(system, load), q0, load_pose, _build_oracle(system, load)


def _random_state(plant: Plant, q0: np.ndarray, load_pose: pin.SE3, seed: int):
    """A consistent closed-chain state near q0, the load tilted and moving; random torques."""
    rng = np.random.default_rng(seed)
    pose = load_pose * se3(0.02 * rng.standard_normal(3), rpy=0.2 * rng.standard_normal(3))
    q_guess = q0 + 0.05 * rng.standard_normal(q0.size)
    state = plant.initial_state(pose, q_guess, load_twist=0.5 * rng.standard_normal(6))
    assert plant.grasp_residual(state) < 1e-10
    tau = 5.0 * rng.standard_normal(q0.size)  # N m
    return state, tau


def _oracle_coordinates(plant: Plant, state: PlantState):
    """The combined model's (q, v) for a plant state, with the load rotation R."""
    pose = plant.load_pose(state)
    rotation = pose.rotation
    twist = plant.load_twist(state)
    body_twist = np.r_[rotation.T @ twist[:3], rotation.T @ twist[3:]]
    q = np.r_[state.q, pin.SE3ToXYZQUAT(pose)]
    v = np.r_[state.qdot, body_twist]
    return q, v, rotation


def _solve_oracle(oracle: Oracle, q: np.ndarray, v: np.ndarray, tau: np.ndarray):
    data = oracle.model.createData()
    datas = [c.createData() for c in oracle.constraints]
    pin.initConstraintDynamics(oracle.model, data, oracle.constraints, datas)
    exact = pin.ProximalSettings(1e-14, 1e-14, 0.0, 1)  # mu = 0: one exact KKT solve
    ddq = pin.constraintDynamics(oracle.model, data, q, v, tau, oracle.constraints, datas, exact)
    for d in datas:  # the mapped state satisfies the grasps: position and velocity
        assert np.abs(d.contact_placement_error.vector).max() < 1e-10
        assert np.abs(d.contact_velocity_error.vector).max() < 1e-10
    return OracleSolution(
        ddq.copy(), [d.contact_force.copy() for d in datas], [d.oMc1.copy() for d in datas]
    )


def _world_load_acceleration(rotation, body_twist, body_acceleration) -> np.ndarray:
    """d/dt [v_o; w] in world axes from the free flyer's body twist and its derivative."""
    v_b, w_b = body_twist[:3], body_twist[3:]
    a_lin, a_ang = body_acceleration[:3], body_acceleration[3:]
    return np.r_[rotation @ (a_lin + np.cross(w_b, v_b)), rotation @ a_ang]


def _robot_on_load_wrenches(solution: OracleSolution) -> np.ndarray:
    """Stacked [f; eta] applied BY each robot ON the load, world axes, about the grasp point."""
    out = []
    for force, placement in zip(solution.forces, solution.hand_placements, strict=True):
        rot = placement.rotation
        out.append(-np.r_[rot @ force.linear, rot @ force.angular])
    return np.concatenate(out)


def _assert_close(actual, expected, what: str, rtol: float = RTOL):
    actual, expected = np.asarray(actual), np.asarray(expected)
    error = np.abs(actual - expected).max()
    scale = max(1.0, np.abs(expected).max())
    assert error <= rtol * scale, f"{what}: max abs error {error:.3e} at scale {scale:.3e}"


_PARAMS = pytest.mark.parametrize(
    "gravity_id, seed",
    [(g, s) for g in GRAVITIES for s in SEEDS],
    ids=[f"{g}-seed{s}" for g in GRAVITIES for s in SEEDS],
)


@pytest.mark.parametrize("seed", SEEDS, ids=[f"seed{s}" for s in SEEDS])
def test_free_flyer_acceleration_conversion_matches_finite_difference(seed):
    """The body-to-world conversion of the free flyer's ddq, by central differences."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "load")
    rng = np.random.default_rng(seed)
    q0 = pin.SE3ToXYZQUAT(se3(rng.standard_normal(3), rpy=rng.uniform(-np.pi, np.pi, 3)))
    body_twist, body_acc = rng.standard_normal(6), rng.standard_normal(6)

    def world_twist(t):
        # g(t) = g0 exp(v t + a t^2 / 2) + O(t^3) along the body twist v + a t
        q = pin.integrate(model, q0, body_twist * t + 0.5 * body_acc * t**2)
        rot = pin.XYZQUATToSE3(q).rotation
        nu = body_twist + body_acc * t
        return np.r_[rot @ nu[:3], rot @ nu[3:]]

    h = 1e-5
    numeric = (world_twist(h) - world_twist(-h)) / (2.0 * h)
    rotation = pin.XYZQUATToSE3(q0).rotation
    _assert_close(
        _world_load_acceleration(rotation, body_twist, body_acc), numeric, "d/dt twist", 1e-8
    )


@_PARAMS
def test_pinocchio_contact_force_acts_on_robot_hand_in_grasp_frame_and_opposite_on_load(
    gravity_id, seed
):
    """Pinocchio's own equation of motion fixes the meaning of its contact forces.

    ``M ddq + b - tau = sum_i (J_c1_i - J_c2_i)^T lambda_i`` with both Jacobians LOCAL
    (c1 and c2 coincide): lambda_i acts on the hand, minus lambda_i on the load.
    """
    plant, q0, load_pose, oracle = _case(gravity_id)
    state, tau = _random_state(plant, q0, load_pose, seed)
    q, v, _ = _oracle_coordinates(plant, state)
    tau_full = np.r_[tau, np.zeros(6)]
    solution = _solve_oracle(oracle, q, v, tau_full)
    model = oracle.model
    data = model.createData()
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    lhs = mass @ solution.ddq + pin.nonLinearEffects(model, data, q, v) - tau_full
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    rhs = np.zeros(model.nv)
    for hand, on_load, force in zip(
        oracle.hand_frames, oracle.load_frames, solution.forces, strict=True
    ):
        jac_hand = pin.getFrameJacobian(model, data, hand, _LOCAL)
        jac_load = pin.getFrameJacobian(model, data, on_load, _LOCAL)
        rhs += (jac_hand - jac_load).T @ force.vector
    _assert_close(lhs, rhs, "generalized constraint forces")


@_PARAMS
def test_kkt_accelerations_and_wrenches_match_pinocchio_constraint_dynamics(gravity_id, seed):
    """qdd, the load acceleration and the grasp wrenches F_e equal the oracle's."""
    plant, q0, load_pose, oracle = _case(gravity_id)
    state, tau = _random_state(plant, q0, load_pose, seed)
    q, v, rotation = _oracle_coordinates(plant, state)
    solution = _solve_oracle(oracle, q, v, np.r_[tau, np.zeros(6)])
    ours = plant.accelerations(state, tau)
    n = plant.system.nv
    _assert_close(ours.qdd, solution.ddq[:n], "qdd")
    expected_load = _world_load_acceleration(rotation, v[n:], solution.ddq[n:])
    _assert_close(ours.load_acceleration, expected_load, "load acceleration")
    _assert_close(ours.wrenches, _robot_on_load_wrenches(solution), "grasp wrenches F_e")


@_PARAMS
def test_grasp_wrenches_balance_load_newton_euler_of_pinocchio_rnea(gravity_id, seed):
    """Sum of T_i F_e,i (our G F_e) equals the load's Newton-Euler wrench by Pinocchio's RNEA.

    The oracle here is a free-flyer model of the load alone, driven with our load
    acceleration, so the load's M xdd + N xdot + G_l of ``load.py`` is checked on its own.
    """
    plant, q0, load_pose, oracle = _case(gravity_id)
    state, tau = _random_state(plant, q0, load_pose, seed)
    q, v, rotation = _oracle_coordinates(plant, state)
    n = plant.system.nv
    ours = plant.accelerations(state, tau)
    terms = plant.terms(state)
    total = terms.grasp_matrix @ ours.wrenches  # [f; eta] about the load origin, world axes
    load = plant.load
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "load")
    model.appendBodyToJoint(
        joint, pin.Inertia(load.mass, load.com, load.inertia_com), pin.SE3.Identity()
    )
    model.gravity = pin.Motion(plant.system.gravity, np.zeros(3))
    body_twist = v[n:]
    world_acc = ours.load_acceleration
    body_acc = np.r_[
        rotation.T @ world_acc[:3] - np.cross(body_twist[3:], body_twist[:3]),
        rotation.T @ world_acc[3:],
    ]
    body_wrench = pin.rnea(model, model.createData(), q[n:], body_twist, body_acc)
    expected = np.r_[rotation @ body_wrench[:3], rotation @ body_wrench[3:]]
    _assert_close(total, expected, "load wrench balance")
