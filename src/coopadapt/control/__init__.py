"""What the controller knows: measurements, kinematics and its own estimates."""

from coopadapt.control.adaptive import (
    VARIANTS,
    AdaptiveController,
    ControllerState,
    ControlOutput,
    Gains,
    InternalState,
)
from coopadapt.control.composite import Composite, CompositeController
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
    "Composite",
    "CompositeController",
    "ControlOutput",
    "ControllerState",
    "CostSum",
    "Gains",
    "InternalState",
    "JointLimitCost",
    "ManipulabilityCost",
    "QuadraticCost",
    "Robust",
    "Weighting",
]
