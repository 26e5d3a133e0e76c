"""An independent oracle of the composite law's extra terms at one general sample.

Plain NumPy from Pinocchio's dynamics, never the kernels of ``coopadapt.kernels.composite``:

* the load's momentum ``M(R) xdot`` from a Pinocchio free-flyer (``crba`` in body axes,
  mapped to world axes), and its rest ``N xdot + G_l - Mdot xdot`` with ``Mdot`` from
  Richardson differences of M along the load's rotation;
* each robot's momentum ``D qdot`` (``crba``) and rest ``g - C^T qdot``
  (``computeCoriolisMatrix``, ``computeGeneralizedGravity``);
* both regressors column by column as exact differences (they are linear in P);
* the grasp matrix from its blocks, the grasp Jacobians from ``getFrameJacobian``;
* the least-squares step with ``numpy.linalg.solve`` and ``numpy.linalg.inv``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from oracle import _free_body, _load_wrench, _with_inertias, frame_jacobian, richardson, skew


def _load_mass(parameters, gravity, rotation) -> np.ndarray:
    """M(R) (6, 6), world axes about the load frame origin, from the free-flyer's crba."""
    model = _free_body(parameters, gravity)
    config = np.r_[np.zeros(3), Rotation.from_matrix(rotation).as_quat()]
    mass_b = pin.crba(model, model.createData(), config).copy()
    mass_b = np.triu(mass_b) + np.triu(mass_b, 1).T
    xm = np.kron(np.eye(2), rotation)
    return xm @ mass_b @ xm.T


def _load_momentum_and_rest(parameters, gravity, rotation, twist6):
    momentum = _load_mass(parameters, gravity, rotation) @ twist6
    mass_rate = richardson(
        lambda h: _load_mass(
            parameters, gravity, Rotation.from_rotvec(h * twist6[3:]).as_matrix() @ rotation
        ),
        1e-3,
    )
    wrench = _load_wrench(parameters, gravity, rotation, twist6, twist6, np.zeros(6))
    return momentum, wrench - mass_rate @ twist6


def load_terms(gravity, rotation, twist6):
    """``(Y_p, Y_q)`` (6, 10) of the load: ``G F_e = d/dt(Y_p P) + Y_q P``."""
    base = pin.Inertia.FromBox(1.0, 0.3, 0.2, 0.1).toDynamicParameters()
    p0, r0 = _load_momentum_and_rest(base, gravity, rotation, twist6)
    cols_p, cols_q = [], []
    for j in range(10):
        p = base.copy()
        p[j] += 1.0
        pj, rj = _load_momentum_and_rest(p, gravity, rotation, twist6)
        cols_p.append(pj - p0)
        cols_q.append(rj - r0)
    return np.array(cols_p).T, np.array(cols_q).T


def _robot_momentum_and_rest(model, q, qdot):
    data = model.createData()
    mass = pin.crba(model, data, q).copy()
    mass = np.triu(mass) + np.triu(mass, 1).T
    coriolis = pin.computeCoriolisMatrix(model, data, q, qdot).copy()
    gravity = pin.computeGeneralizedGravity(model, data, q).copy()
    return mass @ qdot, gravity - coriolis.T @ qdot


def robot_terms(robot, q, qdot):
    """``(Y_p, Y_q)`` (n, 10 n_b): ``tau - J_e^T F_e = d/dt(Y_p P) + Y_q P``."""
    base = robot.parameters
    p0, r0 = _robot_momentum_and_rest(robot.model, q, qdot)
    cols_p, cols_q = [], []
    for j in range(base.size):
        step = max(abs(base[j]), 1e-2)
        p = base.copy()
        p[j] += step
        pj, rj = _robot_momentum_and_rest(_with_inertias(robot.model, p), q, qdot)
        cols_p.append((pj - p0) / step)
        cols_q.append((rj - r0) / step)
    return np.array(cols_p).T, np.array(cols_q).T


def grasp_matrix(system, rotation, rows):
    blocks = []
    for i in range(system.n_robots):
        t6 = np.eye(6)
        t6[3:, :3] = skew(rotation @ system.grasp_points[:, i])
        blocks.append(t6[np.ix_(rows, rows)])
    return np.hstack(blocks)


def least_squares_step(filtered, z, y_p, bandwidth, period, information, weights, tracking, p_hat):
    """One filter and least-squares step (see ``control/composite.py``), plain NumPy."""
    decay = np.exp(-bandwidth * period)
    new = decay * filtered + (1.0 - decay) * z
    size = y_p.shape[1]
    w = bandwidth * y_p + new[:, :size]
    eps = w @ p_hat - new[:, size]
    gain = information + period * w.T @ np.diag(weights) @ w
    rate = -np.linalg.solve(gain, tracking + w.T @ (weights * eps))
    return {
        "filter": new,
        "information": gain,
        "covariance": np.linalg.inv(gain),
        "eps": eps,
        "rate": rate,
    }


def composite_terms(controller, meas, state, paper):
    """The composite law's rates, prediction errors and next states at ``meas``.

    ``state`` carries a started prediction state (filters, information, the held torque);
    ``paper`` the independent oracle's output for the paper's law (its tracking rates).
    """
    system = controller.system
    rows = list(system.task.rows)
    settings, period = controller.composite, controller.control_period
    pred = state.internal.prediction
    rate_r, rate_o = controller.adaptation_gains
    m = len(rows)
    twist6 = np.zeros(6)
    twist6[rows] = meas.load_twist
    y_p, y_q = load_terms(system.gravity, meas.load_rotation, twist6)
    u = grasp_matrix(system, meas.load_rotation, rows) @ meas.wrenches
    z = np.c_[y_q[rows] - settings.bandwidth * y_p[rows], u]
    weights_o = np.where(np.array(rows) < 3, settings.load_force_gain, settings.load_moment_gain)
    load = least_squares_step(
        pred.load_filter,
        z,
        y_p[rows],
        settings.bandwidth,
        period,
        pred.load_information,
        weights_o,
        -paper["load_parameter_rate"] / rate_o,
        state.load_parameters,
    )
    robots, start = [], 0
    for i, (robot, s) in enumerate(zip(system.robots, system.slices, strict=True)):
        q, qdot = meas.q[s], meas.qdot[s]
        y_p, y_q = robot_terms(robot, q, qdot)
        jac = frame_jacobian(robot, q)[rows]
        net = pred.torque[s] - jac.T @ meas.wrenches[i * m : (i + 1) * m]
        z = np.c_[y_q - settings.bandwidth * y_p, net]
        ps = slice(start, start + robot.n_parameters)
        robots.append(
            least_squares_step(
                pred.robot_filters[i],
                z,
                y_p,
                settings.bandwidth,
                period,
                pred.robot_information[i],
                np.full(robot.nv, settings.robot_gain),
                -paper["robot_parameter_rate"][ps] / rate_r[ps],
                state.robot_parameters[ps],
            )
        )
        start += robot.n_parameters
    return {
        "load": load,
        "robots": robots,
        "load_parameter_rate": load["rate"],
        "robot_parameter_rate": np.concatenate([r["rate"] for r in robots]),
        "prediction_error": np.concatenate([load["eps"], *[r["eps"] for r in robots]]),
    }
