"""``Plant.replay`` steps a torque sequence in one compiled call and gives, bit for bit, the
states that ``Plant.advance`` gives period by period: its steps, torque limits, grasp
projections and failures."""

from __future__ import annotations

import numpy as np
import pytest

from coopadapt.errors import DivergenceError, ShapeError
from coopadapt.plant import Plant, PlantState
from coopadapt.plant.faults import PlantFaults
from systems import box_load, two_pandas, two_planar_arms

PERIOD = 2e-3  # s
NONE = PlantFaults()


def _case(arms: str, amplitude: float = 3.0):
    """A system, its start and 100 periods of torques: the start's holding torques plus
    sinusoids of ``amplitude`` (N m), so that it moves and its grasps drift."""
    system, q, pose = two_pandas() if arms == "pandas" else two_planar_arms(4)
    start = Plant(system, box_load()).initial_state(pose, q)
    hold = Plant(system, box_load()).holding_torques(start, np.zeros(system.task.dim * 2))
    t = PERIOD * np.arange(100)[:, None]
    torques = hold + amplitude * np.sin(9.0 * t + np.arange(system.nv))  # (100, n), N m
    return system, start, torques


def _counting_projections(plant: Plant) -> list[int]:
    calls = [0]
    project = plant._projector.project

    def counted(q, qdot):
        calls[0] += 1
        return project(q, qdot)

    plant._projector.project = counted
    return calls


@pytest.mark.parametrize(
    ("arms", "divisions", "faults"),
    [
        pytest.param("pandas-mild", 1, NONE, id="pandas-one-step-a-period-few-projections"),
        pytest.param("pandas", 1, NONE, id="pandas-one-step-a-period"),
        pytest.param("pandas", 3, NONE, id="pandas-three-steps-a-period"),
        pytest.param("planar", 2, NONE, id="planar-arms"),
        pytest.param("pandas", 1, PlantFaults(torque_limits=np.full(14, 5.0),
                                              external_wrench=np.array([0, 0, -3.0, 0, 0.2, 0])),
                     id="torque-limits-and-a-constant-wrench"),  # fmt: skip
        pytest.param("pandas", 1, PlantFaults(viscous_friction=0.5), id="friction-by-advance"),
        pytest.param("pandas", 1, None, id="no-projection"),
        pytest.param("pandas", 1, PlantFaults(external_wrench=np.array([0, 0, -3.0, 0, 0, 0]),
                                              external_frequency=4.0),
                     id="varying-wrench-by-advance"),  # fmt: skip
    ],
)  # fmt: skip
def test_replay_gives_the_states_of_advance_bit_for_bit(arms, divisions, faults):
    system, start, torques = _case(arms.split("-")[0], 0.03 if arms == "pandas-mild" else 3.0)
    project = faults is not None  # None: the plant without its grasp projection
    faults = NONE if faults is None else faults
    replaying = Plant(system, box_load(), step=PERIOD / divisions, faults=faults, project=project)
    advancing = Plant(system, box_load(), step=PERIOD / divisions, faults=faults, project=project)
    projections = _counting_projections(replaying)
    states = replaying.replay(start, torques, PERIOD)
    expected = [start]
    for tau in torques:
        expected.append(advancing.advance(expected[-1], tau, PERIOD))
    assert len(states) == len(expected) == 101
    for got, want in zip(states, expected, strict=True):
        assert got.t == want.t
        assert np.array_equal(got.q, want.q)
        assert np.array_equal(got.qdot, want.qdot)
    assert replaying.grasp_residual(states[-1]) == advancing.grasp_residual(expected[-1])
    assert np.abs(states[-1].q - start.q).max() > 0.005  # it moved (0.011 rad, the least)
    if arms == "pandas-mild":  # measured 10 of 100 steps: compiled runs between hand-offs
        assert 3 <= projections[0] <= 50
    elif arms == "pandas" and faults is NONE and divisions == 1:  # measured: every step
        assert projections[0] == (100 if project else 0)


def test_replay_reports_a_divergence_as_advance_does():
    system, start, torques = _case("planar")
    broken = PlantState(0.0, start.q, np.full(system.nv, 1e200))
    errors = []
    for run in ("replay", "advance"):
        plant = Plant(system, box_load(), step=PERIOD / 2)
        with pytest.raises(DivergenceError) as err:
            if run == "replay":
                plant.replay(broken, torques, PERIOD)
            else:
                plant.advance(broken, torques[0], PERIOD)
        errors.append(str(err.value))
    assert errors[0] == errors[1]
    assert "at t = 0.001 s" in errors[0]


def test_replay_rejects_a_torque_sequence_of_the_wrong_shape():
    system, start, torques = _case("planar")
    plant = Plant(system, box_load())
    with pytest.raises(ShapeError, match=r"torque sequence must have shape \(N, 8\)"):
        plant.replay(start, torques[:, :-1], PERIOD)
