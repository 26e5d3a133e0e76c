"""The compiled kernels against Pinocchio and against the plain formulas they replace."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coopadapt.control import AdaptiveController, ControllerState, QuadraticCost
from coopadapt.errors import SingularJacobianError
from coopadapt.kernels.geometry import (
    frame_bias_acceleration,
    frame_jacobian_rates,
    frame_jacobians,
    frame_placement,
)
from coopadapt.kernels.linalg import (
    cholesky_solve,
    cholesky_solve_into,
    gram_into,
    matmul_into,
    matmul_tn_into,
    quadratic_form_upper,
)
from coopadapt.kernels.so3 import exp3, jlog3, log3, pose_xyzquat
from coopadapt.model.placements import FramePlacements, JointKinematics
from coopadapt.model.robot import polarised_regressor_terms
from coopadapt.plant import Plant, Sensors
from coopadapt.trajectory import Hold
from systems import SYSTEMS, box_load, two_pandas, two_planar_arms, two_ppp_robots

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _rotation_vectors():
    rng = np.random.default_rng(3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angles = [0.0, 1e-12, 1e-8, 1e-5, 1e-3, 0.3, 1.0, 2.0, 3.0, np.pi - 1e-6, np.pi - 1e-9, np.pi]
    vectors = [axis * a for a in angles]
    vectors += [np.eye(3)[i] * np.pi for i in range(3)]
    return vectors


@pytest.mark.parametrize("vector", _rotation_vectors(), ids=lambda v: f"{np.linalg.norm(v):.3g}")
def test_so3_kernels_match_pinocchio_including_near_pi(vector):
    rotation = pin.exp3(vector)
    np.testing.assert_allclose(exp3(vector), rotation, atol=1e-15)
    log, theta = log3(rotation)
    np.testing.assert_allclose(log, pin.log3(rotation), atol=1e-12)
    np.testing.assert_allclose(jlog3(log, theta), pin.Jlog3(rotation), atol=1e-10)


@pytest.mark.parametrize("make", SYSTEMS)
def test_stacked_frame_jacobians_and_rates_match_pinocchio_per_robot(make):
    system, q, _ = make()
    rng = np.random.default_rng(0)
    q = q + 0.1 * rng.normal(size=q.size)
    qdot = rng.normal(size=q.size)
    stacked = system.stacked_model()
    data = stacked.model.createData()
    pin.computeJointJacobiansTimeVariation(stacked.model, data, q, qdot)
    grasps = np.array(
        [
            pin.updateFramePlacement(stacked.model, data, f).homogeneous
            for f in stacked.grasp_frame_ids
        ]
    )
    starts = np.array([0] + [s.stop for s in system.slices], dtype=np.int64)
    jac, rate = np.empty((6, q.size)), np.empty((6, q.size))
    frame_jacobian_rates(data.J, data.dJ, stacked.supports, starts, grasps, qdot, jac, rate)
    jac_only = np.empty((6, q.size))
    frame_jacobians(data.J, stacked.supports, starts, grasps, jac_only)
    np.testing.assert_array_equal(jac_only, jac)
    for robot, s in zip(system.robots, system.slices, strict=True):  # each robot on its own
        own = robot.create_data()
        pin.computeJointJacobiansTimeVariation(robot.model, own, q[s], qdot[s])
        pin.updateFramePlacement(robot.model, own, robot.grasp_frame_id)
        expected = pin.getFrameJacobian(robot.model, own, robot.grasp_frame_id, LWA)
        expected_rate = pin.getFrameJacobianTimeVariation(
            robot.model, own, robot.grasp_frame_id, LWA
        )
        np.testing.assert_allclose(jac[:, s], expected, atol=1e-13)
        np.testing.assert_allclose(rate[:, s], expected_rate, atol=1e-12)


@pytest.mark.parametrize("make", SYSTEMS)
def test_stacked_regressor_is_the_block_diagonal_of_each_robots_regressor(make):
    system, q, _ = make()
    rng = np.random.default_rng(1)
    v, v_ref, a_ref = rng.normal(size=(3, q.size))
    stacked = system.stacked_model()
    plus, minus = polarised_regressor_terms(
        stacked.model,
        stacked.weightless,
        stacked.model.createData(),
        q,
        0.5 * (v + v_ref),
        0.5 * (v - v_ref),
        a_ref,
    )
    y = plus - minus
    expected = np.zeros_like(y)
    col = 0
    for robot, s in zip(system.robots, system.slices, strict=True):
        block = robot.regressor(robot.create_data(), q[s], v[s], v_ref[s], a_ref[s])
        expected[s, col : col + robot.n_parameters] = block
        col += robot.n_parameters
    np.testing.assert_allclose(y, expected, atol=1e-12 * np.abs(expected).max())


def test_cholesky_solve_solves_and_reports_a_singular_matrix():
    rng = np.random.default_rng(2)
    a = rng.normal(size=(6, 8))
    spd = a @ a.T
    b = rng.normal(size=(6, 3))
    x, ok = cholesky_solve(spd, b)
    assert ok
    np.testing.assert_allclose(spd @ x, b, atol=1e-10)
    rank_deficient = a[:, :4] @ a[:, :4].T  # rank 4 of 6
    assert not cholesky_solve(rank_deficient, b)[1]
    assert not cholesky_solve(np.full((6, 6), np.nan), b)[1]
    assert not cholesky_solve(-spd, b)[1]


@pytest.mark.parametrize("rows, columns", [(6, 7), (3, 4), (6, 6)], ids=["6x7", "3x4", "6x6"])
def test_in_place_products_equal_numpys_in_views_of_a_stale_scratch_array(rows, columns):
    # the kernels carve their matrices out of one uninitialised array: NaN there catches an
    # entry a product accumulates onto without zeroing it first, or leaves unwritten
    rng = np.random.default_rng(rows * columns)
    a = rng.normal(size=(rows, columns))
    b = rng.normal(size=(columns, 4))
    c = rng.normal(size=(rows, 4))
    scratch = np.full(3 * rows * 4 + 3 * rows * rows + columns * 4, np.nan)
    views, at = [], 0
    for shape in ((rows, 4), (columns, 4), (rows, rows), (rows, rows), (rows, 4), (rows, 4)):
        size = shape[0] * shape[1]
        views.append(scratch[at : at + size].reshape(shape))
        at += size
    product, product_tn, gram, low, solved, in_place = views
    matmul_into(a, b, product)
    matmul_tn_into(a, c, product_tn)
    gram_into(a, gram)
    tolerance = 1e-14 * columns * np.abs(a).max() * max(np.abs(b).max(), np.abs(c).max())
    np.testing.assert_allclose(product, a @ b, rtol=0, atol=tolerance)
    np.testing.assert_allclose(product_tn, a.T @ c, rtol=0, atol=tolerance)
    np.testing.assert_allclose(gram, a @ a.T, rtol=0, atol=tolerance * np.abs(a).max())
    spd = a @ a.T + np.eye(rows)  # positive definite however many columns
    assert cholesky_solve_into(spd, c, low, solved)
    np.testing.assert_allclose(spd @ solved, c, rtol=0, atol=1e-12)
    in_place[:] = c
    assert cholesky_solve_into(spd, in_place, low, in_place)  # B and X one array
    np.testing.assert_array_equal(in_place, solved)
    assert not cholesky_solve_into(-spd, c, low, solved)


def test_quadratic_form_upper_reads_only_the_upper_triangle():
    rng = np.random.default_rng(4)
    a = rng.normal(size=(7, 7))
    sym = a + a.T
    x = rng.normal(size=7)
    garbage = np.triu(sym) + np.tril(rng.normal(size=(7, 7)), -1)
    assert quadratic_form_upper(garbage, x) == pytest.approx(x @ sym @ x, rel=1e-13)


def test_quadratic_cost_in_one_call_matches_value_gradient_and_hessian():
    rng = np.random.default_rng(5)
    a = rng.normal(size=(7, 7))
    cost = QuadraticCost(rng.normal(size=7), a @ a.T + np.eye(7), weight=2.0)
    q, v = rng.normal(size=(2, 7))
    grad, hess_v = np.empty(7), np.empty(7)
    value = cost.evaluate_into(q, v, grad, hess_v)
    assert value == pytest.approx(cost.value(q), rel=1e-14)
    np.testing.assert_allclose(grad, cost.gradient(q), rtol=1e-14)
    np.testing.assert_allclose(hess_v, cost.hessian_times(q, v), rtol=1e-14)
    cost.evaluate_into(q, None, grad, hess_v)
    assert not hess_v.any()


@pytest.mark.parametrize("make", SYSTEMS)
def test_projector_residual_matches_the_independent_closure_residual(make):
    system, q, load_pose = make()
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    rng = np.random.default_rng(6)
    for _ in range(3):
        moved = state.q + 1e-3 * rng.normal(size=q.size)  # grasps opened a little
        expected = system.closure_residual(system.create_data(), moved)
        assert plant._projector.residual(moved) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("make", SYSTEMS)
def test_skipping_the_projection_within_tolerance_changes_no_state(make):
    """The KKT plant checks the grasps and projects only above the tolerance; a plant that
    projects every step (the projector leaves states within tolerance alone) agrees bit
    for bit."""
    system, q, load_pose = make()
    checked = Plant(system, box_load(), step=2e-3)
    always = Plant(system, box_load(), step=2e-3)
    always._project = always._projector.project  # project unconditionally
    state_a = checked.initial_state(load_pose, q)
    state_b = always.initial_state(load_pose, q)
    rng = np.random.default_rng(7)
    for _ in range(40):
        tau = checked.holding_torques(state_a, np.zeros(system.task.dim * 2))
        tau = tau + rng.normal(size=tau.size)
        state_a = checked.step(state_a, tau, 2e-3)
        state_b = always.step(state_b, tau, 2e-3)
        np.testing.assert_array_equal(state_a.q, state_b.q)
        np.testing.assert_array_equal(state_a.qdot, state_b.qdot)
    assert checked.grasp_residual(state_a) < 1e-12


def test_controller_names_the_robot_whose_jacobian_lost_rank():
    system, q, load_pose = two_planar_arms()
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    meas = Sensors(plant).measure(state, np.zeros(system.nv))
    stretched = meas.q.copy()
    stretched[system.slices[1]] = 0.0  # all links along x: the task row vx is lost
    controller = AdaptiveController(system, Hold(load_pose), costs=None)
    estimates = ControllerState(
        np.concatenate([r.parameters for r in system.robots]), box_load().parameters
    )
    bad = type(meas)(
        meas.t,
        stretched,
        meas.qdot,
        meas.load_position,
        meas.load_rotation,
        meas.load_twist,
        meas.wrenches,
    )
    with pytest.raises(SingularJacobianError, match="right"):
        controller.compute(bad, estimates)
    assert np.isfinite(controller.compute(meas, estimates).tau).all()


def test_cost_with_hessian_off_when_null_space_gain_is_zero():
    system, q, load_pose = two_pandas()
    costs = [QuadraticCost(q[s]) for s in system.slices]
    controller = AdaptiveController(system, Hold(load_pose), costs=costs, variant="no_null_space")
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    meas = Sensors(plant).measure(state, np.zeros(system.nv))
    estimates = ControllerState(
        np.concatenate([r.parameters for r in system.robots]), box_load().parameters
    )
    out = controller.compute(meas, estimates)
    # without null-space motion v_r is the minimum-norm solution: it lies in the row space
    for robot, s in zip(system.robots, system.slices, strict=True):
        jac = robot.grasp_jacobian(robot.create_data(), meas.q[s])
        residual = out.reference_velocity[s] - np.linalg.pinv(jac) @ (
            jac @ out.reference_velocity[s]
        )
        assert np.abs(residual).max() < 1e-12


@pytest.mark.parametrize("vector", _rotation_vectors(), ids=lambda v: f"{np.linalg.norm(v):.3g}")
def test_pose_quaternion_matches_pinocchio_with_w_non_negative(vector):
    rotation = pin.exp3(vector)
    quat = pin.Quaternion(rotation).coeffs().copy()
    quat = -quat if quat[3] < 0.0 else quat
    pose = pose_xyzquat(np.array([1.0, 2.0, 3.0]), rotation)
    np.testing.assert_array_equal(pose[:3], [1.0, 2.0, 3.0])
    if abs(quat[3]) < 1e-9:  # a half turn: q and -q are the same rotation
        assert min(np.abs(pose[3:] - quat).max(), np.abs(pose[3:] + quat).max()) < 1e-12
    else:
        np.testing.assert_allclose(pose[3:], quat, atol=1e-12)


@pytest.mark.parametrize("vector", _rotation_vectors(), ids=lambda v: f"{np.linalg.norm(v):.3g}")
def test_two_poses_in_one_call_are_the_two_poses_bit_for_bit(vector):
    """The loop converts the load's pose and the desired one in one call: the same numbers."""
    from coopadapt.kernels.so3 import poses_xyzquat

    rotation, other = pin.exp3(vector), pin.exp3(np.array([0.3, -1.2, 0.7]))
    position, other_position = np.array([1.0, 2.0, 3.0]), np.array([-0.5, 0.25, 4.0])
    both = poses_xyzquat(position, rotation, other_position, other)
    assert both.shape == (2, 7)
    np.testing.assert_array_equal(both[0], pose_xyzquat(position, rotation))
    np.testing.assert_array_equal(both[1], pose_xyzquat(other_position, other))


def test_compiled_cache_is_found_once_a_kernel_has_run():
    from coopadapt.kernels import compiled_cache_present

    system, q, load_pose = two_planar_arms()
    plant = Plant(system, box_load(), step=2e-3)
    plant.step(plant.initial_state(load_pose, q), np.zeros(system.nv), 2e-3)
    assert compiled_cache_present() is True


def test_wrongly_sized_inputs_are_refused_before_the_kernels_see_them():
    from coopadapt.control import Weighting
    from coopadapt.errors import ShapeError

    system, q, load_pose = two_pandas()
    plant = Plant(system, box_load(), step=2e-3)
    state = plant.initial_state(load_pose, q)
    meas = Sensors(plant).measure(state, np.zeros(system.nv))
    controller = AdaptiveController(system, Hold(load_pose))
    robots = np.concatenate([r.parameters for r in system.robots])
    with pytest.raises(ShapeError, match="load parameter estimates"):
        controller.compute(meas, ControllerState(robots, np.ones(9)))
    with pytest.raises(ShapeError, match="robot parameter estimates"):
        controller.compute(meas, ControllerState(robots[:-10], box_load().parameters))
    with pytest.raises(ShapeError, match="q_c of robot"):
        AdaptiveController(system, Hold(load_pose), costs=[QuadraticCost(np.zeros(5)), None])
    with pytest.raises(ShapeError, match="joint torques"):
        plant.step(state, np.zeros(system.nv - 1), 2e-3)
    assert Weighting("exponential", 1.0)(800.0)[0] == np.inf  # no OverflowError


@pytest.mark.parametrize("make", [two_pandas, two_planar_arms], ids=["pandas", "planar"])
def test_frame_placements_read_in_place_equal_pinocchios_own(make):
    """Every frame's placement through the view of data.oMf equals ``homogeneous``, exactly.

    The view is made once; two passes at different configurations check that it follows
    Pinocchio's memory (a transposed rotation or a stale copy would differ).
    """
    system, q0, _ = make()
    stacked = system.stacked_model()
    model, data = stacked.model, stacked.model.createData()
    frames = list(range(model.nframes))
    placements = FramePlacements(model, data, frames)
    assert placements.in_place  # the layout this Pinocchio build has
    out = np.empty((len(frames), 4, 4))
    rng = np.random.default_rng(0)
    for q in (q0, q0 + 0.3 * rng.standard_normal(q0.size)):
        pin.forwardKinematics(model, data, q)
        placements.update(out)
        for i, frame in enumerate(frames):
            np.testing.assert_array_equal(out[i], data.oMf[frame].homogeneous)


def test_a_copy_of_frame_placements_reads_the_copys_own_data():
    """A deep copy (a pickle, a sweep's copy) rebuilds the view over the copied data."""
    import copy

    system, q0, _ = two_pandas()
    stacked = system.stacked_model()
    data = stacked.model.createData()
    placements = FramePlacements(stacked.model, data, stacked.grasp_frame_ids)
    data_copy, copied = copy.deepcopy((data, placements))
    pin.forwardKinematics(stacked.model, data, q0)  # moves the original only
    pin.forwardKinematics(stacked.model, data_copy, q0 + 0.2)
    out = np.empty((2, 4, 4))
    copied.update(out)
    for i, frame in enumerate(stacked.grasp_frame_ids):
        np.testing.assert_array_equal(out[i], data_copy.oMf[frame].homogeneous)


@pytest.mark.parametrize("make", [two_pandas, two_planar_arms, two_ppp_robots],
                         ids=["pandas", "planar", "ppp"])  # fmt: skip
def test_frames_from_their_joints_equal_pinocchios_placements_and_jacobian_rates(make):
    """Every frame's placement and ``Jdot qdot`` from its joint's terms equal Pinocchio's own.

    The references: ``updateFramePlacement`` and ``getFrameJacobianTimeVariation(...,
    LOCAL_WORLD_ALIGNED) @ qdot`` after ``computeJointJacobiansTimeVariation`` (the
    Jacobians' rates, no RNEA); the kernels read what CRBA (WORLD) and ``nonLinearEffects``
    leave in ``data.oMi``, ``data.v`` and ``data.a_gf`` (gravity included there, removed by
    the kernel). Measured over 20 states: at most 3.8e-15 of the largest entry of ``Jdot
    qdot`` (1e-13 allowed), and the placements equal to the bit (1e-14 m allowed); a dropped
    gravity term moves the rate by 9.81 m/s^2, a dropped ``w x v`` term by O(|qdot|^2), a
    transposed rotation the placements by O(1).
    """
    system, q0, _ = make()
    model = system.stacked_model().model
    rates, data = model.createData(), model.createData()
    joints = JointKinematics(model, data)
    assert joints.in_place  # the layout this Pinocchio build has
    gravity = model.gravity.linear
    rng = np.random.default_rng(7)
    rate, placement = np.empty(6), np.empty((4, 4))
    for _ in range(3):
        q = q0 + 0.3 * rng.standard_normal(q0.size)
        qdot = 1.5 * rng.standard_normal(q0.size)
        pin.computeJointJacobiansTimeVariation(model, rates, q, qdot)
        pin.crba(model, data, q, pin.Convention.WORLD)
        pin.nonLinearEffects(model, data, q, qdot)
        joints.refresh()
        for frame_id in range(1, model.nframes):
            frame = model.frames[frame_id]
            expected = pin.updateFramePlacement(model, rates, frame_id).homogeneous
            in_joint = np.concatenate([frame.placement.rotation.ravel(),
                                       frame.placement.translation])  # fmt: skip
            joint = frame.parentJoint
            frame_placement(joints.placements[joint], in_joint, placement)
            np.testing.assert_allclose(placement, expected, rtol=0, atol=1e-14)
            frame_bias_acceleration(
                joints.velocities[joint],
                joints.bias_accelerations[joint],
                joints.placements[joint],
                frame.placement.translation,
                gravity,
                rate,
            )
            jdot = pin.getFrameJacobianTimeVariation(
                model, rates, frame_id, pin.LOCAL_WORLD_ALIGNED
            )
            expected_rate = jdot @ qdot
            scale = max(1.0, np.abs(expected_rate).max())
            np.testing.assert_allclose(rate, expected_rate, rtol=0, atol=1e-13 * scale)


def test_joint_kinematics_read_in_place_equal_pinocchios_own_and_follow_copies():
    """The views of data.oMi, data.v and data.a_gf hold every joint's terms, exactly, at two
    states; a deep copy reads the copy's own data."""
    import copy

    system, q0, _ = two_pandas()
    model = system.stacked_model().model
    data = model.createData()
    joints = JointKinematics(model, data)
    data_copy, copied = copy.deepcopy((data, joints))
    rng = np.random.default_rng(1)
    for _ in range(2):
        q, qdot = q0 + 0.2 * rng.standard_normal(q0.size), rng.standard_normal(q0.size)
        pin.crba(model, data, q, pin.Convention.WORLD)
        pin.nonLinearEffects(model, data, q, qdot)
        joints.refresh()
        for j in range(model.njoints):
            placement = data.oMi[j]
            np.testing.assert_array_equal(joints.placements[j, :9],
                                          placement.rotation.ravel(order="F"))  # fmt: skip
            np.testing.assert_array_equal(joints.placements[j, 9:], placement.translation)
            np.testing.assert_array_equal(joints.velocities[j], data.v[j].vector)
            np.testing.assert_array_equal(joints.bias_accelerations[j], data.a_gf[j].vector)
    pin.nonLinearEffects(model, data_copy, q0, np.ones(q0.size))
    copied.refresh()
    assert copied.in_place
    for j in range(model.njoints):
        np.testing.assert_array_equal(copied.velocities[j], data_copy.v[j].vector)
