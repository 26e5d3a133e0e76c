"""The MuJoCo peer: MuJoCo stepping the same two-Panda chain closed by weld constraints.

``mujoco_step_us`` (soft welds, so not a replacement for the plant: a peer for speed) and
``plant_over_mujoco``, when MuJoCo is installed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from coopadapt.bench.stats import time_calls
from coopadapt.bench.systems import PANDA_Q0
from coopadapt.model.library import robot_data_path

__all__ = ["measure", "describe", "mujoco_step_us"]


def mujoco_step_us(n: int) -> dict:
    """MuJoCo stepping two Pandas welded to a free box (the same geometry), or why not."""
    try:
        import mujoco
    except ImportError:
        return {"us": None, "note": "mujoco is not installed (pip install '.[test]')"}
    import tempfile
    import xml.etree.ElementTree as ET

    tree = ET.parse(robot_data_path() / "panda_description/urdf/panda.urdf")
    for link in tree.getroot().iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "panda.urdf"
        tree.write(path)
        spec = mujoco.MjSpec()
        spec.option.timestep = 2e-3
        for i, (y, yaw) in enumerate(((-0.55, np.pi / 2), (0.55, -np.pi / 2))):
            arm = mujoco.MjSpec.from_file(str(path))
            frame = spec.worldbody.add_frame(
                pos=[0.0, y, 0.0], quat=[np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
            )
            frame.attach_body(arm.body("panda_link0"), f"r{i}_", "")
        box = spec.worldbody.add_body(name="box", pos=[0.0, 0.0, 0.44])
        box.add_freejoint()
        box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.075, 0.116, 0.05], mass=2.5)
        for i in range(2):
            spec.add_equality(
                type=mujoco.mjtEq.mjEQ_WELD,
                name1=f"r{i}_panda_hand",
                name2="box",
                objtype=mujoco.mjtObj.mjOBJ_BODY,
            )
        model = spec.compile()
    data = mujoco.MjData(model)
    q0 = np.r_[PANDA_Q0, 0.0, 0.0]
    for i in range(2):
        data.qpos[9 * i : 9 * i + 9] = q0
    mujoco.mj_forward(model, data)
    samples = time_calls(lambda: mujoco.mj_step(model, data), n)
    return {
        "us": float(np.median(samples) * 1e6),
        "note": "two Pandas (fingers free) and a box, weld equality constraints, 2 ms step",
    }


def measure(quick: bool = False) -> dict:
    """The MuJoCo peer's step time, as a dict."""
    return {"mujoco_step_us": mujoco_step_us(300 if quick else 3000)}


def describe(result: dict) -> list[str]:
    """The peer's line (its ratio to the plant when the step figures ran too)."""
    mj = result["mujoco_step_us"]
    if not mj["us"]:
        return [f"MuJoCo peer step               n/a ({mj['note']})"]
    ratio = ""
    if "plant_step_us" in result:
        ratio = f"plant / MuJoCo = {result['plant_step_us']['p50'] / mj['us']:.1f}; "
    return [f"MuJoCo peer step               {mj['us']:8.1f} us  ({ratio}{mj['note']})"]
