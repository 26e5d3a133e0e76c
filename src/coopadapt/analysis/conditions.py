"""The conditions of a run, written into ``trajectory.h5``, and the assumptions they violate.

:func:`run_conditions` is what the writer stores as the JSON attribute ``conditions`` (one
call); :func:`read_conditions` reads it back (older files: what their attributes say);
:func:`violated_assumptions` lists, from the file alone, the paper's assumptions a run breaks:
the faults (measurement delay, torque limits that clipped the command, friction, an external
wrench), sensor noise or bias, robust-adaptation remedies, the computed-torque baseline,
wrong estimates that do not adapt, a payload change. Whether the parameters were exact is
read from the data (``P_r_hat[0]`` against ``P_r_true``, ``P_o_hat[0]`` against
``P_o_true[0]``), never from the scenario.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

__all__ = [
    "CONDITIONS_VERSION",
    "run_conditions",
    "read_conditions",
    "violated_assumptions",
    "parameters_exact",
    "EXACT_PARAMETER_TOLERANCE",
]

CONDITIONS_VERSION = 1
# Estimates equal to the truth to 1e-9 of the largest true parameter are exact: a run built
# with the true parameters has them bit for bit (0.0); the smallest deliberate error the
# scenarios allow is 1e-3 of a parameter.
EXACT_PARAMETER_TOLERANCE = 1e-9


def _cost_kind(cost) -> str | None:
    if cost is None:
        return None
    terms = getattr(cost, "terms", None)
    if terms is not None:
        return "+".join(_cost_kind(t) for t in terms)
    return {
        "QuadraticCost": "quadratic",
        "JointLimitCost": "joint_limits",
        "ManipulabilityCost": "manipulability",
    }.get(type(cost).__name__, type(cost).__name__)


def _floats(value, size: int) -> list[float]:
    return np.broadcast_to(np.asarray(value, dtype=float), (size,)).tolist()


def _composite(controller) -> dict[str, Any] | None:
    """The composite law's settings and its R over ``[load task rows; joints]``, or None."""
    settings = getattr(controller, "composite", None)
    if settings is None:
        return None
    return {
        "bandwidth": float(settings.bandwidth),
        "prediction_weights": controller.prediction_weights.tolist(),
    }


def run_conditions(built) -> dict[str, Any]:
    """The conditions of a built run (:class:`coopadapt.scenario.Built`), JSON-ready.

    Read from the objects that run (controller, plant faults, sensors), not the scenario
    text: the variant and whether it has the paper's Lyapunov function, the gains as
    diagonals, the weighting, the costs per robot, the desired internal wrenches (task rows
    per grasp, load axes), the remedies, sensor noise and delay, the plant's faults and the
    time of a payload change. A baseline describes its own parameters (its ``describe()``:
    ``impedance`` or ``qp``, with K_f, k_H and zero adaptation rates; the paper's gains
    ``gamma``, ``k_r``, ``k_o`` are None). The paper's law adds the internal-force
    integral ``k_i`` and, for the composite law, its filter bandwidth and prediction
    weights R (``composite``: None for other variants).
    """
    controller, plant, sensors, system = built.controller, built.plant, built.sensors, built.system
    k, m = system.n_robots, system.task.dim
    noise, faults = sensors.noise, plant.faults
    weighting = controller.weighting
    limits = faults.torque_limits
    describe = getattr(controller, "describe", None)
    law = _paper_law(controller, k, m) if describe is None else describe()
    return {
        "version": CONDITIONS_VERSION,
        "variant": controller.variant,
        "has_lyapunov": bool(controller.has_lyapunov),
        "task_rows": list(system.task.rows),
        "control_period": float(built.control_period),
        "weighting": {
            "kind": weighting.kind,
            "rate": float(weighting.rate),
            "w_max": float(weighting.w_max),
        },
        **law,
        "costs": [_cost_kind(c) for c in controller.costs],
        "internal_force_load": np.asarray(controller.internal_force, dtype=float).tolist(),
        "sensors": {
            "joint_position_std": noise.joint_position_std,
            "joint_velocity_std": noise.joint_velocity_std,
            "joint_velocity_bias": noise.joint_velocity_bias,
            "wrench_std": noise.wrench_std,
            "wrench_bias": noise.wrench_bias,
            "load_pose_std": noise.load_pose_std,
            "load_twist_std": noise.load_twist_std,
            "delay": int(sensors.delay),
        },
        "faults": {
            "torque_limits": None if limits is None else np.asarray(limits).tolist(),
            "viscous_friction": float(faults.viscous_friction),
            "coulomb_friction": float(faults.coulomb_friction),
            "external_wrench": np.asarray(faults.external_wrench).tolist(),
            "external_frequency": float(faults.external_frequency),
        },
        "load_change_time": None if built.load_change is None else float(built.load_change[0]),
    }


def _paper_law(controller, k: int, m: int) -> dict[str, Any]:
    """The gains, rates and remedies of the paper's law (:class:`AdaptiveController`)."""
    gains = controller.gains
    rate_r, rate_o = controller.adaptation_gains
    k_r, k_o = controller.velocity_gains
    null_space = (
        [0.0] * k if controller.variant == "no_null_space" else _floats(gains.null_space_gain, k)
    )
    robust = controller.robust
    return {
        "gamma": float(gains.gamma),
        "k_r": k_r.tolist(),
        "k_o": k_o.tolist(),
        "k_f": _floats(gains.k_f, m * k),
        "k_i": _floats(gains.k_i, m * k),
        "composite": _composite(controller),
        "adaptation_robot": rate_r.tolist(),
        "adaptation_load": rate_o.tolist(),
        "null_space_gain": null_space,
        "robust": {
            "projection": robust.projection,
            "sigma": float(robust.sigma),
            "dead_zone": float(robust.dead_zone),
        },
    }


def read_conditions(data: dict) -> dict[str, Any] | None:
    """The ``conditions`` attribute of a run's data, or None in a file older than it."""
    raw = data.get("attrs", {}).get("conditions")
    if raw is None:
        return None
    return json.loads(raw if isinstance(raw, str) else bytes(raw).decode())


def _relative_gap(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    scale = max(float(np.max(np.abs(truth), initial=0.0)), 1e-300)
    return np.abs(np.asarray(estimate) - np.asarray(truth)) / scale


def parameters_exact(data: dict) -> tuple[bool, bool]:
    """Whether the initial robot and load estimates equal the truth (from the datasets)."""
    robot = _relative_gap(np.asarray(data["P_r_hat"])[0], np.asarray(data["P_r_true"]))
    load = _relative_gap(np.asarray(data["P_o_hat"])[0], np.asarray(data["P_o_true"])[0])
    return bool(np.all(robot <= EXACT_PARAMETER_TOLERANCE)), bool(
        np.all(load <= EXACT_PARAMETER_TOLERANCE)
    )


def _frozen_wrong(data: dict, cond: dict) -> str | None:
    """Wrong estimates that do not adapt (zero adaptation rate): the update law is off."""
    parts = []
    for label, hat, truth, rate in (
        ("robot", "P_r_hat", "P_r_true", "adaptation_robot"),
        ("load", "P_o_hat", "P_o_true", "adaptation_load"),
    ):
        truth_0 = np.asarray(data[truth])
        truth_0 = truth_0[0] if truth_0.ndim == 2 else truth_0
        gap = _relative_gap(np.asarray(data[hat])[0], truth_0)
        frozen = np.asarray(cond[rate]) == 0.0
        if np.any(frozen & (gap > EXACT_PARAMETER_TOLERANCE)):
            parts.append(label)
    if not parts:
        return None
    return f"the {' and '.join(parts)} estimates are wrong and do not adapt (rate 0)"


def violated_assumptions(data: dict, cond: dict | None) -> dict[str, str]:
    """The paper's assumptions this run violates: code -> one phrase with the numbers.

    Codes: ``noise``, ``delay``, ``torque_clipped``, ``friction``, ``external_wrench``,
    ``robust``, ``computed_torque``, ``frozen_estimates``, ``payload_change``. Torque
    limits count only where they acted (applied torque != commanded torque at some sample).
    """
    out: dict[str, str] = {}
    tau, applied = data.get("tau"), data.get("tau_applied")
    if tau is not None and applied is not None:
        clipped = np.abs(np.asarray(tau) - np.asarray(applied))
        if clipped.size and clipped.max() > 0.0:
            out["torque_clipped"] = (
                f"the torque limits clipped the command at {int(np.sum(clipped.max(axis=1) > 0))}"
                f" samples (by up to {clipped.max():.3g} N m)"
            )
    if cond is None:
        change = float(data.get("attrs", {}).get("load_change_time", -1.0))
        if change >= 0.0:
            out["payload_change"] = f"the payload changed at t = {change:g} s"
        return out
    sensors = cond["sensors"]
    noisy = {k: v for k, v in sensors.items() if k != "delay" and v != 0.0}
    if noisy:
        listed = ", ".join(f"{k} = {v:g}" for k, v in noisy.items())
        out["noise"] = f"sensor noise or bias ({listed})"
    if sensors["delay"]:
        out["delay"] = f"a measurement delay of {sensors['delay']} control period(s)"
    faults = cond["faults"]
    if faults["viscous_friction"] or faults["coulomb_friction"]:
        out["friction"] = (
            f"unmodelled joint friction (viscous {faults['viscous_friction']:g} N m s/rad, "
            f"Coulomb {faults['coulomb_friction']:g} N m)"
        )
    if any(faults["external_wrench"]):
        out["external_wrench"] = (
            f"an external wrench on the load ({np.linalg.norm(faults['external_wrench']):.3g} "
            "N, N m)"
        )
    robust = cond["robust"]
    remedies = [
        name
        for name, on in (
            (f"projection = {robust['projection']}", robust["projection"] != "none"),
            (f"sigma = {robust['sigma']:g}", robust["sigma"] > 0.0),
            (f"dead zone = {robust['dead_zone']:g}", robust["dead_zone"] > 0.0),
        )
        if on
    ]
    if remedies:
        out["robust"] = f"the update law is modified by robust adaptation ({', '.join(remedies)})"
    if cond["variant"] == "computed_torque":
        out["computed_torque"] = "the computed-torque baseline is not the paper's law"
    frozen = _frozen_wrong(data, cond)
    if frozen:
        out["frozen_estimates"] = frozen
    if cond["load_change_time"] is not None:
        out["payload_change"] = f"the payload changed at t = {cond['load_change_time']:g} s"
    return out
