"""The machine a bench ran on: library versions, the CPU, the Python build, a speed probe.

Bench figures from two hosts differ by more than a round of work on the code: the same
commit ran the default loop at 15.7x real time on the project's VM on 2026-12-15 and at
9.7x on 2026-12-22, on another host (docs/performance.md, "Hosts"), while MuJoCo's step
took 9 us on both. So the bench records what tells one host from another, and one figure
that measures the host alone:

* ``cpu_model``, ``cpu_family``, ``cpu_model_number``, ``cpu_mhz``, ``cpus`` (the cores this
  process may run on), from ``/proc/cpuinfo`` (None where there is none);
* ``python_build``: whether the interpreter was built with profile-guided optimisation and
  link-time optimisation (``--enable-optimizations``, ``--with-lto`` in its configure
  arguments; None where the build does not say);
* ``python_probe_us``: a fixed pure-Python workload (float arithmetic and function calls,
  no library code), the median of its rounds with their spread: the interpreter's speed on
  this host, which bounds the Python between the compiled calls of a control period.

Section key: ``machine`` (the versions of Python, Pinocchio, NumPy, Numba and MuJoCo, and
the keys above).
"""

from __future__ import annotations

import os
import sys
import sysconfig
import time
from importlib import import_module

from coopadapt.bench.stats import median_spread

__all__ = ["parse_cpuinfo", "python_build", "python_probe", "measure", "describe"]

#: the probe's rounds and its loop length (about 0.2 ms a round on the project's machine)
PROBE_ROUNDS = 21
PROBE_ITERATIONS = 2000


def parse_cpuinfo(text: str) -> dict[str, str | int | float | None]:
    """The first processor's model name, family, model number and clock of /proc/cpuinfo text."""
    fields: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            if fields:
                break  # the first processor's block has ended
            continue
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())

    def number(key: str, kind):
        try:
            return kind(fields[key])
        except (KeyError, ValueError):
            return None

    return {
        "cpu_model": fields.get("model name"),
        "cpu_family": number("cpu family", int),
        "cpu_model_number": number("model", int),
        "cpu_mhz": number("cpu MHz", float),
    }


def python_build(config_args: str | None) -> dict[str, bool | None]:
    """Whether a configure line enabled PGO and LTO (None for both without a configure line)."""
    if config_args is None:
        return {"pgo": None, "lto": None}
    return {"pgo": "--enable-optimizations" in config_args, "lto": "--with-lto" in config_args}


def _probe_workload(n: int) -> float:
    """The probe's work: a loop of float arithmetic and calls, as the hot path's Python is."""

    def axpy(a: float, x: float, y: float) -> float:
        return a * x + y

    total = 0.0
    for i in range(n):
        total = axpy(0.5, total, float(i)) * 0.999
    return total


def python_probe(rounds: int = PROBE_ROUNDS, iterations: int = PROBE_ITERATIONS) -> dict:
    """The probe's wall time (us a round): median of ``rounds``, with its spread."""
    _probe_workload(iterations)  # warm
    walls = []
    for _ in range(rounds):
        start = time.perf_counter()
        _probe_workload(iterations)
        walls.append((time.perf_counter() - start) * 1e6)
    return median_spread(walls)


def _version(module: str) -> str | None:
    """A module's ``__version__``, or None if it is not installed (MuJoCo is optional)."""
    try:
        return import_module(module).__version__
    except ImportError:
        return None


def _cpuinfo() -> dict:
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            return parse_cpuinfo(f.read())
    except OSError:
        return parse_cpuinfo("")


def measure(quick: bool = False) -> dict:
    """The ``machine`` section (the probe runs fewer rounds in ``--quick``)."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "machine": {
            "python": sys.version.split()[0],
            "pinocchio": _version("pinocchio"),
            "numpy": _version("numpy"),
            "numba": _version("numba"),
            "mujoco": _version("mujoco"),
            **_cpuinfo(),
            "cpus": cpus,
            "python_build": python_build(sysconfig.get_config_var("CONFIG_ARGS")),
            "python_probe_us": python_probe(5 if quick else PROBE_ROUNDS),
        }
    }


def describe(result: dict) -> list[str]:
    """One line: the CPU, the Python build and the probe."""
    m = result.get("machine", {})
    if "python_probe_us" not in m:
        return []
    build = m["python_build"]
    flags = "unknown" if build["pgo"] is None else (
        "+".join(name for name in ("pgo", "lto") if build[name]) or "no pgo/lto"
    )  # fmt: skip
    clock = "" if m["cpu_mhz"] is None else f" at {m['cpu_mhz']:.0f} MHz"
    probe = m["python_probe_us"]
    return [
        f"machine                        {m['cpu_model'] or 'unknown CPU'}{clock}, "
        f"{m['cpus']} cores; Python {m['python']} ({flags}); "
        f"Python probe {probe['median']:.0f} us (range {100 * probe['spread']:.0f} %)"
    ]
