"""An independent oracle of the adaptive controller's output at one general sample.

Rebuilt from the paper's formulas (Eqs. 29-46) with plain NumPy and Pinocchio's dynamics
(``crba``, ``computeCoriolisMatrix``, ``computeGeneralizedGravity``, ``getFrameJacobian``,
``getFrameJacobianTimeVariation``), never the kernels nor the polarised regressor:

* ``Y_r`` column j is the exact difference ``tau(P + s e_j) - tau(P)`` of ``D a_r + C(q,
  qdot) v_r + g`` on robot models whose inertias are modified (it is linear in P);
* ``Y_o`` column j likewise from the load's free-flyer model in Pinocchio, mapped to world
  axes (``M = X M_b X^T``, ``N = X C_b X^T - M S6(w)``);
* the rates ``vdot_o`` and ``vdot_r`` are total time derivatives of ``v_o(x, t)`` and
  ``v_r(q, x, t)`` along ``(qdot, xdot)``: Richardson-extrapolated central differences;
* the orientation error from SciPy's rotation vector; ``J^+`` from ``numpy.linalg.pinv``;
  cost gradients from their formulas or central differences of their values.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from coopadapt.control.redundancy import (
    CostSum,
    JointLimitCost,
    ManipulabilityCost,
    QuadraticCost,
)

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def richardson(f, h: float):
    """d/ds f(s) at s = 0 by central differences at h and h/2, extrapolated: O(h^4)."""

    def central(step):
        return (np.asarray(f(step)) - np.asarray(f(-step))) / (2.0 * step)

    return (4.0 * central(0.5 * h) - central(h)) / 3.0


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def weighting(kind: str, rate: float, w_max: float, t: float) -> tuple[float, float]:
    """Eq. (36) and lambda = d/dt log w, written out."""
    if kind == "constant":
        return 1.0, 0.0
    if kind == "capped" and rate * t >= np.log(w_max):
        return w_max, 0.0
    return float(np.exp(rate * t)), rate


# -- costs -------------------------------------------------------------------------------
def cost_value(cost, robot, q) -> float:
    """H(q), from the formulas (independent of the Cost classes' own arithmetic)."""
    if isinstance(cost, CostSum):
        return sum(cost_value(c, robot, q) for c in cost.terms)
    if isinstance(cost, QuadraticCost):
        d = q - cost.q_c
        return 0.5 * d @ cost.m_h @ d  # m_h already holds the weight
    if isinstance(cost, JointLimitCost):
        lo, hi = cost.lower, cost.upper
        return float(np.sum(cost.weight * (hi - lo) ** 2 / (8.0 * (hi - q) * (q - lo))))
    if isinstance(cost, ManipulabilityCost):
        jac = frame_jacobian(robot, q)[list(robot.task.rows)]
        return -0.5 * cost.weight * np.linalg.slogdet(jac @ jac.T)[1]
    raise TypeError(type(cost))


def cost_gradient(cost, robot, q) -> np.ndarray:
    """grad H(q): exact for the quadratic and joint-limit costs, differences otherwise."""
    if isinstance(cost, CostSum):
        return sum(cost_gradient(c, robot, q) for c in cost.terms)
    if isinstance(cost, QuadraticCost):
        return cost.m_h @ (q - cost.q_c)
    if isinstance(cost, JointLimitCost):
        a, b = cost.upper - q, q - cost.lower
        scale = cost.weight * (cost.upper - cost.lower) ** 2 / 8.0
        return scale * (b - a) / (a * b) ** 2  # d/dq 1/((u - q)(q - l))
    eye = np.eye(q.size)
    return np.array(
        [
            richardson(lambda h, j=j: cost_value(cost, robot, q + h * eye[j]), 1e-3)
            for j in range(q.size)
        ]
    )


# -- kinematics --------------------------------------------------------------------------
def frame_jacobian(robot, q) -> np.ndarray:
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    return pin.getFrameJacobian(model, data, robot.grasp_frame_id, LWA).copy()


def frame_jacobian_rate(robot, q, v) -> np.ndarray:
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    pin.updateFramePlacements(model, data)
    return pin.getFrameJacobianTimeVariation(model, data, robot.grasp_frame_id, LWA).copy()


# -- regressors as exact differences -----------------------------------------------------
def _with_inertias(model: pin.Model, parameters: np.ndarray) -> pin.Model:
    out = model.copy()
    for body, chunk in enumerate(parameters.reshape(-1, 10), start=1):
        out.inertias[body] = pin.Inertia.FromDynamicParameters(chunk)
    return out


def _robot_torque(model, q, qdot, v, a) -> np.ndarray:
    data = model.createData()
    mass = pin.crba(model, data, q).copy()
    mass = np.triu(mass) + np.triu(mass, 1).T
    coriolis = pin.computeCoriolisMatrix(model, data, q, qdot).copy()
    return mass @ a + coriolis @ v + pin.computeGeneralizedGravity(model, data, q)


def robot_regressor(robot, q, qdot, v, a) -> np.ndarray:
    """Y_r(q, qdot, v, a) (n, 10 n_b): column j = [f(P + s_j e_j) - f(P)] / s_j."""
    base = robot.parameters
    f0 = _robot_torque(robot.model, q, qdot, v, a)
    cols = []
    for j in range(base.size):
        step = max(abs(base[j]), 1e-2)
        p = base.copy()
        p[j] += step
        cols.append((_robot_torque(_with_inertias(robot.model, p), q, qdot, v, a) - f0) / step)
    return np.array(cols).T


def _free_body(parameters: np.ndarray, gravity: np.ndarray) -> pin.Model:
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "load")
    model.appendBodyToJoint(
        joint, pin.Inertia.FromDynamicParameters(parameters), pin.SE3.Identity()
    )
    model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    return model


def _load_wrench(parameters, gravity, rotation, twist, v, a) -> np.ndarray:
    """M(R) a + N(R, xdot) v + G_l(R) in world axes about the load frame origin (6,)."""
    model = _free_body(parameters, gravity)
    data = model.createData()
    config = np.r_[np.zeros(3), Rotation.from_matrix(rotation).as_quat()]
    xm = np.kron(np.eye(2), rotation)  # X = diag(R, R)
    body_twist = xm.T @ twist
    mass_b = pin.crba(model, data, config).copy()
    mass_b = np.triu(mass_b) + np.triu(mass_b, 1).T
    coriolis_b = pin.computeCoriolisMatrix(model, data, config, body_twist).copy()
    gravity_b = pin.computeGeneralizedGravity(model, data, config).copy()
    mass = xm @ mass_b @ xm.T
    s6 = np.kron(np.eye(2), skew(twist[3:]))
    coriolis_pin = xm @ coriolis_b @ xm.T - mass @ s6  # valid, but not the code's choice
    # N is not unique: any N with N xdot = the Coriolis wrench and Mdot - 2N skew serves
    # Theorem 1. The code's (load.py, Eq. 7) is N = [[0, -S(w)S(h)], [S(w)S(h), S(w)I_p +
    # S(h x v)]], h = R m c, I_p = R I_o R^T: rebuilt here, and it must agree with
    # Pinocchio's on xdot itself (checked).
    h = rotation @ parameters[1:4]
    i6 = parameters[4:]
    inertia = (
        rotation
        @ np.array([[i6[0], i6[1], i6[3]], [i6[1], i6[2], i6[4]], [i6[3], i6[4], i6[5]]])
        @ rotation.T
    )
    sw = skew(twist[3:])
    coriolis = np.zeros((6, 6))
    coriolis[3:, :3] = sw @ skew(h)
    coriolis[:3, 3:] = -sw @ skew(h)
    coriolis[3:, 3:] = sw @ inertia + skew(np.cross(h, twist[:3]))
    if not np.allclose(coriolis @ twist, coriolis_pin @ twist, rtol=1e-12, atol=1e-12):
        raise AssertionError("the load's N xdot differs from Pinocchio's Coriolis wrench")
    return mass @ a + coriolis @ v + xm @ gravity_b


def load_regressor(gravity, rotation, twist, v, a) -> np.ndarray:
    """Y_o(x, xdot, v, a) (6, 10), columns as exact differences about a unit box."""
    base = pin.Inertia.FromBox(1.0, 0.3, 0.2, 0.1).toDynamicParameters()
    f0 = _load_wrench(base, gravity, rotation, twist, v, a)
    cols = []
    for j in range(10):
        p = base.copy()
        p[j] += 1.0
        cols.append(_load_wrench(p, gravity, rotation, twist, v, a) - f0)
    return np.array(cols).T


# -- the controller ----------------------------------------------------------------------
def _moved_pose(position, rotation, twist6, h):
    return position + h * twist6[:3], Rotation.from_rotvec(h * twist6[3:]).as_matrix() @ rotation


class Oracle:
    """The controller's output at one sample, from the formulas (see the module doc)."""

    def __init__(self, system, trajectory, gains, weighting_law, costs, internal_force):
        self.system, self.trajectory, self.gains = system, trajectory, gains
        self.weighting_law, self.costs = weighting_law, costs
        self.internal_force = np.asarray(internal_force, float)
        self.rows = list(system.task.rows)
        n, m, k = system.nv, system.task.dim, system.n_robots
        p = sum(r.n_parameters for r in system.robots)

        def diag(value, size):
            return np.broadcast_to(np.asarray(value, dtype=float), (size,)).copy()

        self.k_h = diag(gains.null_space_gain, k)
        self.gains_k_r, self.gains_k_o = diag(gains.k_r, n), diag(gains.k_o, m)
        self.gains_k_f = diag(gains.k_f, m * k)
        self.gains_k_i = diag(gains.k_i, m * k)
        self.rate_r, self.rate_o = diag(gains.adaptation_robot, p), diag(gains.adaptation_load, 10)

    def embed(self, x):
        out = np.zeros(6)
        out[self.rows] = x
        return out

    # load reference, Eqs. (29), (34): a function of the pose and t only
    def load_velocity(self, position, rotation, t):
        d = self.trajectory.sample(t)
        r_e = rotation @ d.rotation.T
        e6 = np.r_[position - d.position, Rotation.from_matrix(r_e).as_rotvec()]
        if not self.system.task.has_rotation:
            e6[3:] = 0.0
            v6 = np.r_[d.twist[:3], d.twist[3:]] - self.gains.gamma * e6
        else:
            v6 = np.r_[d.twist[:3], r_e @ d.twist[3:]] - self.gains.gamma * e6
        return e6, v6

    # robot reference, Eq. (33): a function of q, the pose and t
    def robot_velocity(self, q, position, rotation, t):
        _, v6 = self.load_velocity(position, rotation, t)
        out, grad_norms = [], []
        for i, (robot, s, cost) in enumerate(
            zip(self.system.robots, self.system.slices, self.costs, strict=True)
        ):
            jac = frame_jacobian(robot, q[s])[self.rows]
            r = rotation @ self.system.grasp_points[:, i]
            u6 = np.r_[v6[:3] + np.cross(v6[3:], r), v6[3:]]
            pinv = np.linalg.pinv(jac)
            grad = np.zeros(robot.nv) if cost is None else cost_gradient(cost, robot, q[s])
            p_grad = grad - pinv @ (jac @ grad)
            out.append(pinv @ u6[self.rows] - self.k_h[i] * p_grad)
            grad_norms.append(np.linalg.norm(p_grad))
        return np.concatenate(out), np.array(grad_norms)

    def __call__(self, meas, estimates, force_integral=None) -> dict:
        """The outputs at ``meas``; ``force_integral`` z (m k,), load axes, for K_i."""
        t, q, qdot = meas.t, meas.q, meas.qdot
        p, rot = meas.load_position, meas.load_rotation
        twist6 = self.embed(meas.load_twist)
        w, lam = self.weighting_law(t)
        e6, v_o6 = self.load_velocity(p, rot, t)

        def v_o_along(h):
            pp, rr = _moved_pose(p, rot, twist6, h)
            return self.load_velocity(pp, rr, t + h)[1]

        def v_r_along(h):
            pp, rr = _moved_pose(p, rot, twist6, h)
            return self.robot_velocity(q + h * qdot, pp, rr, t + h)[0]

        vdot_o6 = richardson(v_o_along, 1e-3)
        v_r, null_grad = self.robot_velocity(q, p, rot, t)
        vdot_r = richardson(v_r_along, 1e-3)
        s_r = qdot - v_r
        s_o = meas.load_twist - v_o6[self.rows]
        a_r = vdot_r - lam * s_r  # Eq. (41)
        a_o6 = vdot_o6 - lam * self.embed(s_o)  # Eq. (42)
        v_ff6 = self.embed(v_o6[self.rows])
        # regressors
        y_r_blocks = [
            robot_regressor(robot, q[s], qdot[s], v_r[s], a_r[s])
            for robot, s in zip(self.system.robots, self.system.slices, strict=True)
        ]
        y_o = load_regressor(self.system.gravity, rot, twist6, v_ff6, a_o6)[self.rows]
        # grasp matrix and internal forces, Eq. (44)
        k, m = self.system.n_robots, len(self.rows)
        blocks = []
        for i in range(k):
            t6 = np.eye(6)
            t6[3:, :3] = skew(rot @ self.system.grasp_points[:, i])
            blocks.append(t6[np.ix_(self.rows, self.rows)])
        g = np.hstack(blocks)
        g_pinv = np.linalg.pinv(g)
        proj = np.eye(m * k) - g_pinv @ g
        f_id_world = np.concatenate(
            [
                (np.kron(np.eye(2), rot) @ self.embed(self.internal_force[i * m : (i + 1) * m]))[
                    self.rows
                ]
                for i in range(k)
            ]
        )
        f_id = proj @ f_id_world
        f_i = proj @ meas.wrenches
        tau_f = f_id + self.gains_k_f * (f_id - f_i)
        if force_integral is not None:  # K_i X z, projected (control/internal_force.py)
            scaled = self.gains_k_i * force_integral
            held = np.concatenate(
                [
                    (np.kron(np.eye(2), rot) @ self.embed(scaled[i * m : (i + 1) * m]))[self.rows]
                    for i in range(k)
                ]
            )
            tau_f = tau_f + proj @ held
        load_cmd = y_o @ estimates.load_parameters - self.gains_k_o * s_o
        wrench_cmd = g_pinv @ load_cmd + tau_f
        tau, rate_r, start = [], [], 0
        for i, (robot, s) in enumerate(zip(self.system.robots, self.system.slices, strict=True)):
            y = y_r_blocks[i]
            p_hat = estimates.robot_parameters[start : start + y.shape[1]]
            jac = frame_jacobian(robot, q[s])[self.rows]
            tau.append(
                y @ p_hat - self.gains_k_r[s] * s_r[s] + jac.T @ wrench_cmd[i * m : (i + 1) * m]
            )
            rate_r.append(-(w**2) * self.rate_r[start : start + y.shape[1]] * (y.T @ s_r[s]))
            start += y.shape[1]
        return {
            "tau": np.concatenate(tau),
            "robot_parameter_rate": np.concatenate(rate_r),
            "load_parameter_rate": -(w**2) * self.rate_o * (y_o.T @ s_o),
            "error": e6[self.rows],
            "joint_velocity_error": s_r,
            "load_velocity_error": s_o,
            "reference_velocity": v_r,
            "reference_velocity_rate": vdot_r,
            "reference_acceleration": a_r,
            "load_reference_velocity": v_o6[self.rows],
            "load_reference_velocity_rate": vdot_o6[self.rows],
            "internal_force": f_i,
            "internal_force_desired": f_id,
            "null_gradient": null_grad,
            "weight": w,
            "weight_rate": lam,
        }
