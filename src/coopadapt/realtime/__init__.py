"""The fixed-rate loop: the controller at 1 kHz against a robot in another process.

* :mod:`coopadapt.realtime.interface`: :class:`RobotInterface`, what a robot (the simulated
  one, or a real arm's driver) gives the runner and takes from it;
* :mod:`coopadapt.realtime.shm`: the shared-memory block and its seqlocked exchanges;
* :mod:`coopadapt.realtime.plant_process`: the simulated robot's process (the exact plant);
* :mod:`coopadapt.realtime.simulated`: :class:`SimulatedRobot`, the interface over the block;
* :mod:`coopadapt.realtime.scheduling`: deadlines, CPU pinning, the paused collector;
* :mod:`coopadapt.realtime.runner`: :func:`run_fixed_rate` and its :class:`LoopReport`;
* :mod:`coopadapt.realtime.session`: :func:`run_simulated`, a scenario's whole session.

docs/realtime.md describes the interface, the layout, the timing model and the figures.
"""

from coopadapt.realtime.interface import RobotInfo, RobotInterface, RobotLinkError, Sample
from coopadapt.realtime.runner import LoopReport, run_fixed_rate
from coopadapt.realtime.session import at_rate, run_simulated
from coopadapt.realtime.shm import Layout, SharedBlock
from coopadapt.realtime.simulated import SimulatedRobot

__all__ = [
    "RobotInfo",
    "RobotInterface",
    "RobotLinkError",
    "Sample",
    "Layout",
    "SharedBlock",
    "SimulatedRobot",
    "LoopReport",
    "run_fixed_rate",
    "at_rate",
    "run_simulated",
]
