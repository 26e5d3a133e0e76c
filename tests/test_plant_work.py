"""The plant's faults do the work they should: the energy changes by the work of friction
and of an external wrench, computed here from their formulas (the grasps do no work)."""

from __future__ import annotations

import numpy as np
import pytest

from coopadapt.plant import Plant
from coopadapt.plant.faults import PlantFaults
from systems import box_load, two_planar_arms


@pytest.mark.parametrize(
    ("faults", "kind"),
    [
        pytest.param(PlantFaults(viscous_friction=0.4, coulomb_friction=0.3), "friction",
                     id="friction"),
        pytest.param(PlantFaults(external_wrench=np.array([2.0, -1.0, 0, 0, 0, 0.5])), "wrench",
                     id="external-wrench"),
    ],
)  # fmt: skip
def test_energy_changes_by_the_work_of_the_faults(faults, kind):
    system, q, pose = two_planar_arms(4, gravity=np.zeros(3))
    plant = Plant(system, box_load(), step=1e-3, faults=faults)
    state = plant.initial_state(pose, q, np.array([0.3, -0.2, 0.5]))
    e0, power, h = plant.energy(state), [], 1e-3
    zero = np.zeros(system.nv)
    for _ in range(400):
        qdot = state.qdot
        if kind == "friction":  # -(b qdot + c tanh(qdot / eps)) against the motion
            power.append(-qdot @ (0.4 * qdot + 0.3 * np.tanh(qdot / 0.01)))
        else:  # the wrench's power on the load's twist (about the load frame origin)
            twist = system.task.embed(plant.load_twist(state))
            power.append(twist @ faults.external_wrench)
        state = plant.advance(state, zero, h)
    qdot = state.qdot
    if kind == "friction":
        power.append(-qdot @ (0.4 * qdot + 0.3 * np.tanh(qdot / 0.01)))
    else:
        power.append(system.task.embed(plant.load_twist(state)) @ faults.external_wrench)
    work = h * (np.sum(power) - 0.5 * (power[0] + power[-1]))  # trapezoid
    change = plant.energy(state) - e0
    assert abs(work) > 0.05 * abs(e0)  # the faults matter here
    # measured 2.0e-6 (friction) and 1.0e-7 (wrench) of the work; a sign error gives 2
    assert change == pytest.approx(work, rel=1e-4)
