"""coopadapt: adaptive control of redundant robots in cooperative manipulation.

Implements, checks and extends the controller of Zribi, Ahmad and Luo, "Adaptive control of
redundant multiple robots in cooperative motion", on an exact closed-chain simulation.

The names below are loaded on first use (``coopadapt.simulate`` imports Pinocchio, Numba
and the rest then), so that ``import coopadapt.cli`` is quick and a Ctrl-C while the
command line starts is answered by the command line itself.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_LAZY = {
    "simulate": "coopadapt.api",
    "CoopAdaptError": "coopadapt.errors",
    "BUILTIN_ROBOTS": "coopadapt.model",
    "PLANAR": "coopadapt.model",
    "PLANAR_TRANSLATION": "coopadapt.model",
    "SPATIAL": "coopadapt.model",
    "RigidLoad": "coopadapt.model",
    "Robot": "coopadapt.model",
    "TaskSpace": "coopadapt.model",
    "grasp_matrix": "coopadapt.model",
    "grasp_matrix_pinv": "coopadapt.model",
    "grasp_transform": "coopadapt.model",
    "internal_force_projector": "coopadapt.model",
    "load_robot": "coopadapt.model",
    "planar_robot": "coopadapt.model",
    "ppp_robot": "coopadapt.model",
    "Result": "coopadapt.results",
    "load_results": "coopadapt.results",
    "Scenario": "coopadapt.scenario",
    "ScenarioError": "coopadapt.scenario",
    "load_scenario": "coopadapt.scenario",
}

__all__ = sorted(_LAZY) + ["__version__"]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'coopadapt' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
