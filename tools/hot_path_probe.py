"""Where a control period of the default scenario goes: the figures of docs/hot_path.md.

Not run by pytest. Times, on the default scenario's initial state (medians of 9 rounds,
microseconds per call): a state's terms by Pinocchio's passes and by the plant's compiled
recursions, the controller's kinematics as Pinocchio's calls (the bench's floor) and by the
compiled recursion, the compiled closed-chain solve alone and as the plant calls it, an RK4
step as one compiled call, one plant step, one controller step, the regressor's products by
the controller's recursion and by Pinocchio's regressor; then the controller inside the loop
(its first call in each period) against the same call repeated at once (warm caches). Run
it alone on the machine:

    .venv/bin/python tools/hot_path_probe.py
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from coopadapt.kernels.kkt_factors import (
    chain_closure,
    chain_factor,
    chain_resolve,
    chain_solve,
    robots_regular,
)
from coopadapt.kernels.regressor_products import recursive_torques_and_rates, torques_and_rates
from coopadapt.kernels.rigid_body import pass_kinematics
from coopadapt.model.robot import polarised_regressor_terms
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario


def _us(fn, n: int = 2000) -> float:
    """Median over 9 rounds of the mean wall time of ``n`` calls, in microseconds."""
    for _ in range(200):
        fn()
    rounds = []
    for _ in range(9):
        start = time.perf_counter()
        for _ in range(n):
            fn()
        rounds.append((time.perf_counter() - start) / n * 1e6)
    return float(np.median(rounds))


def main() -> None:
    """Print the figures."""
    built = build(load_scenario(DEFAULT_SCENARIO).with_updates({"simulation.duration": 2.0}))
    built.warm_up()
    plant, state, controller = built.plant, built.initial_state, built.controller
    chain, q, v = plant._chain, state.q, state.qdot
    tau = plant.holding_torques(state, np.zeros(12))
    model, data = chain._model, chain._data

    def plant_pass():  # what Pinocchio would do at each state, were the recursions not there
        pin.crba(model, data, q, pin.Convention.WORLD)
        pin.nonLinearEffects(model, data, q, v)

    stacked, cdata = controller._stacked, controller._data
    half = np.full(q.size, 0.1)

    def controller_calls():  # the controller's kinematics, as Pinocchio's calls
        pin.computeJointJacobiansTimeVariation(stacked.model, cdata, q, v)
        for frame in stacked.grasp_frame_ids:
            pin.updateFramePlacement(stacked.model, cdata, frame)

    kinematics, arrays, _ = controller._step_args  # the compiled call's (kernels/control_step)
    kinematics_args = (kinematics[0], kinematics[1], q, v, *arrays, kinematics[4])
    floor_plant, floor_controller = _us(plant_pass), _us(controller_calls)
    terms = _us(lambda: chain._terms(q, v))
    compiled_kinematics = _us(lambda: pass_kinematics(*kinematics_args))
    print(f"a state's terms: Pinocchio's crba and nonLinearEffects {floor_plant:.1f} us, the "
          f"plant's compiled recursions {terms:.1f} us; the controller's kinematics: "
          f"Pinocchio's calls {floor_controller:.1f} us, the compiled recursion "
          f"{compiled_kinematics:.1f} us")  # fmt: skip
    chain._terms(q, v)
    args = (chain._index, chain._constants, v, *chain._state_terms)
    out = np.empty(chain.out_size)
    factor = _us(lambda: chain_factor(*args) and robots_regular(*args[:2], chain._work))
    inner_factor = _us(lambda: chain_factor(*args))  # an inner stage's: no A4 test
    resolve = _us(lambda: chain_resolve(chain._index, chain._work, tau, chain._no_wrench, out))
    print(
        f"closed-chain solve: the state's factors {factor:.1f} us ({inner_factor:.1f} us "
        f"without the A4 test, as RK4's inner stages), a torque's substitutions {resolve:.1f} us"
    )

    def unfactored():
        chain._factored = False
        chain.solve(q, v, tau, None, False, False)

    print(f"closed-chain solve at a state whose terms are shared: {_us(unfactored):.1f} us")
    chain._terms(q, v)
    fresh = _us(lambda: chain_solve(*args, tau, chain._no_wrench, out, True))
    check = _us(
        lambda: chain_closure(chain._index, chain._constants, v, chain._joint_jacobians,
                              chain._state_terms[3], chain._grasp_to_load, chain._grasps)
    )  # fmt: skip
    scratch = plant._rk4
    # each call leaves the end state's terms, so the next one makes the pass and the factors
    # at its start again: in a run the step before and the sensors' sample make those
    whole = _us(lambda: chain.rk4_step(q, v, tau, None, 2e-3, scratch))
    print(f"one solve at a new state (chain_solve) {fresh:.1f} us, the grasp check's kernel "
          f"(chain_closure) {check:.1f} us; an RK4 step, the terms and factors at its start, "
          f"its stages, the end state's terms and grasp check: {whole:.1f} us")  # fmt: skip
    step = _us(lambda: plant.step(state, tau, 2e-3), 500)
    print(f"plant step: {step:.1f} us")
    meas = built.sensors.measure(state, tau)
    isolated = _us(lambda: controller.compute(meas, built.estimates), 1000)
    print(f"controller step, the same sample repeated: {isolated:.1f} us")
    # the regressor's products of one sample: the controller's recursion, and the two
    # regressor passes and their products that it replaces (any signals: the cost is the same)
    signals = np.random.default_rng(0).normal(size=max(s.stop for s in controller._layout.values()))
    robots, weight = built.estimates.robot_parameters, 1.0
    pin.computeJointJacobiansTimeVariation(stacked.model, cdata, q, v)
    recursion = _us(
        lambda: recursive_torques_and_rates(*controller._recursion_args, robots, weight, signals,
                                            *controller._torque_constants)
    )  # fmt: skip

    def by_regressor():
        plus, minus = polarised_regressor_terms(
            stacked.model, stacked.weightless, cdata, q, half, half, half
        )
        torques_and_rates(plus, minus, robots, weight, signals, *controller._torque_constants)

    print(
        f"the regressor's products Y_r Phat_r and Y_r^T s_r: by the recursion {recursion:.1f} "
        f"us, by Pinocchio's two regressor passes and their products {_us(by_regressor):.1f} us"
    )
    first, again = [], []
    compute = controller.compute

    def twice(meas, estimates):
        start = time.perf_counter()
        out = compute(meas, estimates)
        middle = time.perf_counter()
        compute(meas, estimates)
        first.append(middle - start)
        again.append(time.perf_counter() - middle)
        return out

    object.__setattr__(controller, "compute", twice)
    built.run()
    print(
        f"controller in the loop: first call p50 {np.median(first) * 1e6:.1f} us, "
        f"the same call again at once p50 {np.median(again) * 1e6:.1f} us"
    )


if __name__ == "__main__":
    main()
