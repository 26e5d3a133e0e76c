"""The default loop and the replay, compiled with Numba's defaults against other flags.

Not run by pytest. As ``tools/ab_in_process.py``: a commit's ``src/coopadapt`` (HEAD by
default) is extracted as ``coopadapt_ab`` and compiled fresh in this process with the flags
given, this tree's package with Numba's defaults (from its cache); then the default loop
(0.4 s, 201 periods) and the work-precision replay at 2 ms (0.4 s) run in turn, 20 times,
and each ratio (flags over defaults) is printed with its quartiles. Flags: ``NAME=VALUE`` for
``numba.core.config`` (``LOOP_VECTORIZE=0``, ``SLP_VECTORIZE=1``, ``OPT=2``), and
``--fastmath`` for ``fastmath={contract, reassoc, nsz, arcp, afn}`` on every kernel (not
``nnan`` or ``ninf``, which the kernels' NaN checks need), and ``--error-model=numpy`` for
``error_model="numpy"`` (a division by zero gives inf or NaN instead of raising, so no test and
no raising code a division). Flags combine. Compiling takes a minute or two.

    .venv/bin/python tools/numba_flags_ab.py LOOP_VECTORIZE=0
    .venv/bin/python tools/numba_flags_ab.py --fastmath
    .venv/bin/python tools/numba_flags_ab.py --error-model=numpy
"""

from __future__ import annotations

import importlib
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numba
import numba.core.config as config
from ab_in_process import extract, periods_us  # tools/, beside this file

import coopadapt.bench.work_precision as here_replay
import coopadapt.scenario as here

FASTMATH = {"contract", "reassoc", "nsz", "arcp", "afn"}
#: the flags that are options of every kernel's ``njit``: (option, value)
NJIT_OPTIONS = {
    "--fastmath": ("fastmath", FASTMATH),
    "--error-model=numpy": ("error_model", "numpy"),
}
DURATION = 0.4  # s


def _apply(flags: list[str]) -> None:
    """Set the flags before the extracted package's kernels are compiled."""
    for flag in flags:
        if flag in NJIT_OPTIONS:
            njit, (key, value) = numba.njit, NJIT_OPTIONS[flag]

            def with_option(*args, _njit=njit, _key=key, _value=value, **kwargs):
                kwargs.setdefault(_key, _value)
                return _njit(*args, **kwargs)

            numba.njit = with_option  # the modules import it when extracted below
            continue
        name, value = flag.split("=")
        setattr(config, name, config._OptLevel(int(value)) if name == "OPT" else int(value))


def _ratio(values: list[float]) -> str:
    low, median, high = statistics.quantiles(values, n=4)
    return f"{median:.3f} (quartiles {low:.3f}-{high:.3f})"


def main(commit: str, flags: list[str]) -> None:
    """Print the loop's and the replay's ratios."""
    with tempfile.TemporaryDirectory() as folder:
        extract(commit, Path(folder))
        sys.path.insert(0, folder)
        built = [here.build(here.load_scenario(here.DEFAULT_SCENARIO).with_updates(
            {"simulation.duration": DURATION}))]  # fmt: skip
        built[0].warm_up()
        cases = [here_replay.default_replay(DURATION)]
        here_replay.plant_replay(cases[0], 1)  # its kernels compiled, or loaded, as they are
        _apply(flags)
        there = importlib.import_module("coopadapt_ab.scenario")
        there_replay = importlib.import_module("coopadapt_ab.bench.work_precision")
        built.append(there.build(there.load_scenario(there.DEFAULT_SCENARIO).with_updates(
            {"simulation.duration": DURATION})))  # fmt: skip
        built[1].warm_up()
        cases.append(there_replay.default_replay(DURATION))
        modules = (here_replay, there_replay)
        periods = round(DURATION * 500) + 1
        loop, replay = [], []
        for r in range(20):
            order = (0, 1) if r % 2 == 0 else (1, 0)
            period, step = {}, {}
            for i in order:
                period[i] = periods_us(built[i], periods)
                start = time.perf_counter()
                modules[i].plant_replay(cases[i], 1)
                step[i] = time.perf_counter() - start
            loop.append(period[1] / period[0])
            replay.append(step[1] / step[0])
    print(
        f"{' '.join(flags)} over Numba's defaults: the loop {_ratio(loop)}, "
        f"the replay {_ratio(replay)}"
    )


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args:
        sys.exit(__doc__)
    commit = next((a[len("--commit=") :] for a in args if a.startswith("--commit=")), "HEAD")
    main(commit, [a for a in args if not a.startswith("--commit=")])
