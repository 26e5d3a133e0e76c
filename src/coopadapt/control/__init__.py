"""What the controller knows: measurements, kinematics and its own estimates.

The family (:mod:`coopadapt.control.base`): the paper's law and its ablations
(:class:`AdaptiveController`), the object-impedance baseline
(:class:`ObjectImpedanceController`) and the task-space QP baseline
(:class:`TaskSpaceQPController`), all driven the same way by the loop.
"""

from coopadapt.control.adaptive import (
    VARIANTS,
    AdaptiveController,
    ControllerState,
    ControlOutput,
    Gains,
    InternalState,
)
from coopadapt.control.base import Controller, check_controller
from coopadapt.control.composite import Composite, CompositeController
from coopadapt.control.impedance import Impedance, ObjectImpedanceController
from coopadapt.control.redundancy import (
    CostSum,
    JointLimitCost,
    ManipulabilityCost,
    QuadraticCost,
)
from coopadapt.control.robust import Robust
from coopadapt.control.task_qp import QPSettings, TaskSpaceQPController
from coopadapt.control.weighting import Weighting

#: every registered ``controller.variant``: the paper's law and its ablations, the composite
#: law, then the baselines (what ``coopadapt compare`` runs by default)
CONTROLLER_VARIANTS = (
    *AdaptiveController.VARIANTS,
    *CompositeController.LAW_VARIANTS,
    *ObjectImpedanceController.VARIANTS,
    *TaskSpaceQPController.VARIANTS,
)

__all__ = [
    "VARIANTS",
    "CONTROLLER_VARIANTS",
    "Controller",
    "check_controller",
    "AdaptiveController",
    "Composite",
    "CompositeController",
    "ObjectImpedanceController",
    "Impedance",
    "TaskSpaceQPController",
    "QPSettings",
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
