"""coopadapt: adaptive control of redundant robots in cooperative manipulation.

Implements, checks and extends the controller of Zribi, Ahmad and Luo, "Adaptive control of
redundant multiple robots in cooperative motion", on an exact closed-chain simulation.
"""

from coopadapt.api import simulate
from coopadapt.errors import CoopAdaptError
from coopadapt.model import (
    BUILTIN_ROBOTS,
    PLANAR,
    PLANAR_TRANSLATION,
    SPATIAL,
    RigidLoad,
    Robot,
    TaskSpace,
    grasp_matrix,
    grasp_matrix_pinv,
    grasp_transform,
    internal_force_projector,
    load_robot,
    planar_robot,
    ppp_robot,
)
from coopadapt.results import Result
from coopadapt.scenario import Scenario, ScenarioError, load_scenario

__version__ = "0.1.0"

__all__ = [
    "BUILTIN_ROBOTS",
    "PLANAR",
    "PLANAR_TRANSLATION",
    "SPATIAL",
    "CoopAdaptError",
    "Result",
    "Scenario",
    "ScenarioError",
    "RigidLoad",
    "Robot",
    "TaskSpace",
    "grasp_matrix",
    "grasp_matrix_pinv",
    "grasp_transform",
    "internal_force_projector",
    "load_robot",
    "load_scenario",
    "planar_robot",
    "ppp_robot",
    "simulate",
    "__version__",
]
