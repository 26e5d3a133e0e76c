"""Mutation audit: whether the default test suite catches realistic one-line bugs.

Not run by pytest. Each mutant replaces one line of the controller, the composite law, the
internal-force integral, the kernels, the plant, the weighting, the costs, the recorder or
the verdicts; for each, the repository is copied (with its
compiled Numba cache: coopadapt's cache stamp covers every kernels/*.py, so a mutant there
recompiles the kernels and nothing stale runs), the mutant is applied to the copy and the
suite runs with ``-x``, the strongest fast tests first. A mutant is caught when a test
fails; the first failing test is reported.

    python tools/mutation_audit.py                 # every mutant, a table at the end
    python tools/mutation_audit.py control-a_r-lambda weighting-rate-twice   # some
    python tools/mutation_audit.py --list

Takes about a minute per kernel mutant on 2 cores (the recompilation), less for the others.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
KERNELS = "src/coopadapt/kernels/"


class Mutant(NamedTuple):
    """One bug: replace ``old`` (found exactly once) by ``new`` in ``path``."""

    name: str
    path: str
    old: str
    new: str
    what: str


MUTANTS = [
    # the controller's arithmetic (kernels/control.py)
    Mutant("control-a_o-lambda-sign", KERNELS + "control.py",
           "a_o6[row] = vdot_o6[row] - weight_rate * s_o  # Eq. (42)",
           "a_o6[row] = vdot_o6[row] + weight_rate * s_o  # Eq. (42)",
           "lambda's sign in a_o (Eq. 42)"),
    Mutant("control-a_r-lambda", KERNELS + "control.py",
           "out[at + 3 * n + j] = vdot_r[j] - weight_rate * s_r  # Eq. (41)",
           "out[at + 3 * n + j] = vdot_r[j]  # Eq. (41)", "lambda dropped from a_r (Eq. 41)"),
    Mutant("control-w-not-squared", KERNELS + "regressor_products.py",
           "signals[rate + i] = -w2 * robot_rate_gains[i] * y_s[i]",
           "signals[rate + i] = -weight * robot_rate_gains[i] * y_s[i]",
           "w instead of w^2 in the robots' update law (Eq. 45)"),
    Mutant("control-null-space-sign", KERNELS + "control.py",
           "v_r[a + j] = v0 - kh * grad_p", "v_r[a + j] = v0 + kh * grad_p",
           "ascends grad H in v_r (Eq. 33)"),
    Mutant("control-hessian-dropped", KERNELS + "control.py",
           "grad_p_rate = -(pinv_rate_z + pinv_jd_x[j, 2]) + (y[j, 3] - pjy[j, 3])",
           "grad_p_rate = -(pinv_rate_z + pinv_jd_x[j, 2])",
           "Hess H qdot dropped from vdot_r"),
    Mutant("control-pinv-rate-term", KERNELS + "control.py",
           "vdot0 = -pinv_jd_x[j, 0] + (y[j, 0] - pjy[j, 0]) + jt_lam[j, 2]",
           "vdot0 = -pinv_jd_x[j, 0] + jt_lam[j, 2]",
           "the P Jdot^T (J J^T)^-1 term of d(J^+)/dt dropped"),
    Mutant("control-rdot-dropped", KERNELS + "control.py",
           "d0 = w_meas[1] * r2 - w_meas[2] * r1  # r_dot = w x r\n"
           "        d1 = w_meas[2] * r0 - w_meas[0] * r2\n"
           "        d2 = w_meas[0] * r1 - w_meas[1] * r0\n",
           "d0 = d1 = d2 = 0.0  # r_dot = w x r\n", "rdot_i = w x r_i dropped"),
    Mutant("control-k_f-sign", KERNELS + "control.py",
           "wrench_cmd[c] = g_plus + f_id[c] + k_f[c] * (f_id[c] - f_i[c])",
           "wrench_cmd[c] = g_plus + f_id[c] + k_f[c] * (f_i[c] - f_id[c])",
           "K_f feedback sign (Eq. 44)"),
    Mutant("control-f_id-dropped", KERNELS + "control.py",
           "wrench_cmd[c] = g_plus + f_id[c] + k_f[c]", "wrench_cmd[c] = g_plus + k_f[c]",
           "F_Id feed-forward dropped"),
    Mutant("control-xdot_d-dropped", KERNELS + "control.py",
           "v_o6[i] = desired_twist[i] - gamma * e6[i]", "v_o6[i] = -gamma * e6[i]",
           "xdot_d dropped from v_o (Eq. 34)"),
    Mutant("control-xddot_d-dropped", KERNELS + "control.py",
           "vdot_o6[i] = desired_acceleration[i] - gamma * edot6[i]",
           "vdot_o6[i] = -gamma * edot6[i]", "xddot_d dropped from vdot_o"),
    Mutant("control-f_id-transposed", KERNELS + "control.py",
           "rotation[j, 0] * internal_force_load[i, 0]\n"
           "                + rotation[j, 1] * internal_force_load[i, 1]\n"
           "                + rotation[j, 2] * internal_force_load[i, 2]\n",
           "rotation[0, j] * internal_force_load[i, 0]\n"
           "                + rotation[1, j] * internal_force_load[i, 1]\n"
           "                + rotation[2, j] * internal_force_load[i, 2]\n",
           "R^T instead of R for the requested squeeze"),
    Mutant("control-load-rate-sign", KERNELS + "control.py",
           "rate_o[c] = -w2 * load_rate_gains[c] * rate_o[c]",
           "rate_o[c] = w2 * load_rate_gains[c] * rate_o[c]",
           "load update law's sign (Eq. 46)"),
    # shared kernels: load regressor, grasp matrix, V
    Mutant("geometry-gravity-sign", KERNELS + "geometry.py",
           "y[0, 0], y[1, 0], y[2, 0] = -px, -py, -pz", "y[0, 0], y[1, 0], y[2, 0] = px, py, pz",
           "the load regressor's mass column sign"),
    Mutant("geometry-grasp-moment", KERNELS + "geometry.py",
           "full[3, c + 1], full[3, c + 2] = -rz, ry", "full[3, c + 1], full[3, c + 2] = rz, ry",
           "one S(r_i) entry of the grasp matrix"),
    Mutant("lyapunov-load-w2", KERNELS + "lyapunov.py",
           "robot_rate + weight * weight * load_rate", "robot_rate + load_rate",
           "w^2 dropped from the load's dissipation in V's rate"),
    # the plant
    # (D's lower triangle read instead of its upper one is equivalent on pin 4.1, whose
    # Python crba fills both triangles: no test can catch it, so it is not listed)
    Mutant("plant-load-inertia-transposed", KERNELS + "kkt_factors.py",
           "* load_mass_body[3 * rr + p, 3 * cc + t] * rotation[c - 3 * cc, t]",
           "* load_mass_body[3 * rr + p, 3 * cc + t] * rotation[t, c - 3 * cc]",
           "the load's M(R) = X M X^T with one X transposed"),
    Mutant("plant-centripetal", KERNELS + "kkt_factors.py",
           "c6x, c6y, c6z = wy * uz - wz * uy, wz * ux - wx * uz, wx * uy - wy * ux",
           "c6x, c6y, c6z = ux, uy, uz",
           "the grasp point's centripetal acceleration"),
    Mutant("plant-drift-gravity", KERNELS + "geometry.py",
           "ax = bias[0] + gx + by * pz - bz * py", "ax = bias[0] + by * pz - bz * py",
           "gravity left in the drift that the joints' bias accelerations give"),
    Mutant("plant-drift-coriolis", KERNELS + "geometry.py",
           "cx = ax + wy * vz - wz * vy", "cx = ax",
           "the grasp drift's w x v term"),
    Mutant("plant-resolve-drift-sign", KERNELS + "kkt_factors.py",
           "wrenches[c] -= s + r_c[c]", "wrenches[c] -= s - r_c[c]",
           "the grasp acceleration constraint's drift with the wrong sign"),
    Mutant("plant-placements-row-major", KERNELS + "geometry.py",
           "out[i, r, c] = frames[f, r + 3 * c]", "out[i, r, c] = frames[f, 3 * r + c]",
           "Pinocchio's column-major frame rotations read row by row"),
    Mutant("plant-spatial-coupling-sign", KERNELS + "kkt_factors.py",
           "minv_g[row, o] = minv[row, 0] + x1 * rz - x2 * ry",
           "minv_g[row, o] = minv[row, 0] - x1 * rz + x2 * ry",
           "a spatial task's M^-1 G with S(r_i)'s sign flipped in one column"),
    Mutant("plant-spatial-xdd-load-term", KERNELS + "kkt_factors.py",
           "s += low_m[r, t] * z[t]", "s += 0.0 * z[t]",
           "a spatial task's load acceleration without M^-1 r_o"),
    Mutant("plant-load-bias-gyroscopic", KERNELS + "geometry.py",
           "out[3] = gy * hz - gz * hy + wy * uz - wz * uy", "out[3] = gy * hz - gz * hy",
           "the load's gyroscopic moment w x (I w) dropped from one row of its bias"),
    Mutant("plant-replay-projected-end-lost", "src/coopadapt/plant/plant.py",
           "                ends[step // divisions] = current",
           "                ends[step // divisions] = ends[step // divisions]",
           "a replay's period end keeps the unprojected state where the projection ran"),
    Mutant("plant-step-a4-test-dropped", KERNELS + "inner_stages.py",
           "        if not robots_regular(chain_index, chain_constants, state_work):",
           "        if not True:",
           "the compiled RK4 step no longer tests its start for a singular robot (A4)"),
    Mutant("plant-step-end-factors-start-velocity", KERNELS + "inner_stages.py",
           "chain_factor(chain_index, chain_constants, qdot_end, state_mass_upper,",
           "chain_factor(chain_index, chain_constants, qdot, state_mass_upper,",
           "the step's end state factored at the start's velocity, which the sensors then share"),
    Mutant("plant-step-end-check-start-velocity", KERNELS + "inner_stages.py",
           "chain_constants, qdot_end, state_work, grasp_to_load",
           "chain_constants, qdot, state_work, grasp_to_load",
           "the step's end grasp check (from its factors' Jacobians) at the start's velocity"),
    Mutant("plant-step-end-factors-kept-on-failure", "src/coopadapt/plant/kkt.py",
           "        self._factored = status == 0  # the end's factors;",
           "        self._factored = True  # the end's factors;",
           "a step whose end failed to factor (status 4) leaves its factors marked as made"),
    Mutant("plant-rk4-weight", KERNELS + "integrate.py",
           "(k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i])",
           "(k1v[i] + 2.0 * k2v[i] + k3v[i] + k4v[i])", "an RK4 weight"),
    Mutant("plant-friction-sign", "src/coopadapt/plant/faults.py",
           "        return -(\n", "        return (\n", "friction pushes along the motion"),
    # weighting, costs, regressor
    Mutant("weighting-cap-rate", "src/coopadapt/control/weighting.py",
           "            return self.w_max, 0.0", "            return self.w_max, self.rate",
           "lambda not zero once capped"),
    Mutant("weighting-rate-twice", "src/coopadapt/control/weighting.py",
           "return (math.exp(exponent) if", "return (math.exp(2.0 * exponent) if",
           "w = exp(2 lambda t)"),
    Mutant("weighting-cap-compare", "src/coopadapt/control/weighting.py",
           "exponent >= self._log_w_max", "exponent >= self.w_max",
           "the cap compared with w_max, not log w_max"),
    Mutant("controller-hessian-off", "src/coopadapt/control/adaptive.py",
           "qdot[sl] if self._k_h[i] != 0.0 else None", "None",
           "Hess H qdot never evaluated"),
    Mutant("cost-joint-limit-hessian", "src/coopadapt/control/redundancy.py",
           "return c * 2.0 * (p + (a - b) ** 2) / p**3 * v",
           "return c * (p + (a - b) ** 2) / p**3 * v",
           "joint-limit Hessian factor 2"),
    Mutant("newton-euler-gravity-sign", KERNELS + "newton_euler.py",
           "root[ap + t] = -gravity6[t]", "root[ap + t] = gravity6[t]",
           "the recursion starts from +g (the regressor's products)"),
    Mutant("newton-euler-no-joint-rate", KERNELS + "newton_euler.py",
           "_cross_into(row, vp, wrench_at, ap, u_p)", "_cross_into(row, vp, wrench_at, ap, 0.0)",
           "the joint axes' rate v x S u dropped from the bodies' accelerations"),
    Mutant("newton-euler-virtual-power-sign", KERNELS + "newton_euler.py",
           "_add_coefficients(body, 30, v, -sign, y_s, o)",
           "_add_coefficients(body, 30, v, sign, y_s, o)",
           "the sign of the velocity term in Y_r^T s_r"),
    # the plant's recursions and its compiled RK4 stages (kernels/rigid_body.py, inner_stages.py)
    Mutant("rigid-body-no-joint-rate", KERNELS + "rigid_body.py",
           "_cross_into(row, _V, _S, _A, u)", "_cross_into(row, _V, _S, _A, 0.0)",
           "the joint axes' rate V x S qdot dropped from the plant's bias accelerations"),
    Mutant("rigid-body-composite-unsummed", KERNELS + "rigid_body.py",
           "up[_IC + t] += row[_IC + t]", "up[_IC + t] += 0.0 * row[_IC + t]",
           "CRBA's composite inertias not summed over the subtrees"),
    Mutant("rigid-body-parallel-axis-sign", KERNELS + "rigid_body.py",
           "s += -m * p[r] * p[c] - p[r] * h[c] - h[r] * p[c]",
           "s += m * p[r] * p[c] - p[r] * h[c] - h[r] * p[c]",
           "the sign of m p p^T in a body's inertia about the world origin"),
    Mutant("rigid-body-armature-dropped", KERNELS + "rigid_body.py",
           "mass_upper[c, c] += constants[j, _ARMATURE]", "mass_upper[c, c] += 0.0",
           "the joints' armature left off D's diagonal"),
    Mutant("inner-stages-full-step-midpoint", KERNELS + "inner_stages.py",
           "scale = h if stage == 2 else 0.5 * h", "scale = h if stage >= 1 else 0.5 * h",
           "RK4's third stage taken at the full step instead of the midpoint"),
    Mutant("inner-stages-end-check-at-start", KERNELS + "inner_stages.py",
           "pass_terms(terms_index, terms_constants, gravity6, q_end, qdot_end, state_mass_upper,",
           "pass_terms(terms_index, terms_constants, gravity6, q, qdot, state_mass_upper,",
           "the step's end terms (and its grasp check) taken at the step's start"),
    Mutant("rigid-body-kinematics-rate-sign", KERNELS + "rigid_body.py",
           "_cross_into(row, _V, _S, _BODY, 1.0)  # V_j x S_j",
           "_cross_into(row, _S, _V, _BODY, 1.0)  # V_j x S_j",
           "the controller's Jacobian rates S x V instead of V x S"),
    Mutant("control-step-first-grasp-joint", KERNELS + "control_step.py",
           "frame_placement(joint_placements[grasp_joints[i]],",
           "frame_placement(joint_placements[grasp_joints[0]],",
           "every grasp placed from the first robot's grasp joint"),
    Mutant("regressor-gravity-twice", "src/coopadapt/model/robot.py",
           "pin.computeJointTorqueRegressor(weightless, data, q, half_difference, zero)",
           "pin.computeJointTorqueRegressor(model, data, q, half_difference, zero)",
           "the polarised regressor's second pass with gravity (cancels it)"),
    # the recorder and the loop
    Mutant("sim-tau-previous", "src/coopadapt/sim.py",
           '"tau": out.tau,', '"tau": tau_prev,', "the row records the previous torque"),
    Mutant("sim-estimate-update-sign", "src/coopadapt/kernels/integrate.py",
           "robot_out[i] = robot[i] + period * robot_rate[i]",
           "robot_out[i] = robot[i] - period * robot_rate[i]",
           "the loop integrates the robot estimates backwards"),
    Mutant("sim-dissipation-rectangle", "src/coopadapt/sim.py",
           "dissipated += 0.5 * control_period * (rate + last_rate)",
           "dissipated += control_period * rate", "V_balance by a one-sided rectangle rule"),
    # the composite law (kernels/composite.py, control/composite.py) and the integral
    Mutant("composite-held-torque", "src/coopadapt/control/composite.py",
           "held = np.zeros(n) if start else pred.torque",
           "held = np.zeros(n) if start else out.tau",
           "the wrench paired with the new torque, not the one held over the period"),
    Mutant("composite-filter-weights", KERNELS + "composite.py",
           "new = decay * filter_state + (1.0 - decay) * z",
           "new = (1.0 - decay) * filter_state + decay * z", "the filter's two weights swapped"),
    Mutant("composite-eps-sign", KERNELS + "composite.py",
           "eps = regressor @ estimates - new[:, p]", "eps = new[:, p] - regressor @ estimates",
           "the prediction error's sign"),
    Mutant("composite-information-period", KERNELS + "composite.py",
           "root = np.sqrt(period * weights).reshape(rows, 1)",
           "root = np.sqrt(weights).reshape(rows, 1)",
           "the information grows by W^T R W per sample, not T W^T R W"),
    Mutant("composite-load-momentum", KERNELS + "composite.py",
           "y_p[3:, 1:4] = -_skew_times(v, rotation)", "y_p[3:, 1:4] = _skew_times(v, rotation)",
           "the sign of h x v in the load's angular momentum"),
    Mutant("composite-robot-rest", KERNELS + "composite.py",
           "rest -= joint_jacobian_rates[r, c] * world[r, j]",
           "rest += joint_jacobian_rates[r, c] * world[r, j]",
           "the sign of sum_b Jdot_b^T h_b in a robot's rest term"),
    Mutant("composite-body-gravity", KERNELS + "composite.py",
           "weight[3:, 1:4] = -_skew_times(gravity, rot)",
           "weight[3:, 1:4] = _skew_times(gravity, rot)",
           "the sign of the first moments' gravity moment"),
    Mutant("composite-dissipation-half", "src/coopadapt/control/composite.py",
           "return energy, 0.5 * float(np.sum(self.prediction_weights * eps * eps))",
           "return energy, float(np.sum(self.prediction_weights * eps * eps))",
           "the loop's extended balance without the 1/2 of the least-squares gain"),
    Mutant("integral-sign", KERNELS + "internal_force.py",
           "return integral + period * load6[task_columns]",
           "return integral - period * load6[task_columns]", "the integrator runs backwards"),
    Mutant("integral-world-axes", KERNELS + "internal_force.py",
           "                    rotation[0, r] * error6[at]\n"
           "                    + rotation[1, r] * error6[at + 1]\n"
           "                    + rotation[2, r] * error6[at + 2]",
           "                    rotation[r, 0] * error6[at]\n"
           "                    + rotation[r, 1] * error6[at + 1]\n"
           "                    + rotation[r, 2] * error6[at + 2]",
           "the error integrated with R instead of R^T (not in load axes)"),
    Mutant("sim-internal-dropped", "src/coopadapt/sim.py",
           "internal = estimates.internal if out.next_internal is None else out.next_internal",
           "internal = estimates.internal",
           "the loop does not carry the controller's internal states"),
    Mutant("verdict-balance-unextended", "src/coopadapt/analysis/verdicts.py",
           'if composite is not None and "eps" in data:', 'if False and "eps" in data:',
           "the composite law judged on the paper's balance"),
    Mutant("writer-wrench-rows", "src/coopadapt/results/trajectory_file.py",
           "full[:, self._wrench_columns] = rows",
           "full[:, : rows.shape[1]] = rows",
           "planar wrenches written to rows 0-2 instead of the task rows"),
    # the baselines and the gain limits (issue 16)
    Mutant("impedance-stiffness-sign", "src/coopadapt/control/impedance.py",
           "self._damping_rate * terms.twist_error + self._stiffness_rate * terms.error",
           "self._damping_rate * terms.twist_error - self._stiffness_rate * terms.error",
           "the impedance's spring pushes away from the desired pose"),
    Mutant("impedance-mass-ignored", "src/coopadapt/control/impedance.py",
           'row_gains("impedance damping", imp.damping, m) / mass',
           'row_gains("impedance damping", imp.damping, m)',
           "D_d taken as a rate (M_d forgotten in the damping)"),
    Mutant("qp-grasp-rows-dropped", "src/coopadapt/control/task_qp.py",
           "equality[m:, at_q] = terms.jacobian", "equality[m:, at_q] = 0.0 * terms.jacobian",
           "the QP's rigid-grasp constraint loses its joint columns"),
    Mutant("qp-load-row-sign", "src/coopadapt/control/task_qp.py",
           "equality[:m, at_f] = -terms.grasp", "equality[:m, at_f] = terms.grasp",
           "the QP's load equation with the grasp wrenches' sign flipped"),
    Mutant("qp-torque-bound-dropped", "src/coopadapt/control/task_qp.py",
           '"u": self._bound - terms.bias,', '"u": _BIG - terms.bias,',
           "the QP's upper torque limit dropped (the clip afterwards hides it from the plant)"),
    Mutant("nominal-centripetal-dropped", KERNELS + "nominal.py",
           "centripetal[:3] = cross3(omega, cross3(omega, offsets[i]))",
           "centripetal[:3] = 0.0", "the grasp's centripetal acceleration left out"),
    Mutant("gain-limits-load-inertia", "src/coopadapt/analysis/gain_limits.py",
           "phi.T @ mass @ phi + lin.T @ load_mass @ lin", "phi.T @ mass @ phi",
           "the velocity loop's inertia without the load"),
]  # fmt: skip

FIRST = [
    "tests/test_controller_oracle.py",
    "tests/test_composite.py",
    "tests/test_composite_loop.py",
    "tests/test_composite_verdicts.py",
    "tests/test_lyapunov.py",
    "tests/test_verdicts.py",
    "tests/test_controller.py",
    "tests/test_reference.py",
    "tests/test_plant.py",
    "tests/test_plant_oracle.py",
    "tests/test_kkt_factors.py",
    "tests/test_plant_replay.py",
    "tests/test_singular_guard.py",
    "tests/test_kernels.py",
    "tests/test_newton_euler.py",
    "tests/test_control_step.py",
    "tests/test_rigid_body.py",
    "tests/test_load.py",
    "tests/test_faults.py",
    "tests/test_redundancy.py",
    "tests/test_recorder.py",
    "tests/test_baselines.py",
    "tests/test_gain_limits.py",
]  # then the rest of the suite, if none of these failed
SELF_CHECK = "tests/test_mutation_audit.py"
IGNORE = shutil.ignore_patterns(".git", ".venv", "runs", ".pytest_cache", "*.h5")


def occurrences(root: Path, mutant: Mutant) -> int:
    """How often the mutant's line occurs in its file under ``root`` (1 for a valid mutant)."""
    return (root / mutant.path).read_text().count(mutant.old)


def _apply(root: Path, mutant: Mutant) -> None:
    path = root / mutant.path
    source = path.read_text()
    count = occurrences(root, mutant)
    if count != 1:
        raise SystemExit(f"mutant {mutant.name}: {mutant.old!r} found {count} times in {path}")
    path.write_text(source.replace(mutant.old, mutant.new))


def run_one(mutant: Mutant | None, timeout: float) -> dict:
    """Copy the repository, apply the mutant, run the suite with -x; what failed first."""
    with tempfile.TemporaryDirectory(prefix="mutant-") as tmp:
        root = Path(tmp) / "repo"
        shutil.copytree(ROOT, root, ignore=IGNORE)
        if mutant is not None:
            _apply(root, mutant)
        env = dict(os.environ, PYTHONPATH=str(root / "src"))
        env.pop("NUMBA_CACHE_DIR", None)
        start = time.perf_counter()
        output, code = "", 0
        # the audit's own check (each mutant's line occurs once) fails in every mutated
        # copy: it would report any mutant as caught, so it is left out
        rest = ["tests", *(f"--ignore={f}" for f in (*FIRST, SELF_CHECK))]
        for args in (FIRST, rest):
            try:
                proc = subprocess.run(
                    [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *args],
                    cwd=root, env=env, capture_output=True, text=True, timeout=timeout,
                )  # fmt: skip
                output, code = output + proc.stdout + proc.stderr, proc.returncode
            except subprocess.TimeoutExpired:
                output, code = output + "timed out", -1
            if code != 0:
                break
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", output, flags=re.M)
    return {
        "mutant": None if mutant is None else mutant.name,
        "caught": code not in (0, -1) and bool(failed),
        "by": failed[0] if failed else None,
        "exit": code,
        "seconds": round(time.perf_counter() - start, 1),
        "tail": output[-600:] if not failed else "",
    }


def main() -> None:
    """Run the chosen mutants and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="mutants to run (default: all)")
    parser.add_argument("--list", action="store_true", help="list the mutants and stop")
    parser.add_argument("--baseline", action="store_true", help="also run the unmutated suite")
    parser.add_argument("--timeout", type=float, default=1200.0, help="seconds per mutant")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    args = parser.parse_args()
    if args.list:
        for m in MUTANTS:
            print(f"{m.name:28s} {m.path}: {m.what}")
        return
    chosen = [m for m in MUTANTS if not args.names or m.name in args.names]
    results = []
    if args.baseline:
        base = run_one(None, args.timeout)
        print(f"baseline: exit {base['exit']} in {base['seconds']} s", flush=True)
        if base["exit"] != 0:
            raise SystemExit(f"the unmutated suite fails: {base['by']}\n{base['tail']}")
    for mutant in chosen:
        result = run_one(mutant, args.timeout)
        results.append(result)
        verdict = f"caught by {result['by']}" if result["caught"] else "SURVIVED"
        print(f"{mutant.name:28s} {verdict} ({result['seconds']} s)", flush=True)
        if args.json:
            args.json.write_text(json.dumps(results, indent=1))
    print("\n| mutant | what | caught by |\n|---|---|---|")
    for m, r in zip(chosen, results, strict=True):
        print(f"| {m.name} | {m.what} | {r['by'] if r['caught'] else '**survived**'} |")
    survivors = [r["mutant"] for r in results if not r["caught"]]
    print(f"\n{len(results) - len(survivors)} of {len(results)} caught")
    sys.exit(1 if survivors else 0)


if __name__ == "__main__":
    main()
