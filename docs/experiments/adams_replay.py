"""Adams methods for the plant, on the work-precision replay: one or two solves a step.

RK4 solves the closed chain four times a step. An Adams method reuses the derivatives of
past steps: Adams-Bashforth 4 (AB4) needs one new solve a step, with Adams-Moulton's
corrector (ABM4, predict-evaluate-correct) two. Under a torque that jumps every period the
past derivatives are of other torques; since the accelerations are affine in the torque,
they can be re-solved under the current one at the past states (``reeval``: substitutions
at kept factors, in a compiled plant). This measures the load path's error against the
fine reference of the bench (:mod:`coopadapt.bench.work_precision`, the default run's first
second of torques), the first three steps by RK4, each step followed by the grasp
projection (:class:`coopadapt.plant.integrate.GraspProjector`), whose moves are counted.

Measured on 2026-12-24 (1 s): AB4 4.2e-6 m at 2 ms and 3.2e-6 m at 1 ms with ``reeval``,
2.6e-3 and 1.7e-3 m without; ABM4 3.7e-6 and 1.1e-6 m with, 7e-4 and 3.7e-4 m without;
RK4 2.0e-11 m at 2 ms. The projection moves the state at every Adams step (497 of the 500
steps at 2 ms; the other three are RK4's). Halving the step hardly helps: the state's
derivative has a kink at each torque jump, which the Adams polynomial spans. Not built
(docs/hot_path.md, the fourth round).

Run from the repository root (about 2 minutes):
    .venv/bin/python docs/experiments/adams_replay.py
"""

from __future__ import annotations

import numpy as np

from coopadapt.bench.work_precision import LoadPath, default_replay, path_errors, plant_replay
from coopadapt.plant import Plant, PlantState
from coopadapt.plant.integrate import GraspProjector

AB4 = (55.0, -59.0, 37.0, -9.0)  # x_n+1 = x_n + h/24 sum c_j f_n-j
AM4 = (9.0, 19.0, -5.0, 1.0)  # x_n+1 = x_n + h/24 (9 f_n+1 + 19 f_n - 5 f_n-1 + f_n-2)


def replay(case, method: str, divisions: int, reeval: bool):
    """The load path of an Adams replay, and how many steps the projection moved."""
    source = case.plant
    plant = Plant(source.system, source.load, step=case.period / divisions)
    projector = GraspProjector(source.system)
    h = case.period / divisions
    state, states, past, moved = case.initial_state, [case.initial_state], [], 0

    def qdd(q, qdot, tau):
        return plant.accelerations(PlantState(0.0, q, qdot), tau).qdd

    for tau in case.torques:
        for _ in range(divisions):
            q, qdot = state.q, state.qdot
            if len(past) < 3:  # the start by RK4
                past.append((q, qdot, qdd(q, qdot, tau)))
                state = plant.step(state, tau, h)
                continue
            rates_q = [qdot] + [p[1] for p in reversed(past)]
            rates_v = [qdd(q, qdot, tau)] + [
                qdd(p[0], p[1], tau) if reeval else p[2] for p in reversed(past)
            ]
            q_new = q + h / 24 * sum(c * f for c, f in zip(AB4, rates_q, strict=True))
            qdot_new = qdot + h / 24 * sum(c * f for c, f in zip(AB4, rates_v, strict=True))
            if method == "ABM4":
                corrected_q = [qdot_new, *rates_q[:3]]
                corrected_v = [qdd(q_new, qdot_new, tau), *rates_v[:3]]
                q_new = q + h / 24 * sum(c * f for c, f in zip(AM4, corrected_q, strict=True))
                qdot_new = qdot + h / 24 * sum(c * f for c, f in zip(AM4, corrected_v, strict=True))
            past = [*past[1:], (q, qdot, rates_v[0])]
            projected_q, projected_qdot = projector.project(q_new, qdot_new)
            moved += not (
                np.array_equal(projected_q, q_new) and np.array_equal(projected_qdot, qdot_new)
            )
            state = PlantState(state.t + h, projected_q, projected_qdot)
        states.append(state)
    poses = [plant.load_pose(s) for s in states]
    path = LoadPath(
        np.array([p.translation for p in poses]), np.array([p.rotation for p in poses]), 0.0
    )
    return path, moved


def main() -> None:
    """Print each method's error at 2 ms and 1 ms, with and without the re-solves."""
    case = default_replay(1.0)
    reference = plant_replay(case, 32)
    error = path_errors(plant_replay(case, 1), reference)[0]
    print(f"RK4 at 2 ms: {error:.2e} m")
    for method in ("AB4", "ABM4"):
        for reeval in (True, False):
            for divisions in (1, 2):
                path, moved = replay(case, method, divisions, reeval)
                error = path_errors(path, reference)[0]
                steps = len(case.torques) * divisions
                print(f"{method}, past derivatives re-solved: {reeval}, step "
                      f"{case.period / divisions * 1e3:.0f} ms: {error:.2e} m, the projection "
                      f"moved {moved} of {steps} steps")  # fmt: skip


if __name__ == "__main__":
    main()
