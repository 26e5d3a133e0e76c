"""Each compiled part of the plant's step and the controller's sample, timed alone.

Not run by pytest. Every figure is the fastest of nine repeats of a compiled loop that calls
the part N times at a state of the default run (no dispatch, no Python between calls), so
it is what the arithmetic costs with warm caches; ``tools/loop_calls.py`` gives what the
same calls cost inside the loop. Prints:

* the plant: a state's terms (``pass_terms``), its factors (``chain_factor``, with and
  without the A4 test of ``robots_regular``), a torque's substitutions (``chain_resolve``),
  the grasp check (``chain_closure``), and a whole RK4 step (``rk4_step_checked``, its first stage
  factoring) in a compiled loop and through Numba's dispatcher;
* the factorisation's parts, by truncated copies of ``chain_factor`` (each returns at a
  marked line; a part's cost is the difference from the copy before);
* the controller's sample's parts, by truncated copies of ``control_step``.

    .venv/bin/python tools/kernel_parts.py
"""

from __future__ import annotations

import inspect
import time

import numpy as np
from numba import njit

import coopadapt.control.adaptive as adaptive
import coopadapt.kernels.control_step as control_step_module
import coopadapt.kernels.kkt_factors as kkt_factors
from coopadapt.kernels.inner_stages import rk4_step_checked
from coopadapt.kernels.kkt_factors import chain_closure, chain_factor, chain_resolve
from coopadapt.kernels.rigid_body import pass_terms
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario

#: the truncated copies of chain_factor: (label, the line before which each returns, what it
#: returns); its results are in arrays it was given, so nothing it computes is dropped
FACTOR_CUTS = (
    ("grasp placements, Jacobians, load state", "    wx, wy, wz = twist6[3], twist6[4]", "0.0"),
    ("the robots (no A4 test)", "    # the load's bias N xdot + G_l", "0.0"),
    ("the load's bias", "    mk = m * k\n", "0.0"),
    ("the load's coupling", "    scale = 0.0\n    for r in range(mk):\n        scale", "0.0"),
    ("S's Cholesky and the pose", None, None),
)
#: the truncated copies of control_step; each returns an entry of what it made, so that the
#: compiler cannot drop the work whose result the copy would otherwise leave unread
CONTROL_CUTS = (
    ("kinematics (pass_kinematics) and grasp placements", "    signals = control_signals(",
     "joint_placements[1, 0]"),
    ("control_signals", "    m, _, _, p = unpack_torque_constants", "signals.sum()"),
    ("the torques and rates by recursion", None, None),
)  # fmt: skip


def compiled_loop(function, names, returns=True):
    """A compiled ``loop(N, *args)`` calling ``function`` N times (``returns``: a number)."""
    call = f"f({', '.join(names)})"
    body = f"    s = 0.0\n    for _ in range(N):\n        s += {call}\n    return s\n"
    if not returns:
        body = f"    for _ in range(N):\n        {call}\n    return 0.0\n"
    namespace = {"f": function}
    exec(f"def loop(N, {', '.join(names)}):\n{body}", namespace)  # noqa: S102 (our own text)
    return njit(namespace["loop"])


def tested_factor(factors):
    """The factors with the A4 test, compiled, from a version's ``kernels.kkt_factors``.

    ``chain_factor`` then ``robots_regular`` (since 2026-12-24), or, in older versions,
    ``chain_factor`` with its flag ``test_singular`` True; the arguments are
    ``chain_factor``'s, without the flag.
    """
    if not hasattr(factors, "robots_regular"):
        factor = factors.chain_factor
        return njit(lambda i, c, v, d, h, j, p, s, a, g, w: factor(i, c, v, d, h, j, p, s, a, g,
                                                                   w, True))  # fmt: skip
    factor, regular = factors.chain_factor, factors.robots_regular
    return njit(lambda i, c, v, d, h, j, p, s, a, g, w: factor(i, c, v, d, h, j, p, s, a, g, w)
                and regular(i, c, w))  # fmt: skip


def step_arguments(plant, state, tau) -> tuple:
    """``rk4_step_checked``'s arguments at ``state``, from a plant's chain.

    Its first stage factors; ``tools/kernel_ab.py`` builds them for either version this way.
    """
    chain = plant._chain
    chain._ensure_terms(state.q, state.qdot)
    return (*chain._recursion, chain._index, chain._constants, state.q.copy(),
            state.qdot.copy(), 2e-3, tau, np.zeros(6), False, chain._grasp_to_load,
            *chain._state_terms, plant._rk4.points, plant._rk4.rates, *chain._stage_arrays,
            np.empty((2, state.q.size)), chain._check, chain._qdot)  # fmt: skip


def _us(loop, args, calls=20000) -> float:
    loop(10, *args)
    best = float("inf")
    for _ in range(9):
        start = time.perf_counter()
        loop(calls, *args)
        best = min(best, (time.perf_counter() - start) / calls * 1e6)
    return best


def truncated_copies(function, module, cuts):
    """``(label, compiled copy)`` of a kernel cut at each of ``cuts``' marks, in order."""
    source = inspect.getsource(function.py_func).replace("@njit(cache=True)\n", "")
    for label, mark, returned in cuts:
        body = source
        if mark is not None:
            body = source[: source.index(mark)] + f"    return {returned}\n"
        body = body.replace(f"def {function.__name__}(", "def truncated(")
        namespace = dict(vars(module))
        exec(body, namespace)  # noqa: S102 (the module's own source, cut)
        yield label, njit(namespace["truncated"])


def _truncated(function, module, cuts, args, calls):
    """Each truncated copy's cost, and the difference from the one before."""
    names = list(inspect.signature(function.py_func).parameters)
    previous = 0.0
    for label, copy in truncated_copies(function, module, cuts):
        loop = compiled_loop(copy, names, returns=False)
        cost = _us(loop, args, calls)
        print(f"  {label:52s} {cost:6.2f} us (+{cost - previous:.2f})")
        previous = cost


def default_run_and_sample():
    """The default scenario built and run for 0.1 s, and its last ``control_step`` arguments.

    The arguments are copies, taken as the controller made the call.
    """
    captured = []
    original = adaptive.control_step

    def capture(*args):
        captured.append([a.copy() if isinstance(a, np.ndarray) else a for a in args])
        return original(*args)

    adaptive.control_step = capture
    try:
        built = build(load_scenario(DEFAULT_SCENARIO).with_updates({"simulation.duration": 0.1}))
        built.run()
    finally:
        adaptive.control_step = original
    return built, captured[-1]


def main() -> None:
    """Print the three tables."""
    built, sample_args = default_run_and_sample()
    plant, state = built.plant, built.initial_state
    chain = plant._chain
    tau = plant.holding_torques(state, np.zeros(plant.system.task.dim * plant.system.n_robots))
    chain._ensure_terms(state.q, state.qdot)
    terms = chain._state_terms
    factor_args = (chain._index, chain._constants, state.qdot, *terms)
    print("the plant's parts, each alone in a compiled loop:")
    parts = (
        ("a state's terms (pass_terms)", pass_terms,
         (*chain._recursion, state.q, state.qdot, *terms[:6], chain._terms_work)),
        ("its factors, with the A4 test (robots_regular)", tested_factor(kkt_factors),
         factor_args),
        ("its factors, without it (an inner stage's)", chain_factor, factor_args),
        ("a torque's substitutions (chain_resolve)", chain_resolve,
         (chain._index, chain._work, tau, np.zeros(6), np.empty(chain.out_size))),
        ("the grasp check (chain_closure)", chain_closure,
         (chain._index, chain._constants, state.qdot, terms[2], terms[3], chain._grasp_to_load,
          chain._grasps)),
    )  # fmt: skip
    for label, function, args in parts:
        names = [f"a{i}" for i in range(len(args))]
        returns = function not in (pass_terms, chain_closure)  # None, a tuple
        print(f"  {label:52s} {_us(compiled_loop(function, names, returns), args):6.2f} us")
    step_args = step_arguments(plant, state, tau)
    step_names = [f"a{i}" for i in range(len(step_args))]
    step = _us(compiled_loop(rk4_step_checked, step_names, True), step_args, 2000)

    def dispatched(calls, *args):
        for _ in range(calls):
            rk4_step_checked(*args)

    by_dispatch = _us(dispatched, step_args, 2000)
    print(f"  {'an RK4 step, its first stage factoring':52s} {step:6.2f} us in a compiled "
          f"loop, {by_dispatch:.2f} us through the dispatcher")  # fmt: skip
    print("the factorisation's parts (truncated copies of chain_factor, no A4 test):")
    _truncated(chain_factor, kkt_factors, FACTOR_CUTS, factor_args, 20000)
    print("the controller's sample's parts (truncated copies of control_step):")
    _truncated(control_step_module.control_step, control_step_module, CONTROL_CUTS,
               tuple(sample_args), 5000)  # fmt: skip


if __name__ == "__main__":
    main()
