"""The sampled-loop gain limits: predicted (coopadapt.analysis.gain_limits) against measured.

Each row bisects one gain (or the control rate) on real runs of a shipped scenario until the
run's outcome changes, and prints the predicted limit beside the measured interval. The
velocity-loop and K_f rows look for a divergence within 1 s; the adaptation row for the
onset of growth (exact parameters at a held pose, a 1 mm step: the peak |s_r| after 10 ms
over the step's own; past the onset the real loop grows some 200-fold and then settles
again, so it seldom diverges). Prints a markdown table (docs/gains.md).

Run from the repository root (about 2 min):

    .venv/bin/python docs/experiments/gain_limits_table.py
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from coopadapt.analysis.gain_limits import ADAPTATION_KEY, adaptation_growth, gain_limits
from coopadapt.scenario import build, load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def _scenario(name, **keys):
    """A shipped scenario with dotted keys (``controller__k_r``) set."""
    updates = {key.replace("__", "."): value for key, value in keys.items()}
    return load_scenario(SCENARIOS / f"{name}.toml").with_updates(updates)


def _built(name, **keys):
    return build(_scenario(name, **keys))


def _limit(name, key, **keys):
    return next(g for g in gain_limits(_built(name, **keys)) if g.key == key)


def _diverges(name, **keys) -> bool:
    keys.setdefault("simulation__duration", 1.0)
    return _built(name, **keys).run(record_lyapunov=False).failure is not None


def _bisect(unstable, lo, hi, steps=7, geometric=False):
    """The interval where ``unstable`` turns True (lo stable, hi unstable, checked)."""
    assert not unstable(lo) and unstable(hi), (lo, hi)
    for _ in range(steps):
        mid = math.sqrt(lo * hi) if geometric else 0.5 * (lo + hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    return lo, hi


def main() -> None:
    """Bisect each row and print the table."""
    rows = []

    def row(what, predicted, interval, note=""):
        lo, hi = interval
        mid = 0.5 * (lo + hi)
        rows.append((what, predicted, lo, hi, mid / predicted, note))
        print(f"{what}: predicted {predicted:.4g}, measured {lo:.4g} to {hi:.4g}", flush=True)

    start = time.time()
    for name, label in (("planar_4r", "two planar 4R arms"), ("default", "two Pandas")):
        for key in ("k_r", "k_o"):
            pred = _limit(name, f"controller.{key}").limit
            found = _bisect(lambda v, n=name, k=key: _diverges(n, **{f"controller__{k}": v}),
                            0.8 * pred, 1.25 * pred)  # fmt: skip
            row(f"{label} (`{name}`), {key} at 500 Hz", pred, found)
    pred = _limit("three_arms_plate", "controller.k_r").limit
    row("Panda, xArm7, Baxter (`three_arms_plate`), k_r at 500 Hz", pred,
        _bisect(lambda v: _diverges("three_arms_plate", controller__k_r=v), 0.8 * pred,
                1.25 * pred))  # fmt: skip
    pred = _limit("faults/delay", "controller.k_r").limit
    row("planar arms, one period of delay (`faults/delay`), k_r", pred,
        _bisect(lambda v: _diverges("faults/delay", controller__k_r=v), 0.8 * pred,
                1.25 * pred), "bound 1, not 2")  # fmt: skip
    pred = _limit("planar_4r", "controller.k_r", controller__k_r=15.0).rate_needed
    row("`planar_4r` with k_r = 15: smallest control rate (Hz)", pred,
        _bisect(lambda r: _diverges("planar_4r", controller__k_r=15.0,
                                        simulation__control_rate=float(round(r))),
                1.25 * pred, 0.8 * pred, steps=6)[::-1],
        "the rate is bisected downwards")  # fmt: skip
    pred = _limit("two_ur5", "controller.k_o", controller__k_o=50.0).rate_needed
    row("two UR5s with k_o = 50 on every row: smallest control rate (Hz)", pred,
        _bisect(lambda r: _diverges("two_ur5", controller__k_o=50.0,
                                        simulation__control_rate=float(round(r))),
                1.25 * pred, 0.8 * pred, steps=6)[::-1],
        "the rotation rows: light wrists, light load")  # fmt: skip
    base = _limit("planar_4r", ADAPTATION_KEY, controller__weighting={"kind": "constant"})
    pred = base.limit / base.value
    planar = _scenario("planar_4r")
    found = _bisect(lambda f: adaptation_growth(planar, f) > 10.0, 0.7, 1.3, geometric=True)
    row("`planar_4r`, adaptation rates scaled together (w = 1)", pred,
        (found[0] * pred, found[1] * pred), "onset of growth")  # fmt: skip
    pred = 1.0
    row("`planar_4r`, K_f (any rate)", pred,
        _bisect(lambda k: _diverges("planar_4r", controller__k_f=k), 0.8, 1.25),
        "e_f(k+1) = -K_f e_f(k) + d")  # fmt: skip
    print(f"\n({time.time() - start:.0f} s)\n")
    print("| loop and gain | predicted | measured threshold | measured / predicted | note |")
    print("|---|---|---|---|---|")
    for what, pred, lo, hi, ratio, note in rows:
        print(f"| {what} | {pred:.4g} | {lo:.4g} to {hi:.4g} | {ratio:.3f} | {note} |")


if __name__ == "__main__":
    main()
