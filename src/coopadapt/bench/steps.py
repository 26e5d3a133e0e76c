"""The step figures: one controller step, one plant step, the Pinocchio floor, by k and n.

* ``controller_step_us``: one controller step of two Pandas (p50, p99, p999 over many
  states of a run);
* ``floor_us``: the Pinocchio calls that one controller step makes, timed alone: the floor
  that the rest of the step, Python and the compiled arithmetic, sits on
  (``overhead_ratio`` = p50 / floor);
* ``plant_step_us``: one RK4 plant step of 2 ms with the grasp check (and projection where
  needed), from states and torques of a run;
* ``controller_step_us_by_k``: the controller's p50 for k = 2, 3, 4, 8 Pandas around one
  load, and ``plant_step_us_by_k`` for the same systems (``controller_k8_over_k2``);
* ``controller_step_us_by_joints``: the controller's p50 for two planar arms of 3 to 8 links.

Every figure is the median over ``steps_rounds`` interleaved rounds (each round times every
system once, in an order rotated from round to round, so that a slow phase of the machine
falls on all figures alike rather than on one), run in ``steps_processes`` fresh processes
one after the other; ``*_spread`` keys carry :func:`coopadapt.bench.stats.median_spread` of
the rounds (median, min, max, range over median, the rounds' values), ``p50_spread`` and
``p50_runs`` sit inside the percentile dicts. p99 and p999 pool the samples of all rounds.
``steps_others_cores``: the CPU (in cores) that other processes used during each round
(:class:`coopadapt.bench.stats.OthersLoad`), to tell a quiet run from a busy one.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coopadapt.bench.stats import OthersLoad, median_spread, percentiles, time_calls
from coopadapt.bench.systems import bench_load, controller_and_state, pandas_around_load
from coopadapt.errors import CoopAdaptError
from coopadapt.model.library import planar_robot
from coopadapt.model.system import CooperativeSystem
from coopadapt.plant import Sensors
from coopadapt.sim import run_closed_loop
from coopadapt.spatial import se3

__all__ = ["measure", "describe", "StepCase", "step_case", "floor_calls", "K_VALUES", "LINKS"]

K_VALUES = (2, 3, 4, 8)  # robots around the load
LINKS = (3, 4, 6, 8)  # links of each planar arm


@dataclass(frozen=True)
class StepCase:
    """One system's timed calls: a controller step and a plant step, each by sample index."""

    controller: Callable[[int], object]
    plant: Callable[[int], object]


def step_case(system, q, pose, load) -> StepCase:
    """The controller at measurements along a 0.2 s run, the plant at the run's states.

    The plant steps start at the run's own states with its torques (each step starts at a
    new state, so its first stage cannot share the grasp check's terms as it does
    in a run).
    """
    plant, state, controller, estimates = controller_and_state(system, q, pose, load)
    log = run_closed_loop(plant, controller, state, estimates, 0.2, 2e-3, record_lyapunov=False)
    sensors = Sensors(plant)
    meas = [sensors.measure(state, np.zeros(system.nv))]
    rng = np.random.default_rng(0)
    ts, qs, qds, taus = log.array("t"), log.array("q"), log.array("qd"), log.array("tau")
    for i in rng.integers(0, len(qs), 20):  # measurements along the run
        meas.append(sensors.measure(type(state)(float(ts[i]), qs[i], qds[i]), taus[i]))
    states = [type(state)(float(t), a, b) for t, a, b in zip(ts, qs, qds, strict=True)]
    return StepCase(
        controller=lambda j: controller.compute(meas[j % len(meas)], estimates),
        plant=lambda j: plant.step(
            states[j % (len(states) - 1)], taus[j % (len(states) - 1)], 2e-3
        ),
    )


def floor_calls(controller, q) -> Callable[[int], None]:
    """The kinematics one step of ``controller`` needs at q, as Pinocchio's calls, timed alone.

    One pass on the robots' stacked model: joint Jacobians and their rates, then the grasp
    placements; and the two regressors of the polarised Y_r where the controller forms them
    (:attr:`~coopadapt.control.AdaptiveController.regressor_passes`). Where the compiled
    recursions cover the joints the controller computes the kinematics in its own compiled
    call (:mod:`coopadapt.kernels.control_step`) and calls none of these: the floor stays
    Pinocchio's cost of them, the reference the bench's ratio has always had.
    """
    stacked = controller.system.stacked_model()
    model, data = stacked.model, stacked.model.createData()
    v = np.full(model.nv, 0.1)
    regressors = controller.regressor_passes

    def calls(_j: int) -> None:
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        for frame in stacked.grasp_frame_ids:
            pin.updateFramePlacement(model, data, frame)
        if regressors:
            pin.computeJointTorqueRegressor(model, data, q, v, v)
            pin.computeJointTorqueRegressor(stacked.weightless, data, q, v, v)

    return calls


def _planar_pair(links: int):
    """Two planar arms of ``links`` links facing each other, their joint angles and load pose."""
    lengths = [0.9 / links] * links
    masses = [1.0] * links
    arms = [
        planar_robot(lengths, masses, base=se3((x, 0.0, 0.0), rpy=(0, 0, yaw)), name=f"arm{i}")
        for i, (x, yaw) in enumerate(((-0.5, 0.0), (0.5, np.pi)))
    ]
    q_left = np.full(links, 0.9 / links) * np.r_[2.0, -np.ones(links - 1)]
    q_arm = np.r_[q_left, -q_left]
    tips = [
        a.grasp_pose(a.create_data(), q_arm[s]).translation
        for a, s in zip(arms, (slice(0, links), slice(links, 2 * links)), strict=True)
    ]
    pose = se3(0.5 * (tips[0] + tips[1]))
    return CooperativeSystem.from_configuration(arms, q_arm, pose), q_arm, pose


def _with_spread(samples_by_round: list[list[float]]) -> dict:
    """Percentiles of the pooled samples, the p50 the median of the rounds' p50s."""
    pooled = percentiles([x for r in samples_by_round for x in r])
    p50 = median_spread([percentiles(r)["p50"] for r in samples_by_round])
    return pooled | {"p50": p50["median"], "p50_spread": p50["spread"], "p50_runs": p50["runs"]}


def timed_rounds(rounds: int, n_main: int, n_each: int, offset: int = 0) -> dict:
    """The raw timings of ``rounds`` interleaved rounds in this process (s, per call).

    Returns ``{"controller": {name: [samples per round]}, "plant": {...}, "floor": [median
    per round], "others": [cores per round]}`` with names ``k2 .. k8``, ``n3 .. n8``;
    ``offset`` shifts the rotation of the order.
    """
    load = bench_load()
    cases: dict[str, StepCase] = {}
    for k in K_VALUES:
        cases[f"k{k}"] = step_case(*pandas_around_load(k), load)
    for links in LINKS:
        cases[f"n{links}"] = step_case(*_planar_pair(links), load)
    system, q, pose = pandas_around_load(2)
    floor_call = floor_calls(controller_and_state(system, q, pose, load)[2], q)
    names = list(cases)
    out: dict = {"controller": {name: [] for name in names}, "plant": {}, "floor": [], "others": []}
    for r in range(offset, offset + rounds):
        with OthersLoad() as load_of_others:
            for name in names[r % len(names) :] + names[: r % len(names)]:
                n = n_main if name == "k2" else n_each
                out["controller"][name].append(time_calls(cases[name].controller, n))
                if name.startswith("k"):
                    samples = time_calls(cases[name].plant, max(50, n // 5))
                    out["plant"].setdefault(name, []).append(samples)
            out["floor"].append(float(np.median(time_calls(floor_call, n_main))))
        out["others"].append(load_of_others.cores)
    return out


def _in_fresh_process(rounds: int, n_main: int, n_each: int, offset: int) -> dict:
    """:func:`timed_rounds` in a new Python process (its result as JSON on its stdout)."""
    code = (
        "import json, sys; from coopadapt.bench.steps import timed_rounds; "
        f"json.dump(timed_rounds({rounds}, {n_main}, {n_each}, {offset}), sys.stdout)"
    )
    try:
        done = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        )
    except subprocess.CalledProcessError as err:
        raise CoopAdaptError(
            f"a timing process failed: {err.stderr.strip().splitlines()[-1:]}"
        ) from err
    return json.loads(done.stdout)


def measure(quick: bool = False) -> dict:
    """The step figures above, as a dict.

    The full bench runs its rounds in ``processes`` fresh processes one after the other (a
    process's figures can sit 10 to 25 % off another's for its whole life, so rounds in one
    process are not independent repeats); ``--quick`` runs two rounds here.
    """
    if quick:
        raw, processes, rounds = [timed_rounds(2, 150, 60)], 1, 2
    else:
        processes, rounds = 5, 2
        raw = [_in_fresh_process(rounds, 600, 300, i * rounds) for i in range(processes)]
    ctrl = {
        name: [r for part in raw for r in part["controller"][name]] for name in raw[0]["controller"]
    }
    plant = {name: [r for part in raw for r in part["plant"][name]] for name in raw[0]["plant"]}
    floor = [1e6 * f for part in raw for f in part["floor"]]
    others = [c for part in raw for c in part["others"]]
    main = _with_spread(ctrl["k2"])
    floor_stats = median_spread(floor)
    out: dict = {
        "steps_rounds": rounds * processes,
        "steps_processes": processes,
        "steps_others_cores": others,
        "controller_step_us": main,
        "plant_step_us": _with_spread(plant["k2"]),
        "floor_us": floor_stats["median"],
        "floor_us_spread": floor_stats,
        "overhead_ratio": main["p50"] / floor_stats["median"],
    }
    for key, source, keys in (
        ("controller_step_us_by_k", ctrl, [f"k{k}" for k in K_VALUES]),
        ("plant_step_us_by_k", plant, [f"k{k}" for k in K_VALUES]),
        ("controller_step_us_by_joints", ctrl, [f"n{n}" for n in LINKS]),
    ):
        stats = {
            name[1:]: median_spread([percentiles(r)["p50"] for r in source[name]]) for name in keys
        }
        out[key] = {label: s["median"] for label, s in stats.items()}
        out[f"{key}_spread"] = stats
    out["controller_k8_over_k2"] = (
        out["controller_step_us_by_k"]["8"] / out["controller_step_us_by_k"]["2"]
    )
    return out


def _range(result: dict, key: str) -> str:
    """The largest range over median of a figure's rounds, in percent."""
    return f"{100 * max(s['spread'] for s in result[key + '_spread'].values()):.0f} %"


def _others(result: dict) -> str:
    """The other processes' CPU over the rounds, as "min .. max" cores."""
    cores = [c for c in result.get("steps_others_cores", []) if c is not None]
    return f"{min(cores):.2f} .. {max(cores):.2f}" if cores else "n/a"


def describe(result: dict) -> list[str]:
    """The step figures as table lines (medians of the rounds, their widest range)."""
    c, p = result["controller_step_us"], result["plant_step_us"]
    rounds = result["steps_rounds"]
    return [
        f"controller step (2 Pandas)     p50 {c['p50']:8.1f} us  p99 {c['p99']:8.1f} us  "
        f"p999 {c['p999']:8.1f} us  (median of {rounds} rounds, range "
        f"{100 * c['p50_spread']:.0f} %; other processes used {_others(result)} cores)",
        f"Pinocchio floor of that step   {result['floor_us']:8.1f} us  "
        f"(controller / floor = {result['overhead_ratio']:.1f}; range "
        f"{100 * result['floor_us_spread']['spread']:.0f} %)",
        f"plant step (RK4, 2 ms)         p50 {p['p50']:8.1f} us  p99 {p['p99']:8.1f} us  "
        f"(range {100 * p['p50_spread']:.0f} %)",
        "controller step by k (us)      "
        + "  ".join(f"k={k}: {v:.0f}" for k, v in result["controller_step_us_by_k"].items())
        + f"   (k=8 / k=2 = {result['controller_k8_over_k2']:.2f}; widest range "
        + _range(result, "controller_step_us_by_k")
        + ")",
        "plant step by k (us)           "
        + "  ".join(f"k={k}: {v:.0f}" for k, v in result["plant_step_us_by_k"].items())
        + f"   (widest range {_range(result, 'plant_step_us_by_k')})",
        "controller step by joints (us) "
        + "  ".join(f"n={k}: {v:.0f}" for k, v in result["controller_step_us_by_joints"].items())
        + f"   (widest range {_range(result, 'controller_step_us_by_joints')})",
    ]
