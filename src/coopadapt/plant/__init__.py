"""The true system: closed-chain dynamics, time integration and sensors."""

from coopadapt.plant.dynamics import (
    ClosedChainAccelerations,
    closed_chain_terms,
    forward_dynamics,
    inverse_dynamics,
)
from coopadapt.plant.plant import Plant, PlantState
from coopadapt.plant.sensors import Measurement, NoiseModel, Sensors

__all__ = [
    "ClosedChainAccelerations",
    "Measurement",
    "NoiseModel",
    "Sensors",
    "Plant",
    "PlantState",
    "closed_chain_terms",
    "forward_dynamics",
    "inverse_dynamics",
]
