"""Work-precision against MuJoCo: accuracy of the load's path against cost per simulated second.

The case (:func:`default_replay`): the default scenario's closed chain (two Pandas and the
2.5 kg box), from its initial state, driven open loop by the joint torques of the default
run's first ``horizon`` seconds, held over each 2 ms control period (zero-order hold). Both
simulators get exactly that torque sequence.

* coopadapt: :class:`coopadapt.plant.Plant` (the rigid closed chain, RK4 with the grasp
  projection) at steps of the control period divided by 1, 2, 3 (steps must divide the
  period: the torque jumps at its ends), the torque sequence replayed by
  :meth:`~coopadapt.plant.Plant.replay` (the steps in one compiled call);
* MuJoCo: the same robots and load (:func:`coopadapt.bench.mujoco_peer.welded_chain`, masses,
  inertias and geometry equal to the plant's) closed by soft welds, at several timesteps
  ``dt`` and weld time constants ``tc``, with its RK4 (the fair peer), Euler and
  implicitfast integrators, the torque sequence replayed by ``mujoco.rollout`` (its steps in
  one call too).

The reference is coopadapt's plant at the period / 64 (the period / 16 in ``--quick``); its
self-convergence (the same at twice that step) is recorded and sits far below every
reported error. The error of a point is the largest distance between its load frame origin
and the reference's over the samples at the ends of the control periods (``error_m``), and
the largest angle between the two orientations (``error_rad``). MuJoCo's errors fall as
``tc**2`` toward that same reference (its timestep barely matters with RK4): an independent
check that the reference is the physics both codes model. The cost is the wall time of the
stepping alone (the one call of each replay, no recording), per simulated second, the
median of ``rounds`` interleaved repeats. (Until 2026-12-24 both were stepped from a Python
loop, one call a step: some 8-10 us a 2 ms step for coopadapt's plant, whose Python layers
check and project each step, against under 1 us for ``mj_step``; ``rollout`` gives
``mj_step``'s states bit for bit, as ``tests/test_bench_work_precision.py`` checks.)

Section keys: ``work_precision`` (a list of points: ``simulator``, ``integrator``,
``label``, ``step_s``, ``weld_timeconst_s``, ``error_m``, ``error_rad``, ``us_per_sim_s``
with ``us_per_sim_s_spread`` and ``us_per_sim_s_runs``), ``work_precision_reference``
(the reference and its self-convergence) and ``work_precision_at`` (each line's cost at
1e-6 .. 1e-9 m, :func:`cost_at`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coopadapt.bench.mujoco_peer import STIFF_SOLIMP, set_chain_state, welded_chain
from coopadapt.bench.stats import median_spread
from coopadapt.plant import Plant, PlantState

__all__ = [
    "ReplayCase",
    "default_replay",
    "plant_replay",
    "mujoco_replay",
    "path_errors",
    "cost_at",
    "LINES",
    "ACCURACIES_M",
    "measure",
    "describe",
]

#: the accuracies the comparison is judged at (m)
ACCURACIES_M = (1e-6, 1e-7, 1e-8, 1e-9)

#: MuJoCo's default weld impedance, for the line that shows what it costs
DEFAULT_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class ReplayCase:
    """A closed chain, its initial state and a torque sequence held per control period."""

    plant: Plant  # the default run's plant: its system and true load
    initial_state: PlantState
    torques: np.ndarray  # (N, n): torque held over period j
    period: float  # s

    @property
    def horizon(self) -> float:
        """The simulated time (s)."""
        return len(self.torques) * self.period


@dataclass(frozen=True)
class LoadPath:
    """The load's path at the ends of the periods, and the wall time of the stepping."""

    positions: np.ndarray  # (N + 1, 3), m, world
    rotations: np.ndarray  # (N + 1, 3, 3)
    wall_s: float


@dataclass(frozen=True)
class Line:
    """One line of the figure: a simulator setting swept over its step."""

    label: str
    simulator: str
    integrator: str
    steps: tuple[int, ...]  # the control period divided by these
    timeconst_per_step: float | None = None  # MuJoCo: tc = this * dt
    solimp: tuple[float, ...] = STIFF_SOLIMP
    refsafe: bool = True
    quick: bool = True  # measured in --quick too


#: the lines of the comparison (MuJoCo's welds at the stiffest impedance unless said)
LINES = (
    Line("coopadapt (rigid chain, RK4)", "coopadapt", "RK4", (1, 2, 3)),
    Line("MuJoCo RK4, weld tc = 2 dt", "mujoco", "RK4", (1, 2, 4, 8, 16, 32), 2.0),
    Line(
        "MuJoCo RK4, weld tc = dt/2 (refsafe off)",
        "mujoco",
        "RK4",
        (1, 2, 4, 8, 16),
        0.5,
        refsafe=False,
    ),
    Line(
        "MuJoCo RK4, weld tc = 2 dt, default solimp",
        "mujoco",
        "RK4",
        (1, 4, 16),
        2.0,
        DEFAULT_SOLIMP,
        quick=False,
    ),
    Line("MuJoCo Euler, weld tc = 2 dt", "mujoco", "Euler", (1, 4, 16), 2.0),
    Line("MuJoCo implicitfast, weld tc = 2 dt", "mujoco", "implicitfast", (1, 4, 16), 2.0),
)


def default_replay(horizon: float) -> ReplayCase:
    """The default scenario's chain and the torques of its first ``horizon`` seconds."""
    from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario

    scenario = load_scenario(DEFAULT_SCENARIO).with_updates({"simulation.duration": horizon})
    built = build(scenario)
    log = built.run(record_lyapunov=False)
    periods = round(horizon / built.control_period)
    torques = np.array(log.array("tau")[:periods])  # row j: the torque of [t_j, t_j + T)
    return ReplayCase(built.plant, built.initial_state, torques, built.control_period)


def plant_replay(case: ReplayCase, divisions: int) -> LoadPath:
    """The coopadapt plant over the case at the period / ``divisions``: :meth:`Plant.replay`."""
    source = case.plant
    plant = Plant(source.system, source.load, step=case.period / divisions)
    start = time.perf_counter()
    states = plant.replay(case.initial_state, case.torques, case.period)
    wall = time.perf_counter() - start
    poses = [plant.load_pose(s) for s in states]
    return LoadPath(
        np.array([p.translation for p in poses]), np.array([p.rotation for p in poses]), wall
    )


def mujoco_replay(case: ReplayCase, line: Line, divisions: int) -> LoadPath:
    """MuJoCo over the case at dt = the period / ``divisions``, the line's weld.

    Its steps in one call, ``mujoco.rollout`` with the torques as ``qfrc_applied``: the same
    states, bit for bit, as ``mj_step`` called step by step (tested on the default case at
    1 and 2 steps a period), with no Python between the steps, as :meth:`Plant.replay`.
    """
    import mujoco
    from mujoco import rollout

    dt = case.period / divisions
    source, s0 = case.plant, case.initial_state
    chain = welded_chain(
        source.system,
        source.load,
        timestep=dt,
        weld_timeconst=line.timeconst_per_step * dt,
        integrator=line.integrator,
        solimp=line.solimp,
    )
    model, data, n = chain.model, chain.data, chain.nv_robots
    if not line.refsafe:  # let the weld be stiffer than MuJoCo's 2-timestep guard
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_REFSAFE)
    set_chain_state(chain, s0.q, s0.qdot, source.load_pose(s0), source.load_twist(s0))
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS  # its first entry is the time, then qpos
    initial = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, initial, spec)
    control = np.zeros((len(case.torques) * divisions, model.nv))  # each step's qfrc_applied
    control[:, :n] = np.repeat(case.torques, divisions, axis=0)
    warmstart, first = data.qacc_warmstart.copy(), data.qpos.copy()  # rollout steps data
    start = time.perf_counter()
    states, _ = rollout.rollout(model, data, initial, control, initial_warmstart=warmstart,
                                control_spec=mujoco.mjtState.mjSTATE_QFRC_APPLIED)  # fmt: skip
    wall = time.perf_counter() - start
    qpos = np.vstack([first, states[0, divisions - 1 :: divisions, 1 : 1 + model.nq]])
    rotations = np.array([pin.Quaternion(*q[n + 3 : n + 7]).matrix() for q in qpos])
    return LoadPath(qpos[:, n : n + 3], rotations, wall)


def path_errors(path: LoadPath, reference: LoadPath) -> tuple[float, float]:
    """Largest position (m) and orientation (rad) distance of the load to the reference."""
    position = float(np.linalg.norm(path.positions - reference.positions, axis=1).max())
    angle = max(
        float(np.linalg.norm(pin.log3(r_ref.T @ r)))
        for r, r_ref in zip(path.rotations, reference.rotations, strict=True)
    )
    return position, angle


def cost_at(points: list[dict], accuracy: float) -> dict[str, float | None]:
    """Each line's cost (us per simulated s) to reach an error of ``accuracy`` (m), or None.

    The cheapest point of the line within the accuracy, or, where the accuracy falls between
    that point and the next cheaper one, the log-log interpolation between the two (the cost
    at which the line crosses it). No extrapolation: a line whose every point is more
    accurate costs its cheapest point (it cannot step coarser than the control period), one
    whose every point is less accurate gets None.
    """
    out: dict[str, float | None] = {}
    for label in dict.fromkeys(p["label"] for p in points):
        line = sorted((p for p in points if p["label"] == label), key=lambda p: p["us_per_sim_s"])
        within = [i for i, p in enumerate(line) if p["error_m"] <= accuracy]
        if not within:
            out[label] = None
            continue
        i = within[0]
        if i == 0:
            out[label] = line[0]["us_per_sim_s"]
            continue
        (c0, e0), (c1, e1) = ((line[j]["us_per_sim_s"], line[j]["error_m"]) for j in (i - 1, i))
        f = np.log(accuracy / e0) / np.log(e1 / e0)
        out[label] = float(np.exp(np.log(c0) + f * np.log(c1 / c0)))
    return out


def _run(case: ReplayCase, line: Line, divisions: int) -> LoadPath:
    if line.simulator == "coopadapt":
        return plant_replay(case, divisions)
    return mujoco_replay(case, line, divisions)


def measure(quick: bool = False) -> dict:
    """The work-precision points, the reference and the cheapest cost at each accuracy."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return {"work_precision": [], "work_precision_note": "mujoco is not installed"}
    horizon, fine, rounds = (0.2, 16, 1) if quick else (1.0, 64, 5)
    case = default_replay(horizon)
    reference = plant_replay(case, fine)
    half = plant_replay(case, fine // 2)
    runs = [
        (line, d) for line in LINES if line.quick or not quick for d in line.steps
    ]  # interleaved: each round times every point once
    walls: list[list[float]] = [[] for _ in runs]
    errors: list[tuple[float, float]] = []
    for r in range(rounds):
        for i, (line, d) in enumerate(runs):
            path = _run(case, line, d)
            walls[i].append(path.wall_s / case.horizon * 1e6)
            if r == 0:
                errors.append(path_errors(path, reference))
    points = []
    for (line, d), wall, (error_m, error_rad) in zip(runs, walls, errors, strict=True):
        cost = median_spread(wall)
        dt = case.period / d
        points.append(
            {
                "simulator": line.simulator,
                "integrator": line.integrator,
                "label": line.label,
                "step_s": dt,
                "weld_timeconst_s": None
                if line.timeconst_per_step is None
                else line.timeconst_per_step * dt,
                "weld_solimp": None if line.simulator == "coopadapt" else list(line.solimp),
                "error_m": error_m,
                "error_rad": error_rad,
                "us_per_sim_s": cost["median"],
                "us_per_sim_s_spread": cost["spread"],
                "us_per_sim_s_runs": cost["runs"],
            }
        )
    self_convergence = path_errors(half, reference)
    return {
        "work_precision": points,
        "work_precision_reference": {
            "simulator": "coopadapt",
            "step_s": case.period / fine,
            "self_convergence_m": self_convergence[0],
            "self_convergence_rad": self_convergence[1],
            "horizon_s": case.horizon,
            "control_period_s": case.period,
            "rounds": rounds,
            "note": f"the plant at the period / {fine // 2} against it: the reference's error",
        },
        "work_precision_at": {f"{a:.0e}": cost_at(points, a) for a in ACCURACIES_M},
    }


def describe(result: dict) -> list[str]:
    """The work-precision points as table lines, and the cheapest cost at each accuracy."""
    points = result.get("work_precision", [])
    if not points:
        return [f"work-precision                 n/a ({result.get('work_precision_note')})"]
    ref = result["work_precision_reference"]
    lines = [
        f"work-precision over {ref['horizon_s']:.1f} s (reference: coopadapt at "
        f"{ref['step_s'] * 1e6:.2f} us, self-convergence {ref['self_convergence_m']:.1e} m)"
    ]
    for p in points:
        tc = "" if p["weld_timeconst_s"] is None else f" tc {p['weld_timeconst_s'] * 1e3:.3g} ms"
        lines.append(
            f"  {p['label'][:44]:44s} dt {p['step_s'] * 1e3:6.4f} ms{tc:14s} error "
            f"{p['error_m']:8.1e} m  {p['us_per_sim_s'] / 1e3:8.1f} ms/sim-s "
            f"(range {100 * p['us_per_sim_s_spread']:.0f} %)"
        )
    for accuracy, costs in result["work_precision_at"].items():
        ours = costs.get(LINES[0].label)
        peers = {k: v for k, v in costs.items() if k != LINES[0].label and v is not None}
        best = min(peers.items(), key=lambda kv: kv[1]) if peers else None
        peer = "none measured" if best is None else f"{best[1] / 1e3:.1f} ms ({best[0]})"
        us = "none measured" if ours is None else f"{ours / 1e3:.1f} ms"
        lines.append(f"  at {accuracy} m: coopadapt {us}, cheapest MuJoCo {peer} per sim-s")
    return lines
