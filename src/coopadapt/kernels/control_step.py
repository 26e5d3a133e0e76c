"""The adaptive controller's sample as one compiled call, no Pinocchio or Python between parts.

:meth:`coopadapt.control.adaptive.AdaptiveController.compute` needs, at the measured
(q, qdot), what ``computeJointJacobiansTimeVariation`` leaves (the joints' Jacobian columns,
their rates and placements) and the grasp frames' placements; then
:func:`coopadapt.kernels.control.control_signals` (Eqs. (29)-(44), (46)) and the torque and
robot rates from the regressor's products by recursion
(:func:`coopadapt.kernels.regressor_products.recursive_torques_and_rates`, Eqs. (43), (45)).
:func:`control_step` runs the four in turn: the kinematics by
:func:`coopadapt.kernels.rigid_body.pass_kinematics`, the grasp placements by
:func:`coopadapt.kernels.geometry.frame_placement`, then the two kernels unchanged, each
reading what the one before wrote.
"""

from __future__ import annotations

from numba import njit

from coopadapt.kernels.control import control_signals
from coopadapt.kernels.control_layout import control_offsets, unpack_torque_constants
from coopadapt.kernels.geometry import frame_placement
from coopadapt.kernels.regressor_products import recursive_torques_and_rates
from coopadapt.kernels.rigid_body import pass_kinematics

__all__ = ["control_step"]


@njit(cache=True)
def control_step(
    kinematics_index,
    kinematics_constants,
    grasp_joints,
    grasps_in_joints,
    kinematics_work,
    control_index,
    control_values,
    weight,
    weight_rate,
    position,
    rotation,
    load_twist,
    t,
    path,
    q,
    qdot,
    joint_jacobians,
    joint_jacobian_rates,
    joint_placements,
    work,
    load_parameters,
    wrenches,
    force_integral,
    recursion,
    gravity6,
    recursion_work,
    robot_parameters,
    torque_index,
    torque_values,
):
    """One sample's signals with the torque and rate_r written: ``(signals, largest)``.

    ``kinematics_index``, ``kinematics_constants`` and ``kinematics_work``: of
    :func:`~coopadapt.kernels.rigid_body.terms_layout` and
    :func:`~coopadapt.kernels.rigid_body.terms_work`, for the pass into
    ``joint_jacobians``, ``joint_jacobian_rates`` (6, n) and ``joint_placements``
    (njoints, 12); ``grasp_joints`` (k,) and ``grasps_in_joints`` (k, 12, rotation row-major
    then translation): each grasp frame's parent joint and placement in it, for the grasp
    placements written into ``work[2 n:]`` (k, 4, 4). The arguments from ``control_index``
    to ``force_integral`` are :func:`~coopadapt.kernels.control.control_signals`' (its
    constants first), and ``recursion``, ``gravity6``, ``recursion_work``,
    ``robot_parameters``, ``torque_index`` and ``torque_values``
    :func:`~coopadapt.kernels.regressor_products.recursive_torques_and_rates`' with the
    pass's Jacobians and placements. ``largest``: max |[tau, rate_r]| (inf if not finite);
    NaN, with the torque and rate_r unwritten, where the signals' status is a singular robot
    (>= 0), which the caller raises.
    """
    pass_kinematics(kinematics_index, kinematics_constants, q, qdot, joint_jacobians,
                    joint_jacobian_rates, joint_placements, kinematics_work)  # fmt: skip
    n = q.size
    k = grasp_joints.size
    grasps = work[2 * n : 2 * n + 16 * k].reshape((k, 4, 4))
    for i in range(k):
        frame_placement(joint_placements[grasp_joints[i]], grasps_in_joints[i], grasps[i])
    signals = control_signals(
        control_index, control_values, weight, weight_rate, position, rotation, load_twist,
        t, path, q, qdot, joint_jacobians, joint_jacobian_rates, work, load_parameters,
        wrenches, force_integral,
    )  # fmt: skip
    m, _, _, p = unpack_torque_constants(torque_index, torque_values)[:4]
    status = signals[control_offsets(m, n, k, p)[-2]]
    if status >= 0:
        return signals, float("nan")
    largest = recursive_torques_and_rates(
        recursion, gravity6, joint_jacobians, joint_placements, recursion_work,
        robot_parameters, weight, signals, torque_index, torque_values,
    )  # fmt: skip
    return signals, largest
