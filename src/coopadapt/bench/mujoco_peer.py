"""The MuJoCo peer: MuJoCo simulating the same closed chain, robots welded to a free load.

:func:`welded_chain` builds the MuJoCo model of a :class:`CooperativeSystem` holding a
:class:`RigidLoad`: each robot's URDF (visuals and collisions dropped, locked joints made
fixed at their locked positions, joint damping, armature and friction zeroed as in
coopadapt's plant), placed at the robot's base; the load a free body with the load's mass,
centre of mass and inertia; one weld equality per grasp, its relative pose the grasp's
``transform_grasp_to_load``. Contacts and joint limits are off (the plant has neither).
The welds are soft: their time constant (``solref``) and impedance (``solimp``) set how far
the grasps give. :func:`set_chain_state` puts a plant state into it.

Section keys: ``mujoco_step_us`` (one 2 ms step of that model, the default Euler
integrator: a peer for speed, not for accuracy; the accuracy comparison is
:mod:`coopadapt.bench.work_precision`), the median of repeated rounds with its spread.
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from coopadapt.bench.stats import median_spread, time_calls
from coopadapt.bench.systems import bench_load, pandas_around_load
from coopadapt.errors import ParameterError

__all__ = [
    "measure",
    "describe",
    "mujoco_step_us",
    "welded_chain",
    "set_chain_state",
    "MujocoChain",
    "INTEGRATORS",
    "STIFF_SOLIMP",
]

#: MuJoCo integrators by the names the bench uses
INTEGRATORS = ("RK4", "Euler", "implicitfast")

#: a weld impedance close to MuJoCo's ceiling (0.9999): the weld's give then comes from its
#: time constant alone (MuJoCo's default solimp 0.9 .. 0.95 lets 5 to 10 % of the constraint
#: force leak)
STIFF_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class MujocoChain:
    """A compiled MuJoCo model of the chain, its data and where the load sits in qpos/qvel."""

    model: object  # mujoco.MjModel
    data: object  # mujoco.MjData
    nv_robots: int  # the robots' joints come first in qpos and qvel, in the system's order
    load_body: int  # the load's body id


def _urdf_for_mujoco(source, out: Path) -> Path:
    """The robot's URDF without meshes, its locked joints fixed at their positions."""
    if source is None or source.chain is not None:
        raise ParameterError(
            "MuJoCo chain robot", getattr(source, "chain", None), "a whole-URDF robot"
        )
    tree = ET.parse(source.path)
    root = tree.getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    locked = dict(source.locked_joints)
    for joint in root.iter("joint"):
        name = joint.get("name")
        if name not in locked:
            continue
        value = locked[name]
        if value != 0.0:
            if joint.get("type") != "prismatic":
                raise ParameterError(f"locked joint {name}", value, "0 (or a prismatic joint)")
            origin = joint.find("origin")
            xyz = np.array([float(x) for x in origin.get("xyz", "0 0 0").split()])
            rpy = [float(x) for x in origin.get("rpy", "0 0 0").split()]
            axis = np.array([float(x) for x in joint.find("axis").get("xyz").split()])
            xyz = xyz + pin.rpy.rpyToMatrix(*rpy) @ axis * value
            origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
        joint.set("type", "fixed")
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", {"fusestatic": "false", "discardvisual": "true"})
    path = out / f"{Path(source.path).stem}_bare.urdf"
    tree.write(path)
    return path


def welded_chain(
    system,
    load,
    *,
    timestep: float,
    weld_timeconst: float,
    integrator: str = "RK4",
    solimp: tuple[float, ...] = STIFF_SOLIMP,
) -> MujocoChain:
    """The MuJoCo model of ``system`` holding ``load`` (see the module docstring).

    Parameters
    ----------
    system : CooperativeSystem
        The robots (URDF robots) and their grasps.
    load : RigidLoad
        The load's mass, centre of mass and inertia.
    timestep : float
        MuJoCo's step (s).
    weld_timeconst : float
        The welds' time constant (s), critically damped; MuJoCo raises it to 2 timesteps.
    integrator : str
        One of :data:`INTEGRATORS`.
    solimp : tuple of float
        The welds' impedance (MuJoCo's solimp).
    """
    import mujoco

    if integrator not in INTEGRATORS:
        raise ParameterError("MuJoCo integrator", integrator, f"one of {list(INTEGRATORS)}")
    spec = mujoco.MjSpec()
    spec.option.timestep = timestep
    spec.option.integrator = {
        "RK4": mujoco.mjtIntegrator.mjINT_RK4,
        "Euler": mujoco.mjtIntegrator.mjINT_EULER,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    }[integrator]
    spec.option.gravity = np.asarray(system.gravity, dtype=float)
    spec.option.disableflags = int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
        mujoco.mjtDisableBit.mjDSBL_LIMIT
    )
    spec.option.tolerance = 1e-12  # welds only: Newton's quadratic problem, solved exactly
    with tempfile.TemporaryDirectory() as tmp:
        for i, robot in enumerate(system.robots):
            arm = mujoco.MjSpec.from_file(str(_urdf_for_mujoco(robot.source, Path(tmp))))
            root = robot.base * robot.source.urdf_root_in_base
            x, y, z, w = pin.Quaternion(root.rotation).coeffs()
            frame = spec.worldbody.add_frame(pos=root.translation, quat=[w, x, y, z])
            frame.attach_body(arm.worldbody.first_body(), f"r{i}_", "")
        box = spec.worldbody.add_body(name="load")
        box.add_freejoint()
        box.explicitinertial = True
        box.mass = load.mass
        box.ipos = load.com
        inertia = load.inertia_com
        box.fullinertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2]] + [
            inertia[0, 1],
            inertia[0, 2],
            inertia[1, 2],
        ]
        for i, (robot, grasp) in enumerate(
            zip(system.robots, system.transform_grasp_to_load, strict=True)
        ):
            load_in_grasp = grasp.inverse()  # body2 (the load) in body1 (the grasp frame)
            x, y, z, w = pin.Quaternion(load_in_grasp.rotation).coeffs()
            data = np.zeros(mujoco.mjNEQDATA)  # anchor, relpose (pos, quat), torquescale
            data[3:6] = load_in_grasp.translation
            data[6:10] = (w, x, y, z)
            data[10] = 1.0  # torquescale
            spec.add_equality(
                type=mujoco.mjtEq.mjEQ_WELD,
                name1=f"r{i}_{robot.grasp_frame}",
                name2="load",
                objtype=mujoco.mjtObj.mjOBJ_BODY,
                data=data,
                solref=[weld_timeconst, 1.0],
                solimp=list(solimp),
            )
        model = spec.compile()
    model.dof_damping[:] = 0.0
    model.dof_armature[:] = 0.0
    model.dof_frictionloss[:] = 0.0
    if model.nv != system.nv + 6:
        raise ParameterError("MuJoCo chain joints", model.nv - 6, f"{system.nv} robot joints")
    return MujocoChain(model, mujoco.MjData(model), system.nv, model.body("load").id)


def set_chain_state(chain: MujocoChain, q, qdot, load_pose: pin.SE3, load_twist) -> None:
    """Put a plant state into the MuJoCo data (load twist ``[v; w]`` of the load frame, world)."""
    import mujoco

    n, data = chain.nv_robots, chain.data
    data.qpos[:n] = q
    data.qvel[:n] = qdot
    x, y, z, w = pin.Quaternion(load_pose.rotation).coeffs()
    data.qpos[n : n + 3] = load_pose.translation
    data.qpos[n + 3 : n + 7] = (w, x, y, z)
    data.qvel[n : n + 3] = load_twist[:3]  # the body origin's velocity, world axes
    data.qvel[n + 3 : n + 6] = load_pose.rotation.T @ load_twist[3:]  # body axes
    data.time = 0.0
    mujoco.mj_forward(chain.model, data)


def mujoco_step_us(n: int, rounds: int = 3) -> dict:
    """Median (and spread over ``rounds``) of one 2 ms Euler step of two Pandas and the box."""
    try:
        import mujoco
    except ImportError:
        return {"us": None, "note": "mujoco is not installed (pip install '.[test]')"}
    system, q, pose = pandas_around_load(2)
    chain = welded_chain(
        system,
        bench_load(),
        timestep=2e-3,
        weld_timeconst=4e-3,
        integrator="Euler",
        solimp=(0.9, 0.95, 0.001, 0.5, 2.0),
    )
    medians = []
    for _ in range(rounds):
        set_chain_state(chain, q, np.zeros(system.nv), pose, np.zeros(6))
        samples = time_calls(lambda _j: mujoco.mj_step(chain.model, chain.data), n)
        medians.append(float(np.median(samples) * 1e6))
    stats = median_spread(medians)
    return {
        "us": stats["median"],
        "spread": stats["spread"],
        "runs": stats["runs"],
        "note": "two Pandas and a box, soft welds (MuJoCo's default impedance), Euler, 2 ms",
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
    return [
        f"MuJoCo peer step               {mj['us']:8.1f} us  (range {100 * mj['spread']:.0f} %; "
        f"{ratio}{mj['note']})"
    ]
