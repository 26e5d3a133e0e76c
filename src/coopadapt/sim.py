"""The closed loop: sample the plant, run the controller, hold the torque, integrate, record.

Each control period T: the sensors sample the plant (the wrench under the torque held
until then), the controller computes the torque and its estimate rates, the plant advances
T seconds with that torque held (zero-order hold) and the estimates take an explicit Euler
step ``Phat += T * Phat_rate``; the controller's internal states (an integrator, filters)
become those it returned for the next sample. Every sample is recorded, with the
quantities that judge the paper's claims: the Lyapunov function V of Eq. (53), computed
with the plant's true D, M and parameters (which the controller never sees), and the
dissipation integral of Eq. (58).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from coopadapt.control.adaptive import AdaptiveController, ControllerState, ControlOutput
from coopadapt.control.base import Controller, check_controller
from coopadapt.errors import (
    CoopAdaptError,
    DivergenceError,
    NonFiniteError,
    ParameterError,
    ShapeError,
)
from coopadapt.interrupts import caused_by_interrupt
from coopadapt.kernels.integrate import euler_steps
from coopadapt.kernels.linalg import max_abs
from coopadapt.kernels.lyapunov import lyapunov_value
from coopadapt.kernels.so3 import poses_xyzquat
from coopadapt.model.load import RigidLoad
from coopadapt.plant.plant import Plant, PlantState
from coopadapt.plant.sensors import Sensors

__all__ = ["SimulationLog", "run_closed_loop", "lyapunov_terms", "advance_estimates"]


def advance_estimates(
    controller, estimates: ControllerState, out, period: float
) -> ControllerState:
    """The estimates one control period on: an explicit step of the update law's rates.

    Eqs. (45)-(46) integrated over ``period`` (s) from the controller's output ``out``, its
    internal states (filters, integrators) taken from ``out.next_internal`` when it has any,
    then the controller's projection (robust adaptation). Shared by the offline loop and the
    fixed-rate loop (:mod:`coopadapt.realtime.runner`).
    """
    internal = estimates.internal if out.next_internal is None else out.next_internal
    robot, robot_rate = estimates.robot_parameters, out.robot_parameter_rate
    load, load_rate = estimates.load_parameters, out.load_parameter_rate
    try:  # the fast path: arrays of matching shapes (the compiled step reads them by entry)
        fits = robot_rate.shape == robot.shape and load_rate.shape == load.shape
    except AttributeError:  # not arrays: the check below says which
        fits = False
    if not fits:
        for name, value, rate in (
            ("robot parameter rate", robot, robot_rate),
            ("load parameter rate", load, load_rate),
        ):
            if np.shape(rate) != np.shape(value):
                raise ShapeError(name, np.shape(value), np.shape(rate))
        robot, robot_rate, load, load_rate = (
            np.asarray(a, dtype=float) for a in (robot, robot_rate, load, load_rate)
        )
    robot, load = euler_steps(robot, robot_rate, load, load_rate, period)
    return controller.project(ControllerState(robot, load, internal))


DIVERGENCE_ERROR_LIMIT = 10.0  # m or rad: a task error beyond this is a divergence
# what Python and NumPy raise on numbers they cannot handle (overflow, a singular solve)
_NUMERICAL_ERRORS = (ArithmeticError, np.linalg.LinAlgError)


@dataclass
class SimulationLog:
    """Every recorded signal, one row (a dict) per control sample, and how the run ended.

    The names are those of :data:`coopadapt.results.DATASETS` and the few the loop adds
    (``dissipation``); :meth:`array` gives one signal over the run. With ``keep_rows`` False
    the rows are only counted (they go to ``on_sample``, e.g. a file), so memory does not
    grow with the run.
    """

    rows: list[dict[str, object]] = field(default_factory=list)
    failure: str | None = None  # the diagnosis when the run stopped early
    final_state: PlantState | None = None
    final_estimates: ControllerState | None = None  # the controller's state at the end
    keep_rows: bool = True
    count: int = 0

    def append(self, row: dict[str, object]) -> None:
        """Add one sample."""
        self.count += 1
        if self.keep_rows:
            self.rows.append(row)

    def array(self, name: str) -> np.ndarray:
        """One signal as an array, samples first."""
        if not self.keep_rows:
            raise ValueError("this log only counts its rows (keep_rows=False); read the file")
        return np.asarray([row[name] for row in self.rows])

    @property
    def signals(self) -> dict[str, list]:
        """Every signal as a list over the samples (built on demand from the rows)."""
        return {name: [row[name] for row in self.rows] for name in (self.rows[:1] or [{}])[0]}

    def __len__(self) -> int:
        return self.count


class _TrueLoad:
    """The plant's true load parameters P_o (10,) and M(I) (6, 6), read once per load.

    The loop's rows share the array of P_o (read-only) while the plant holds the same load.
    """

    def __init__(self, plant: Plant):
        self.plant = plant
        self.load: RigidLoad | None = None
        self.truth: tuple[np.ndarray, np.ndarray] | None = None

    def __call__(self) -> tuple[np.ndarray, np.ndarray]:
        """``(P_o, M(I))`` of the plant's load now."""
        load = self.plant.load
        if load is not self.load:
            parameters = load.parameters  # a copy of the load's own
            parameters.flags.writeable = False
            self.load, self.truth = load, (parameters, load.body_mass_matrix)
        return self.truth


class _Lyapunov:
    """V of Eq. (53) and its dissipation rate for one run of ``controller`` on ``plant``.

    What does not change during a run is looked up once: Gamma and K of the controller, the
    robots' true parameters, and the load's true parameters and M(I) while the plant holds
    the same load (``true_load``; a payload change swaps it).
    """

    def __init__(self, plant: Plant, controller: AdaptiveController, true_load=None):
        gamma_r, gamma_o = controller.adaptation_weights  # Gamma, zero where nothing adapts
        self.extension = getattr(controller, "lyapunov_extension", None)
        if self.extension is not None:  # its own Gamma(t) replaces the constant one
            gamma_r, gamma_o = np.zeros_like(gamma_r), np.zeros_like(gamma_o)
        self.gammas = gamma_r, gamma_o
        self.gains = controller.velocity_gains
        self.rows = controller.task_rows
        self.plant = plant
        self.robot_truth = plant.robot_parameters
        self.true_load = _TrueLoad(plant) if true_load is None else true_load

    def __call__(
        self, state: PlantState, out: ControlOutput, estimates: ControllerState, row=None
    ) -> tuple[float, float]:
        """``(V, rho^T K rho)`` at one sample (see :func:`lyapunov_terms`)."""
        plant = self.plant
        load_truth, load_body_mass = self.true_load()
        gamma_r, gamma_o = self.gammas
        k_r, k_o = self.gains
        value, dissipation = lyapunov_value(
            out.weight,
            state.qdot,
            out.reference_velocity,
            plant.load_twist(state),
            out.load_reference_velocity,
            plant.mass_matrix_upper(state),
            plant.load_rotation(state),
            load_body_mass,
            self.rows,
            estimates.robot_parameters,
            self.robot_truth,
            gamma_r,
            estimates.load_parameters,
            load_truth,
            gamma_o,
            k_r,
            k_o,
        )
        if self.extension is not None:
            energy, extra = self.extension(estimates, out, self.robot_truth, load_truth)
            value, dissipation = value + energy, dissipation + extra
            if row is not None:
                row["V_parameters"] = energy
        return float(value), float(dissipation)


def lyapunov_terms(
    plant: Plant,
    controller: AdaptiveController,
    state: PlantState,
    out: ControlOutput,
    estimates: ControllerState,
    row: dict | None = None,
) -> tuple[float, float]:
    """V of Eq. (53) with the true D, M, P, and the dissipation rate of Eq. (58).

    ``V = 1/2 rho_r^T D rho_r + 1/2 rho_o^T M rho_o + 1/2 Pt_r^T Gamma_r Pt_r +
    1/2 Pt_o^T Gamma_o Pt_o`` and ``rho_r^T K_r rho_r + rho_o^T K_o rho_o``, rho = w s.
    Parameters that do not adapt (zero rate) are left out of V. The velocity errors are the
    plant's true velocities less the controller's references, ``s_r = qdot - v_r`` and
    ``s_o = xdot - v_o`` (not the controller's own s, which sees the sensors). A controller
    with a ``lyapunov_extension`` (the composite law) adds its own parameter term and
    dissipation (:meth:`coopadapt.control.composite.CompositeController.lyapunov_extension`);
    ``row``, if given, then receives that parameter term as ``V_parameters``. (The loop
    keeps one :class:`_Lyapunov` for the run instead of calling this at each sample.)
    """
    return _Lyapunov(plant, controller)(state, out, estimates, row)


@np.errstate(over="ignore", invalid="ignore")  # a divergence is detected and reported
def run_closed_loop(
    plant: Plant,
    controller: Controller,
    initial_state: PlantState,
    estimates: ControllerState,
    duration: float,
    control_period: float,
    *,
    sensors: Sensors | None = None,
    log: SimulationLog | None = None,
    record_lyapunov: bool = True,
    progress=None,
    on_sample=None,
    load_change: tuple[float, RigidLoad] | None = None,
    timings: dict[str, float] | None = None,
    crossed_limits: Sequence[str] = (),
) -> SimulationLog:
    """Run the closed loop for ``duration`` seconds at ``control_period`` (s).

    ``controller`` is any member of the family (:class:`coopadapt.control.base.Controller`);
    V and its balance are recorded where it has the paper's Lyapunov function
    (``has_lyapunov``), NaN where it has none (a baseline).

    A divergence (non-finite numbers, a task error above 10 m or rad, a singular grasp
    Jacobian) stops the run; the samples so far are kept and ``log.failure`` says why.
    ``progress``, if given, is called with the simulated time after each period;
    ``on_sample`` with each recorded row (a dict), as it is recorded. ``load_change``
    ``(time, load)`` swaps the plant's load at that time (a payload change). ``timings``, if
    given, receives the wall seconds spent in each part of the loop: ``sensors``,
    ``controller``, ``record`` (checks, V and the row) and ``plant`` (the plant and the
    estimate update). ``crossed_limits``: the gains' crossed sampled-loop limits
    (:func:`coopadapt.analysis.gain_limits.check_gains`), which a divergence's diagnosis names.
    """
    if not control_period > 0.0:
        raise ParameterError("control period", control_period, "a positive number of seconds")
    steps = int(round(duration / control_period))
    if steps < 1 or abs(steps * control_period - duration) > 1e-9 * max(1.0, duration):
        raise ParameterError(
            "duration", duration, f"a whole number of control periods ({control_period} s)"
        )
    period = getattr(controller, "control_period", None)
    if period is not None and abs(period - control_period) > 1e-12 * control_period:
        raise ParameterError(
            "control period", control_period, f"the controller's own period, {period} s"
        )
    sensors = Sensors(plant) if sensors is None else sensors
    log = SimulationLog() if log is None else log
    lyapunov = check_controller(controller).has_lyapunov
    state = initial_state
    tau_prev = plant.holding_torques(state, np.zeros(plant.system.task.dim * plant.system.n_robots))
    true_load = _TrueLoad(plant)
    embed = plant.system.task.embed
    terms = _Lyapunov(plant, controller, true_load) if record_lyapunov and lyapunov else None
    dissipated = 0.0
    last_rate = None
    clock = time.perf_counter
    spent = [0.0, 0.0, 0.0, 0.0]  # sensors, controller, record, plant (s)
    try:
        for step in range(steps + 1):
            if load_change is not None and state.t >= load_change[0] - 1e-12:
                plant.set_load(load_change[1])
                load_change = None
            t0 = clock()
            meas = sensors.measure(state, tau_prev)
            t1 = clock()
            out = controller.compute(meas, estimates)
            t2 = clock()
            spent[0] += t1 - t0
            spent[1] += t2 - t1
            if not math.isfinite(max_abs(out.tau)):
                raise DivergenceError(state.t, "the controller's torques are non-finite")
            err = max_abs(out.error)
            if err > DIVERGENCE_ERROR_LIMIT:
                raise DivergenceError(state.t, f"the load error reached {err:.3g} m or rad")
            row = _sample_row(plant, embed, state, meas, out, estimates, tau_prev, true_load()[0])
            if terms is not None:
                v, rate = terms(state, out, estimates, row)
                if last_rate is not None:
                    dissipated += 0.5 * control_period * (rate + last_rate)
                last_rate = rate
                row["V"] = v
                row["dissipation"] = dissipated
                row["V_balance"] = v + dissipated
            elif record_lyapunov:  # a baseline: no V to balance
                row["V"] = row["dissipation"] = row["V_balance"] = math.nan
            log.append(row)
            if on_sample is not None:
                on_sample(row)
            t3 = clock()
            spent[2] += t3 - t2
            if step == steps:
                break
            state = plant.advance(state, out.tau, control_period)
            estimates = advance_estimates(controller, estimates, out, control_period)
            tau_prev = out.tau
            spent[3] += clock() - t3
            if progress is not None:
                progress(state.t)
    except SystemError as err:  # Ctrl-C inside a compiled kernel's call surfaces as this
        if caused_by_interrupt(err):
            raise KeyboardInterrupt from err
        raise
    except DivergenceError as err:  # the diagnosis names the gain limits that were crossed
        log.failure = str(DivergenceError(err.time, err.what, crossed_limits))
    except NonFiniteError as err:
        log.failure = str(DivergenceError(state.t, str(err), crossed_limits))
    except CoopAdaptError as err:
        log.failure = str(err)
    except _NUMERICAL_ERRORS as err:  # a backend's numerical failure: a diagnosis, not a crash
        log.failure = str(DivergenceError(state.t, f"{type(err).__name__}: {err}", crossed_limits))
    log.final_state = state
    log.final_estimates = estimates
    if timings is not None:
        timings.update(zip(("sensors", "controller", "record", "plant"), spent, strict=True))
    return log


def _sample_row(
    plant, embed, state, meas, out, estimates, tau_prev, load_truth
) -> dict[str, object]:
    """One sample's signals by dataset name; ``load_truth``: the plant's true P_o (10,).

    ``embed``: the task space's :meth:`~coopadapt.model.task.TaskSpace.embed`. The row holds
    the sample's arrays, not copies: the plant's states, the measurements and the
    controller's outputs are new arrays each period, which nothing writes into afterwards.
    """
    desired = out.desired
    poses = poses_xyzquat(
        meas.load_position, meas.load_rotation, desired.position, desired.rotation
    )
    return {
        "t": state.t,
        "q": meas.q,
        "qd": meas.qdot,
        "tau": out.tau,
        "tau_applied": plant.faults.applied_torque(out.tau),
        "x": poses[0],
        "x_des": poses[1],
        "xd": embed(meas.load_twist),
        "xd_des": desired.twist,
        "e": out.error,
        "e_rate": out.error_rate,
        "s_r": out.joint_velocity_error,
        "s_o": out.load_velocity_error,
        "F_e": meas.wrenches,
        "F_e_true": plant.constraint_wrenches(state, tau_prev),  # the plant's, before sensors
        "F_I": out.internal_force,
        "F_I_des": out.internal_force_desired,
        "P_r_hat": estimates.robot_parameters,  # new arrays each period (advance_estimates)
        "P_o_hat": estimates.load_parameters,
        "w": out.weight,
        "H": out.cost,
        "null_grad": out.null_gradient,
        "v_r": out.reference_velocity,
        "vdot_r": out.reference_velocity_rate,
        "v_o": out.load_reference_velocity,
        "vdot_o": out.load_reference_velocity_rate,
        "grasp_residual": plant.grasp_residual(state),
        "P_o_true": load_truth,
        **({} if out.prediction_error is None else {"eps": out.prediction_error}),
    }
