"""Lower-order explicit Runge-Kutta methods on the work-precision replay: cheaper or not.

The bench's work-precision case (:func:`coopadapt.bench.work_precision.default_replay`:
the default run's first second of torques, held over each 2 ms period) integrated by
explicit Runge-Kutta methods of 2, 3 and 4 stages, each stage one closed-chain solve
(``Plant.accelerations``, the plant's own dynamics), without the grasp projection; the
load's path is compared with the bench's reference (the plant at the period / 16). A
method's cost is about its number of stages times the plant's cost per stage, so a
3-stage method costs about 3/4 of RK4. Prints each method's largest position and
orientation error over the second at 2 ms and 1 ms.

Measured (2026-12-15), at 2 ms and 1 ms: midpoint 2.6e-6 and 6.5e-7 m; Heun 2.4e-6 and
6.0e-7 m; Kutta's and Ralston's third order 8.4e-9 and 1.1e-9 m; RK4 2.3e-11 and 1.4e-12 m
(the plant with its projection: 2.0e-11 and 1.4e-12 m).

Then, for Ralston's third order and RK4 at 2 ms with the plant's grasp projection after
each step (:class:`coopadapt.plant.integrate.GraspProjector`, where a grasp pose error
exceeds its tolerance, as the plant does): how many of the steps needed it, what one
projection costs, and what one plant step costs (``Plant.step``, RK4 with its check).
Measured (2026-12-22, another host): Ralston 3 needs the projection in 195 of the 500
steps, at 38 us each (median), and RK4 in 1. The plant's step takes 73 us. So a third-order
step at 3/4 of RK4's cost (about 55 us) would add back 15 us a step on average in
projections, and would cost about what RK4 costs. The plant's own check also tests the
velocities, and would project more often. About 5 s:

    .venv/bin/python docs/experiments/lower_order.py
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from coopadapt.bench import work_precision
from coopadapt.plant import PlantState
from coopadapt.plant.integrate import GraspProjector

#: (name, a (lower triangle, rows by stage), b): the Butcher tableaux
METHODS = (
    ("midpoint", ((), (0.5,)), (0.0, 1.0)),
    ("Heun", ((), (1.0,)), (0.5, 0.5)),
    ("Kutta 3", ((), (0.5,), (-1.0, 2.0)), (1 / 6, 2 / 3, 1 / 6)),
    ("Ralston 3", ((), (0.5,), (0.0, 0.75)), (2 / 9, 1 / 3, 4 / 9)),
    ("RK4", ((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)), (1 / 6, 1 / 3, 1 / 3, 1 / 6)),
)


def explicit_step(plant, state, tau, h, a, b):
    """One explicit Runge-Kutta step of the closed chain (q, qdot) with ``tau`` held."""
    rates_q, rates_v = [], []
    for i in range(len(b)):
        q = state.q + h * sum((c * k for c, k in zip(a[i], rates_q, strict=False)), 0.0)
        v = state.qdot + h * sum((c * k for c, k in zip(a[i], rates_v, strict=False)), 0.0)
        rates_q.append(v)
        rates_v.append(plant.accelerations(PlantState(state.t + h, q, v), tau).qdd)
    q = state.q + h * sum(c * k for c, k in zip(b, rates_q, strict=True))
    v = state.qdot + h * sum(c * k for c, k in zip(b, rates_v, strict=True))
    return PlantState(state.t + h, q, v)


def replay(case, a, b, divisions):
    """The load's positions and rotations at the ends of the control periods."""
    plant, state = case.plant, case.initial_state
    h = case.period / divisions
    poses = [plant.load_pose(state)]
    for tau in case.torques:
        for _ in range(divisions):
            state = explicit_step(plant, state, tau, h, a, b)
        poses.append(plant.load_pose(state))
    return np.array([p.translation for p in poses]), np.array([p.rotation for p in poses])


def projections(case, a, b):
    """Steps at 2 ms that needed the grasp projection, and the wall time (s) of each one."""
    plant, state = case.plant, case.initial_state
    projector = GraspProjector(plant.system)
    walls = []
    for tau in case.torques:
        state = explicit_step(plant, state, tau, case.period, a, b)
        if projector.residual(state.q) > projector.tolerance:
            start = time.perf_counter()
            q, qdot = projector.project(state.q, state.qdot)
            walls.append(time.perf_counter() - start)
            state = PlantState(state.t, q, qdot)
    return walls


def plant_step_us(case, repeats: int = 5) -> float:
    """The plant's own step (RK4 and its check) over the case at 2 ms: us a step, best round."""
    plant = case.plant
    best = np.inf
    for _ in range(repeats):
        state = case.initial_state
        start = time.perf_counter()
        for tau in case.torques:
            state = plant.step(state, tau, case.period)
        best = min(best, (time.perf_counter() - start) / len(case.torques))
    return best * 1e6


def main() -> None:
    """Print each method's errors against the bench's reference."""
    case = work_precision.default_replay(1.0)
    reference = work_precision.plant_replay(case, 16)
    for name, a, b in METHODS:
        for divisions in (1, 2):
            positions, rotations = replay(case, a, b, divisions)
            error_m = np.linalg.norm(positions - reference.positions, axis=1).max()
            error_rad = max(
                np.linalg.norm(pin.log3(r_ref.T @ r))
                for r, r_ref in zip(rotations, reference.rotations, strict=True)
            )
            print(
                f"{name:10s} {len(b)} stages, {case.period / divisions * 1e3:.0f} ms: "
                f"{error_m:.1e} m, {error_rad:.1e} rad"
            )
    for name, a, b in METHODS:
        if name in ("Ralston 3", "RK4"):
            walls = projections(case, a, b)
            cost = f", {np.median(walls) * 1e6:.0f} us each (median)" if walls else ""
            print(f"{name:10s} at 2 ms: the projection in {len(walls)} of "
                  f"{len(case.torques)} steps{cost}")  # fmt: skip
    print(f"the plant's step (RK4 and its check) at 2 ms: {plant_step_us(case):.0f} us")


if __name__ == "__main__":
    main()
