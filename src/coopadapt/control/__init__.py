"""What the controller knows: measurements, kinematics and its own estimates."""

from coopadapt.control.adaptive import (
    VARIANTS,
    AdaptiveController,
    ControllerState,
    ControlOutput,
    Gains,
)
from coopadapt.control.redundancy import (
    CostSum,
    JointLimitCost,
    ManipulabilityCost,
    QuadraticCost,
)
from coopadapt.control.robust import Robust
from coopadapt.control.weighting import Weighting

__all__ = [
    "VARIANTS",
    "AdaptiveController",
    "ControlOutput",
    "ControllerState",
    "CostSum",
    "Gains",
    "JointLimitCost",
    "ManipulabilityCost",
    "QuadraticCost",
    "Robust",
    "Weighting",
]
