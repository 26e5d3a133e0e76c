"""The controller family: what every controller gives the loop, and the registered variants.

Every controller of coopadapt (the paper's law and its ablations, the composite law, the
object-impedance and task-space QP baselines) is one object that the loop
(:func:`coopadapt.sim.run_closed_loop`) drives the same way:

* ``compute(meas, state) -> ControlOutput``: the torque and the estimate rates for one
  sample, a pure function of the measurement and the controller's state (a controller that
  does not adapt returns zero rates; a signal it has no notion of, such as the paper's
  reference velocity ``v_r`` for a baseline, is NaN);
* ``project(state) -> ControllerState``: the state after the loop's explicit update (the
  identity unless a remedy projects the estimates);
* the attributes ``system``, ``trajectory``, ``weighting``, ``variant`` and
  ``has_lyapunov``: True where the controller has the paper's Lyapunov function (Eq. 53),
  so the loop records ``V`` and its balance; False for the baselines, whose ``V`` and
  ``V_balance`` are recorded as NaN and whose Lyapunov claims ``coopadapt verify`` calls
  not applicable.

:class:`Controller` states this as a :class:`typing.Protocol` (structural: a controller
need not inherit from it); :func:`check_controller` refuses an object that lacks a part.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

from coopadapt.errors import ParameterError

if TYPE_CHECKING:
    from coopadapt.control.adaptive import ControllerState, ControlOutput
    from coopadapt.control.weighting import Weighting
    from coopadapt.model.system import CooperativeSystem
    from coopadapt.plant.sensors import Measurement
    from coopadapt.trajectory import Trajectory

__all__ = ["Controller", "check_controller", "CONTROLLER_PARTS"]

#: what :class:`Controller` requires, in the order a message lists them
CONTROLLER_PARTS = (
    "compute",
    "project",
    "system",
    "trajectory",
    "weighting",
    "variant",
    "has_lyapunov",
)


@runtime_checkable
class Controller(Protocol):
    """A controller the closed loop can run (contract 5 of the design notes)."""

    system: CooperativeSystem
    trajectory: Trajectory
    weighting: Weighting
    variant: str
    has_lyapunov: bool

    def compute(self, meas: Measurement, state: ControllerState) -> ControlOutput:
        """The torque, the estimate rates and the recorded signals for one sample."""
        ...

    def project(self, state: ControllerState) -> ControllerState:
        """The state after the loop's explicit update step."""
        ...


def check_controller(controller: object) -> Controller:
    """``controller`` itself, or a :class:`ParameterError` naming the parts it lacks."""
    missing = [name for name in CONTROLLER_PARTS if not hasattr(controller, name)]
    if missing:
        raise ParameterError(
            "controller",
            type(controller).__name__,
            f"an object with {', '.join(CONTROLLER_PARTS)} (it lacks {', '.join(missing)})",
        )
    return controller  # type: ignore[return-value]
