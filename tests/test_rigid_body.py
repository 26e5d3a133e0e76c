"""The plant's compiled recursions against Pinocchio's passes, and its compiled RK4 stages.

:func:`coopadapt.kernels.rigid_body.pass_terms` writes what ``pin.crba(..., WORLD)`` and
``pin.nonLinearEffects`` leave in ``data`` (D's upper triangle, C qdot + G, ``data.J``,
``data.oMi``, ``data.v``, ``data.a_gf``); here Pinocchio's passes (independent code) give
them, and every array agrees to round-off: the largest difference seen was 2.0e-15 of the
array's largest entry (the tree; 9.6e-16 on the three systems), against a tolerance of 1e-12
of it. A wrong sign, frame or sum in any term moves an array by a share of order one. The
plant's step with the inner stages compiled is then checked against the same plant stepping
through Pinocchio's passes. :func:`pass_kinematics` (the controller's kinematics) is checked
against ``computeJointJacobiansTimeVariation`` the same way (largest difference measured:
1.8e-15 of ``data.dJ``'s largest entry).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coopadapt.errors import DivergenceError
from coopadapt.kernels.rigid_body import pass_kinematics, pass_terms, terms_layout, terms_work
from coopadapt.model.placements import JointKinematics
from coopadapt.plant import Plant
from coopadapt.plant import kkt as kkt_module
from coopadapt.plant.faults import PlantFaults
from systems import SYSTEMS, box_load, branching_tree, two_pandas

RELATIVE = 1e-12  # of each array's largest entry; measured 2.0e-15 at most

#: a tree in depth-first order (Pinocchio's CRBA reads each subtree as a contiguous run of
#: velocities): 3 and 4 branch off 2, 5 off 1, 6 is a second root, 8 and 9 branch off 7
DEPTH_FIRST = (0, 1, 2, 2, 1, 0, 6, 7, 7)


def _recursion_terms(model, q, qdot):
    """The six arrays by :func:`pass_terms`, each filled with NaN first where it writes."""
    layout = terms_layout(model)
    assert layout is not None
    n, count = model.nv, model.njoints
    arrays = (np.zeros((n, n)), np.full(n, np.nan), np.full((6, n), np.nan),
              np.full((count, 12), np.nan), np.full((count, 6), np.nan),
              np.full((count, 6), np.nan))  # fmt: skip
    pass_terms(*layout, q, qdot, *arrays, terms_work(layout[0]))
    return arrays


def _pinocchio_terms(model, q, qdot):
    data = model.createData()
    pin.crba(model, data, q, pin.Convention.WORLD)
    pin.nonLinearEffects(model, data, q, qdot)
    joints = JointKinematics(model, data)
    joints.refresh()
    return (np.triu(data.M), data.nle.copy(), data.J.copy(), joints.placements.copy(),
            joints.velocities.copy(), joints.bias_accelerations.copy())  # fmt: skip


def _assert_terms_equal(got, want):
    names = ("D (upper triangle)", "C qdot + G", "data.J", "data.oMi", "data.v", "data.a_gf")
    np.testing.assert_array_equal(got[0], got[0].T, err_msg="D whole, as pin.crba returns it")
    got = (np.triu(got[0]), *got[1:])  # D: the upper triangle, as CRBA fills data.M
    for name, a, b in zip(names, got, want, strict=True):
        scale = np.abs(b).max()
        assert scale > 0.0, name
        np.testing.assert_allclose(a, b, rtol=0, atol=RELATIVE * scale, err_msg=name)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("make", SYSTEMS)
def test_recursions_leave_what_pinocchios_crba_and_nonlinear_effects_leave(make, seed):
    system, q, _ = make()
    model = system.stacked_model().model
    rng = np.random.default_rng(seed)
    q = q + 0.3 * rng.normal(size=q.size)
    qdot = rng.normal(size=q.size)
    _assert_terms_equal(_recursion_terms(model, q, qdot), _pinocchio_terms(model, q, qdot))


@pytest.mark.parametrize("seed", [3, 4])
def test_recursions_cover_every_joint_kind_on_a_tree_with_armature(seed):
    model = branching_tree(DEPTH_FIRST)
    rng = np.random.default_rng(seed)
    model.armature = rng.uniform(0.01, 0.1, model.nv)  # CRBA adds it to D's diagonal
    bound = np.ones(model.nq)
    q, qdot = pin.randomConfiguration(model, -bound, bound), rng.normal(size=model.nv)
    _assert_terms_equal(_recursion_terms(model, q, qdot), _pinocchio_terms(model, q, qdot))


def test_recursions_on_a_tree_out_of_depth_first_order_against_rnea_and_pinocchios_passes():
    """A tree whose subtrees are not contiguous runs of velocities.

    Pinocchio's CRBA assumes they are, so on this tree it is not D's reference (its D is
    entries up to 2.4 kg m^2 off); ``D e_i = rnea(q, 0, e_i) - rnea(q, 0, 0)`` is, column by
    column. The other five arrays do not depend on the joints' order, and Pinocchio's
    passes are their reference here too.
    """
    model = branching_tree()
    rng = np.random.default_rng(5)
    bound = np.ones(model.nq)
    q, qdot = pin.randomConfiguration(model, -bound, bound), rng.normal(size=model.nv)
    got = _recursion_terms(model, q, qdot)
    data, zero = model.createData(), np.zeros(model.nv)
    columns = [pin.rnea(model, data, q, zero, e) - pin.rnea(model, data, q, zero, zero)
               for e in np.eye(model.nv)]  # fmt: skip
    want = np.column_stack(columns)
    np.testing.assert_allclose(got[0], want, rtol=0, atol=RELATIVE * np.abs(want).max())
    names = ("C qdot + G", "data.J", "data.oMi", "data.v", "data.a_gf")
    for name, a, b in zip(names, got[1:], _pinocchio_terms(model, q, qdot)[1:], strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=RELATIVE * np.abs(b).max(), err_msg=name)


def _kinematics_against_pinocchio(model, q, qdot):
    """pass_kinematics' J, dJ and joint placements against Pinocchio's Jacobians' pass."""
    layout = terms_layout(model)
    assert layout is not None
    n, count = model.nv, model.njoints
    got = (np.full((6, n), np.nan), np.full((6, n), np.nan), np.full((count, 12), np.nan))
    pass_kinematics(layout[0], layout[1], q, qdot, *got, terms_work(layout[0]))
    data = model.createData()
    pin.computeJointJacobiansTimeVariation(model, data, q, qdot)
    joints = JointKinematics(model, data)
    joints.refresh()
    for name, a, b in zip(("data.J", "data.dJ", "data.oMi"), got,
                          (data.J, data.dJ, joints.placements), strict=True):  # fmt: skip
        scale = np.abs(b).max()
        if scale == 0.0:  # dJ of prismatic joints only: zero, exactly
            np.testing.assert_array_equal(a, b, err_msg=name)
        else:
            np.testing.assert_allclose(a, b, rtol=0, atol=RELATIVE * scale, err_msg=name)


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("make", SYSTEMS)
def test_kinematics_leave_what_pinocchios_jacobians_time_variation_leaves(make, seed):
    """J, dJ = V x S (WORLD) and oMi, as the controller reads them, on the three systems."""
    system, q, _ = make()
    model = system.stacked_model().model
    rng = np.random.default_rng(seed)
    _kinematics_against_pinocchio(model, q + 0.3 * rng.normal(size=q.size),
                                  rng.normal(size=q.size))  # fmt: skip


@pytest.mark.parametrize("order", [DEPTH_FIRST, None], ids=["depth-first", "out-of-order"])
def test_kinematics_on_trees_of_every_covered_joint_kind(order):
    """Revolute, prismatic and helical joints, aligned or not, bounded or not, on two trees."""
    model = branching_tree() if order is None else branching_tree(order)
    rng = np.random.default_rng(7)
    bound = np.ones(model.nq)
    q, qdot = pin.randomConfiguration(model, -bound, bound), rng.normal(size=model.nv)
    _kinematics_against_pinocchio(model, q, qdot)


def test_recursions_refuse_joints_they_do_not_cover():
    """A ball joint, a one-velocity composite, and axes of other than unit length.

    Pinocchio keeps an unaligned axis as given (``[2, 0, 0]`` stays so), where the
    recursions assume a unit one; such models keep Pinocchio's passes.
    """
    model = branching_tree(DEPTH_FIRST)
    assert terms_layout(model) is not None
    axis = np.array([2.0, 0.0, 0.0])
    others = (pin.JointModelSpherical(), pin.JointModelComposite(pin.JointModelRX()),
              pin.JointModelRevoluteUnaligned(axis), pin.JointModelPrismaticUnaligned(axis),
              pin.JointModelHelicalUnaligned(axis, 0.1))  # fmt: skip
    for other in others:
        extended = pin.Model(model)
        joint = extended.addJoint(0, other, pin.SE3.Identity(), "other")
        extended.appendBodyToJoint(joint, pin.Inertia.Random(), pin.SE3.Identity())
        assert terms_layout(extended) is None, other.shortname()


def _plant_pair(monkeypatch, system, faults=None):
    """The plant with the compiled stages, and one whose chain refuses the recursions."""
    compiled = Plant(system, box_load(), step=2e-3, faults=faults)
    assert compiled._chain.compiled_terms
    with monkeypatch.context() as patch:
        patch.setattr(kkt_module, "terms_layout", lambda model: None)
        through_pinocchio = Plant(system, box_load(), step=2e-3, faults=faults)
    assert not through_pinocchio._chain.compiled_terms
    return compiled, through_pinocchio


FAULTS = PlantFaults(external_wrench=np.array([1.0, -2.0, 0.5, 0.1, 0.2, -0.1]))  # N, N m


@pytest.mark.parametrize("faults", [None, FAULTS], ids=["no-faults", "external-wrench"])
@pytest.mark.parametrize("make", SYSTEMS)
def test_plant_steps_with_compiled_stages_equal_those_through_pinocchios_passes(
    monkeypatch, make, faults
):
    """Fifty plant steps under changing torques, compiled stages against Pinocchio's passes.

    The second plant's chain is built with the recursions refused, so it takes Pinocchio's
    CRBA and nonlinear effects at every stage and RK4 stage by stage in Python. The two
    runs agree to 1e-12 rad and rad/s (m and m/s for the PPP robots; measured over the six
    cases at most 4.4e-16 and 4.8e-15); a second-order update in place of RK4's moves q by
    4e-10 rad and qdot by 5e-7 rad/s in one step (two Pandas).
    """
    system, q, load_pose = make()
    if faults is not None and not system.task.is_full:
        faults = PlantFaults(external_wrench=np.array([1.0, -2.0, 0.0, 0.0, 0.0, 0.1]))
    compiled, through_pinocchio = _plant_pair(monkeypatch, system, faults)
    state = compiled.initial_state(load_pose, q)
    other = state
    rng = np.random.default_rng(6)
    hold = compiled.holding_torques(state, np.zeros(system.task.dim * system.n_robots))
    for _ in range(50):
        tau = hold + rng.normal(scale=2.0, size=hold.size)  # N m (N for the PPP robots)
        state, other = compiled.step(state, tau, 2e-3), through_pinocchio.step(other, tau, 2e-3)
    assert np.abs(state.q - q).max() > 1e-4  # it moved (rad, or m for the PPP robots)
    np.testing.assert_allclose(state.q, other.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(state.qdot, other.qdot, rtol=0, atol=1e-12)


def test_a_stage_failing_inside_the_compiled_call_raises_what_the_stage_by_stage_path_raises(
    monkeypatch,
):
    """A torque of 1e300 N m: the first stage solves, an inner one meets non-finite numbers.

    The compiled call returns None, the plant then runs the stages one by one, and the
    error is the one the plant through Pinocchio's passes raises, word for word.
    """
    system, q, load_pose = two_pandas()
    compiled, through_pinocchio = _plant_pair(monkeypatch, system)
    state = compiled.initial_state(load_pose, q)
    tau = np.full(system.nv, 1e300)
    assert compiled._chain.rk4_step(state.q, state.qdot, tau, None, 2e-3, compiled._rk4) is None
    with pytest.raises(DivergenceError) as got:
        compiled.step(state, tau, 2e-3)
    with pytest.raises(DivergenceError) as want:
        through_pinocchio.step(state, tau, 2e-3)
    assert str(got.value) == str(want.value)


def test_the_compiled_steps_grasp_check_is_the_check_a_fresh_pass_gives():
    """The step's end-state pass and grasp check, inside its compiled call, bit for bit.

    After a plant step the chain holds the end state's terms and their grasp check; the
    same check after a fresh pass at that state (the key cleared) gives the same numbers,
    and so does the next solve there (its factors made from those terms).
    """
    system, q, load_pose = two_pandas()
    plant = Plant(system, box_load(), step=2e-3)
    chain = plant._chain
    state = plant.initial_state(load_pose, q)
    hold = plant.holding_torques(state, np.zeros(system.task.dim * system.n_robots))
    rng = np.random.default_rng(2)
    for _ in range(5):
        state = plant.step(state, hold + rng.normal(scale=2.0, size=hold.size), 2e-3)
    tau = hold + 1.0
    end = chain.rk4_step(state.q, state.qdot, tau, None, 2e-3, plant._rk4)
    q_end, qdot_end = end
    check = chain.closure(q_end, qdot_end)
    assert chain._checked is not None and check[0] > 0.0
    shared = np.empty(chain.out_size)
    chain.solve_into(q_end, qdot_end, tau, None, shared)
    chain._key = b""  # a fresh pass at the same state
    assert chain.closure(q_end, qdot_end) == check
    fresh = np.empty(chain.out_size)
    chain.solve_into(q_end, qdot_end, tau, None, fresh)
    np.testing.assert_array_equal(shared, fresh)
