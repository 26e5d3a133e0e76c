"""The sampled-loop stability limits of the gains, predicted before a run from the plant's truth.

A controller sampled every T seconds with its torque held (zero-order hold) is stable only
while its gains are small against ``1/T`` and the inertias they act on. The limits, derived
in docs/gains.md and measured there by bisection on real runs:

* **The velocity loop** (k_r, k_o). The closed chain's admissible velocities are
  ``(qdot, xdot) = (Phi nu, L nu)``, with ``[Phi; L]`` an orthonormal basis of the null
  space of ``[J, -G^T]`` (rigid grasps). On them the kinetic energy is ``1/2 nu^T H nu``,
  ``H = Phi^T D Phi + L^T M L`` (the robots' and the load's true inertias), and the
  paper's velocity feedback ``-K_r s_r - J^T G^+ K_o s_o`` is the generalised force
  ``-B nu``, ``B = Phi^T K_r Phi + L^T K_o L`` (``Phi^T J^T G^+ = L^T``). Over one period
  ``nu_{k+1} = (I - T H^-1 B) nu_k``: stable while ``T lambda_max(H^-1 B) < 2``. The
  smallest control rate is ``lambda_max / 2``; the largest k_r (k_o) at the given rate
  scales K_r (K_o) alone until ``T lambda_max = 2``.
* **The adaptation loop** (the rates and w). The torque error ``Y P~`` drives ``nu`` and
  the explicit update ``P~_{k+1} = P~_k - T w^2 Gamma^-1 Y^T s_k`` closes the loop: with
  ``zeta = Z P~``, ``Z = [Phi^T Y_r, L^T Y_o]`` and ``S = Z Gamma^-1 Z^T``,
  ``[nu; zeta]_{k+1} = [[I - T H^-1 B, T H^-1], [-T w^2 S, I]] [nu; zeta]_k``, stable while
  its spectral radius is below 1, that is while ``w^2`` stays below a limit ``kappa``. The
  regressors are taken at rest (gravity dominates them on slow paths). The exponential
  weighting crosses it at ``t = ln(kappa) / (2 lambda)``; a capped one needs
  ``w_max^2 < kappa``.
  A measurement ``d`` periods old lowers the bound 2 to ``2 sin(pi / (2 (2 d + 1)))``
  (1 for one period, 0.618 for two; :func:`delay_bound`).
* **The internal-force loop** (K_f): ``e_f(k+1) = -K_f e_f(k) + d`` at any rate: K_f < 1
  (docs/findings.md).
* **The baselines' loops** (the damping and self-motion gains): an inverse-dynamics
  controller with a nominal inertia ``H^`` moves ``nu`` at ``H^-1 H^`` times the commanded
  acceleration, so a damping rate d (1/s) is stable while ``T d lambda_max(H^-1 H^) < 2``.

Each is evaluated at the initial state (the inertias change little along the example
paths); :func:`check_gains` logs one warning per limit crossed, naming the gain, its value,
the limit and the fix. This module reads the plant's true inertias, as the verdicts do:
it is an analysis of the simulated system, never an input of the controller.
:func:`adaptation_growth` measures the adaptation loop's limit on a real run (docs/gains.md,
tests/test_gain_limits.py).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

from coopadapt.model.load import load_regressor

__all__ = [
    "GainLimit",
    "gain_limits",
    "check_gains",
    "delay_bound",
    "velocity_loop_rate",
    "adaptation_growth",
    "ADAPTATION_KEY",
    "RATE_MARGIN",
]

_log = logging.getLogger("coopadapt.analysis.gain_limits")

#: the key of the adaptation loop's limit (both rates scaled together)
ADAPTATION_KEY = "controller.adaptation_robot and adaptation_load (scaled together)"
RATE_MARGIN = 1.2  # the control rate a message recommends: 1.2 times the predicted limit
_UNSTABLE = 1.0 + 1e-9  # a spectral radius above this grows (1 exactly: a marginal mode)


class GainLimit(NamedTuple):
    """One gain against its predicted sampled-loop limit.

    ``value`` and ``limit`` are on the gain's own scale (its largest entry for a per-row
    gain); ``rate_needed`` (Hz) is the smallest control rate at which ``value`` is stable
    (None where no rate helps, as for K_f); ``at`` the time (s) a growing weighting
    crosses the limit, None for a limit of the gains as set; ``fix`` the change of the gain
    that a message proposes (default: lower it below the limit).
    """

    key: str
    value: float
    limit: float
    rate_needed: float | None
    loop: str
    crossed: bool
    at: float | None = None
    fix: str | None = None

    @property
    def ratio(self) -> float:
        """``value / limit``: above 1 the loop is predicted to grow."""
        return self.value / self.limit if self.limit > 0.0 else math.inf

    def message(self, rate: float) -> str:
        """One line: the gain, its value, the limit and the fixes (for a crossed limit)."""
        fixes = []
        if self.rate_needed is not None and math.isfinite(self.rate_needed):
            fixes.append(f"raise simulation.control_rate to at least {_hz(self.rate_needed)} Hz")
        fixes.append(self.fix or f"lower {self.key} below {self.limit:.3g}")
        when = "" if self.at is None else f" at t = {self.at:.3g} s"
        return (
            f"{self.key} = {self.value:.3g} crosses its sampled-loop limit {self.limit:.3g}"
            f"{when} at {rate:g} Hz ({self.loop}): {' or '.join(fixes)}"
        )


def _hz(rate: float) -> str:
    """A recommended control rate: the limit times :data:`RATE_MARGIN`, up to 10 Hz."""
    return f"{10 * math.ceil(RATE_MARGIN * rate / 10):d}"


def _largest(stable: Callable[[float], bool], start: float = 1.0) -> float:
    """The largest c > 0 with ``stable(c)`` (monotone: stable below, unstable above)."""
    if not stable(1e-9):
        return 0.0
    lo, hi = start, start
    while stable(hi) and hi < 1e12:
        lo, hi = hi, hi * 4.0
    while not stable(lo) and lo > 1e-12:
        lo, hi = lo / 4.0, lo
    while hi / lo > 1.0 + 1e-6:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


class _Chain(NamedTuple):
    """The closed chain at the initial state, in admissible-velocity coordinates."""

    phi: np.ndarray  # (n, d): joint velocities of the admissible directions
    lin: np.ndarray  # (m, d): load twists of the same directions
    inertia: np.ndarray  # H, (d, d)


def _chain(built) -> _Chain:
    plant, system, state = built.plant, built.system, built.initial_state
    n, m, k = system.nv, system.task.dim, system.n_robots
    upper = np.array(plant.mass_matrix_upper(state))
    mass = np.triu(upper) + np.triu(upper, 1).T  # D, (n, n)
    rotation = plant.load_rotation(state)
    load_mass = system.task.select_square(plant.load.mass_matrix(rotation))  # M, (m, m)
    jacobian = np.zeros((m * k, n))
    for i, (robot, sl) in enumerate(zip(system.robots, system.slices, strict=True)):
        jacobian[i * m : (i + 1) * m, sl] = robot.grasp_jacobian(robot.create_data(), state.q[sl])
    grasp = system.grasp_matrix(rotation)
    basis = sla.null_space(np.hstack([jacobian, -grasp.T]))  # (n + m, d)
    phi, lin = basis[:n], basis[n:]
    return _Chain(phi, lin, phi.T @ mass @ phi + lin.T @ load_mass @ lin)


def delay_bound(delay: int) -> float:
    """The largest stable ``a = T lambda`` of ``nu_{k+1} = nu_k - a nu_{k-d}`` (d periods late).

    Its characteristic polynomial ``z^(d+1) - z^d + a`` has its roots inside the unit circle
    exactly for ``0 < a < 2 sin(pi / (2 (2 d + 1)))``: 2 without delay, 1 with one period,
    0.618 with two.
    """
    return 2.0 * math.sin(math.pi / (2.0 * (2 * delay + 1)))


def _largest_rate(inertia, damping) -> float:
    """``lambda_max(H^-1 B)`` (1/s), B and H symmetric, H positive definite."""
    return float(sla.eigh(damping, inertia, eigvals_only=True).max())


def velocity_loop_rate(inertia: np.ndarray, damping: np.ndarray, delay: int = 0) -> float:
    """The smallest stable control rate (Hz) of the velocity loop, ``lambda_max / a*(d)``."""
    return _largest_rate(inertia, damping) / delay_bound(delay)


def _adaptation_radius(inertia, damping, s_matrix, period, kappa) -> float:
    """Spectral radius of the one-period map of (nu, zeta) at ``w^2 = kappa``."""
    d = inertia.shape[0]
    step = period * np.linalg.solve(inertia, np.eye(d))  # T H^-1
    matrix = np.block([[np.eye(d) - step @ damping, step], [-period * kappa * s_matrix, np.eye(d)]])
    return float(np.abs(np.linalg.eigvals(matrix)).max())


def _paper_law(built, chain: _Chain) -> list[GainLimit]:
    controller, period = built.controller, built.control_period
    phi, lin, inertia = chain
    k_r, k_o = controller.velocity_gains
    b_r, b_o = phi.T @ (k_r[:, None] * phi), lin.T @ (k_o[:, None] * lin)
    damping = b_r + b_o
    delay = int(built.sensors.delay)
    bound = delay_bound(delay)
    rate = velocity_loop_rate(inertia, damping, delay)
    late = f", {delay} period(s) late" if delay else ""
    loop = f"the closed chain's velocity loop{late}, T lambda_max(H^-1 B) < {bound:.3g}"
    unstable = period * _largest_rate(inertia, damping) >= bound
    out = []
    for key, gain, fixed, own in (("k_r", k_r, b_o, b_r), ("k_o", k_o, b_r, b_o)):
        scale = _largest(
            lambda c, f=fixed, o=own: period * _largest_rate(inertia, c * o + f) < bound
        )
        value = float(gain.max())  # crossed, and fixed by this gain alone (limit > 0)
        out.append(GainLimit(f"controller.{key}", value, scale * value, rate, loop, 0 < scale < 1))
    if all(limit.crossed for limit in out):  # one message: the gain that needs the least change
        milder = max(range(2), key=lambda i: out[i].limit / out[i].value)
        out[1 - milder] = out[1 - milder]._replace(crossed=False)
    if unstable and not any(limit.crossed for limit in out):  # only both together fix it
        scale = bound / (period * _largest_rate(inertia, damping))
        out.append(
            GainLimit(
                "controller.k_r and controller.k_o (scaled together)", 1.0, scale, rate, loop,
                True, fix=f"scale controller.k_r and controller.k_o by at most {scale:.3g}",
            )
        )  # fmt: skip
    if not unstable:  # the adaptation loop rides on a stable velocity loop
        out.extend(_adaptation(built, chain, damping))
    return out


def _adaptation(built, chain: _Chain, damping) -> list[GainLimit]:
    """The adaptation loop's limit on w^2 (and its crossing time for a growing w)."""
    controller, system, state = built.controller, built.system, built.initial_state
    rate_r, rate_o = controller.adaptation_gains
    if not (np.any(rate_r > 0.0) or np.any(rate_o > 0.0)):
        return []
    phi, lin, inertia = chain
    zero = [np.zeros(r.nv) for r in system.robots]
    y_r = sla.block_diag(
        *[
            r.regressor(r.create_data(), state.q[sl], z, z, z)
            for r, sl, z in zip(system.robots, system.slices, zero, strict=True)
        ]
    )
    rotation = built.plant.load_rotation(state)
    z6 = np.zeros(6)
    y_o = system.task.select(load_regressor(rotation, z6, z6, z6, system.gravity))
    z = np.hstack([phi.T @ y_r, lin.T @ y_o])
    s_matrix = z @ (np.concatenate([rate_r, rate_o])[:, None] * z.T)
    period = built.control_period
    kappa = _largest(
        lambda c: _adaptation_radius(inertia, damping, s_matrix, period, c) < _UNSTABLE
    )
    weighting = controller.weighting
    loop = "the adaptation loop, w^2 T Gamma^-1 against the regressors and inertias"
    if weighting.kind == "constant" or weighting.rate == 0.0:
        w2 = 1.0
    elif weighting.kind == "capped":
        w2 = weighting.w_max**2
    else:  # exponential: w^2 = exp(2 lambda t) crosses kappa at some time
        at = math.log(max(kappa, 1.0)) / (2.0 * weighting.rate)
        duration = built.scenario.simulation.duration
        w_end = math.exp(min(weighting.rate * duration, 700.0))
        return [
            GainLimit(
                "w(t) of the exponential weighting", w_end, math.sqrt(kappa), None, loop,
                at < duration, at,
                f'use controller.weighting.kind = "capped" with w_max below {math.sqrt(kappa):.3g}',
            )
        ]  # fmt: skip
    needed = _period_limit(inertia, damping, s_matrix, w2)
    if weighting.kind == "capped" and w2 > 1.0:
        return [
            GainLimit(
                "controller.weighting.w_max", weighting.w_max, math.sqrt(kappa), needed,
                loop, w2 > kappa,
            )
        ]  # fmt: skip
    value = float(max(rate_r.max(), rate_o.max()))
    return [
        GainLimit(
            ADAPTATION_KEY, value,
            value * kappa, needed, loop, kappa < 1.0,
        )
    ]  # fmt: skip


def _period_limit(inertia, damping, s_matrix, w2) -> float:
    """The smallest control rate (Hz) at which the adaptation loop is stable at ``w^2``."""
    largest_period = _largest(
        lambda t: _adaptation_radius(inertia, damping, s_matrix, t, w2) < _UNSTABLE, 1e-3
    )
    return math.inf if largest_period == 0.0 else 1.0 / largest_period


def _baseline(built, chain: _Chain) -> list[GainLimit]:
    """The inverse-dynamics baselines: damping and self-motion rates against H^-1 H^."""
    controller, system, state = built.controller, built.system, built.initial_state
    phi, lin, inertia = chain
    p_r = built.estimates.robot_parameters
    cuts = np.cumsum([0] + [r.n_parameters for r in system.robots])
    nominal = sla.block_diag(
        *[
            r.with_parameters(p_r[a:b]).mass_matrix(r.create_data(), state.q[sl])
            for r, sl, a, b in zip(system.robots, system.slices, cuts[:-1], cuts[1:], strict=True)
        ]
    )
    from coopadapt.model.load import RigidLoad

    rotation = built.plant.load_rotation(state)
    load = RigidLoad.from_parameters(built.estimates.load_parameters)
    load_mass = system.task.select_square(load.mass_matrix(rotation))
    nominal_inertia = phi.T @ nominal @ phi + lin.T @ load_mass @ lin
    ratio = float(sla.eigh(nominal_inertia, inertia, eigvals_only=True).max())
    period = built.control_period
    loop = "the inverse dynamics' damping, T d lambda_max(H^-1 H^) < 2"
    limit_rate = 2.0 / (period * ratio)  # the largest stable damping rate d (1/s)
    if controller.variant == "object_impedance":
        mass = np.broadcast_to(np.asarray(controller.impedance.mass, float), lin.shape[:1])
        rates, _ = controller.rates  # D_d / M_d per row
        row = int(np.argmax(rates))
        gains = [("controller.impedance.damping", float(rates[row] * mass[row]), mass[row])]
        table = "impedance"
    else:
        gains = [("controller.qp.kd", float(np.max(controller.describe()["qp"]["kd"])), 1.0)]
        table = "qp"
    motion = float(controller.chain.self_motion_gain)
    gains.append((f"controller.{table}.self_motion_gain", motion, 1.0))
    return [
        GainLimit(
            key, value, limit_rate * per, value / per * ratio / 2.0, loop,
            value / per > limit_rate,
        )
        for key, value, per in gains
    ]  # fmt: skip


def gain_limits(built) -> list[GainLimit]:
    """Every predicted limit of a built run's gains (see the module docstring)."""
    controller = built.controller
    chain = _chain(built)
    out = _baseline(built, chain) if hasattr(controller, "chain") else _paper_law(built, chain)
    k_f = np.asarray(
        controller.gains.k_f if hasattr(controller, "gains") else controller.chain.k_f, float
    )
    value = float(np.max(k_f))
    out.append(
        GainLimit(
            "controller.k_f", value, 1.0, None,
            "the internal-force loop e_f(k+1) = -K_f e_f(k) + d, at any rate", value >= 1.0,
        )
    )  # fmt: skip
    return out


def check_gains(built) -> list[str]:
    """Log one warning per crossed limit; return their messages (for the divergence diagnosis).

    A limit that cannot be computed (a degenerate chain) is skipped: this check only warns.
    """
    try:
        limits = gain_limits(built)
    except (np.linalg.LinAlgError, ValueError, ArithmeticError) as err:
        _log.info("the gains' sampled-loop limits could not be computed (%s)", err)
        return []
    rate = 1.0 / built.control_period
    messages = [limit.message(rate) for limit in limits if limit.crossed]
    for text in messages:
        _log.warning(text)
    return messages


def adaptation_growth(scenario, factor: float) -> float:
    """The adaptation loop's growth on a real run, its rates at ``factor`` of their limit.

    ``scenario`` with constant weighting (w = 1), exact parameters and a held pose after a
    1 mm step, for 0.3 s, both adaptation rates scaled together to ``factor`` times the
    predicted limit of :func:`gain_limits`. Returns the peak ``|s_r|`` after the first 10 ms
    over the peak before (the step's own): about 1 below the limit, growing past it (the
    onset that docs/gains.md measures by bisection).
    """
    from coopadapt.scenario import build  # builds call check_gains: imported when run

    held = scenario.with_updates({"controller.weighting": {"kind": "constant"}})
    kappa = next(g for g in gain_limits(build(held)) if g.key == ADAPTATION_KEY)
    scale = factor * kappa.limit / kappa.value
    rates = held.controller
    updates = {
        "controller.adaptation_robot": rates.adaptation_robot * scale,
        "controller.adaptation_load": rates.adaptation_load * scale,
        "simulation.duration": 0.3,
        "trajectory": {"kind": "hold", "offset": {"time": 0.0, "translation": [0.001, 0, 0]}},
        "load.estimate": None,
    } | {f"robots[{i}].parameter_error": 0.0 for i in range(len(held.robots))}
    log = build(held.with_updates(updates)).run(record_lyapunov=False)
    s = np.abs(log.array("s_r")).max(axis=1)
    t = log.array("t")
    return float(s[t >= 0.01].max() / s[t < 0.01].max())
