"""The scenario's bodies: the robots (placement, chain, model keys) and the load (inertia, shape).

A body is physical (:func:`_check_inertia`): a custom inertia symmetric, positive definite,
obeying the triangle inequality; the centre of mass inside the body.
"""

from __future__ import annotations

import inspect
from typing import Annotated, Literal

import numpy as np
import pinocchio as pin
from pydantic import (
    Field,
    field_validator,
    model_validator,
)

from coopadapt.errors import shown
from coopadapt.model.library import BUILTIN_ROBOTS, planar_robot
from coopadapt.model.load import RigidLoad
from coopadapt.scenario.fields import (
    LIMIT,
    KeyedValueError,
    NonNegative,
    Positive,
    StrictTable,
    Vec3,
    check_name,
)
from coopadapt.spatial import se3

__all__ = ["Placement", "ChainSpec", "RobotSpec", "InertiaSpec", "LoadSpec", "LoadChange"]


class Placement(StrictTable):
    """A pose: position (m) and roll-pitch-yaw (rad)."""

    position: Vec3 = Field([0.0, 0.0, 0.0], description="position x, y, z [m]")
    rpy: Vec3 = Field([0.0, 0.0, 0.0], description="roll, pitch, yaw about fixed x, y, z [rad]")

    def se3(self) -> pin.SE3:
        """As a Pinocchio placement."""
        return se3(self.position, rpy=self.rpy)


class ChainSpec(StrictTable):
    """The arm inside a bigger URDF: the joints from frame ``root`` to frame ``tip`` move."""

    root: str = Field(description="frame the arm hangs from; the base places it in the world")
    tip: str = Field(description="frame at the end of the arm; the default grasp frame")


class RobotSpec(StrictTable):
    """One arm: model, base, grasp and the controller's initial parameter error."""

    model: str = Field(
        description="built-in name, path to a .urdf (relative to the scenario file), or "
        "erd:<path> inside example-robot-data's robots folder"
    )
    name: str | None = Field(None, description="the robot's name; default: robot<i>")
    base: Placement = Field(
        Placement(),
        description="world placement of the robot's root link (with a chain: of its root frame)",
    )
    chain: ChainSpec | None = Field(None, description="URDF only: the arm's root and tip frames")
    grasp_frame: str | None = Field(
        None,
        description="the frame that holds the load; default: the built-in's, the chain's tip, "
        "or the arm's tool frame",
    )
    grasp_offset: Placement = Field(
        Placement(), description="the grasp point and axes in the grasp frame"
    )
    grasp_on_load: Placement | None = Field(
        None, description="grasp frame in the load frame; default: where it is at the start"
    )
    initial_guess: list[float] | None = Field(
        None,
        description="joint positions to start from, one per joint; default: a "
        "well-conditioned start within the limits that reaches the load "
        "(coopadapt.model.start) [rad, m]",
    )
    locked_joints: list[str] | dict[str, float] | None = Field(
        None,
        description="URDF only: joints to lock, at zero, or a table of positions; default: "
        "the gripper's joints [rad, m]",
    )
    lengths: list[Positive] | None = Field(
        None, description="planar only: the link lengths, one per joint [m]"
    )
    masses: list[Positive] | None = Field(
        None, description="planar or ppp only: the link masses, one per link [kg]"
    )
    parameter_error: Annotated[float, Field(ge=0.0, lt=1.0)] = Field(
        0.3,
        description="largest relative error of the controller's initial robot parameters "
        "(seeded by the robot's index) [fraction]",
    )

    @field_validator("model")
    @classmethod
    def _known_model(cls, value: str) -> str:
        if value not in BUILTIN_ROBOTS and not value.endswith(".urdf"):
            raise ValueError(f"a built-in robot ({', '.join(BUILTIN_ROBOTS)}) or a .urdf path")
        return value

    @model_validator(mode="after")
    def _own_keys(self):
        check_name(self.name, "name")
        check_name(self.grasp_frame, "grasp_frame")
        for i, value in enumerate(self.initial_guess or ()):
            if abs(value) > LIMIT:
                raise KeyedValueError(
                    f"initial_guess[{i}]",
                    f"expected a number of magnitude at most {LIMIT:.0e}, found {shown(value)}",
                )
        model = self.model
        if self.locked_joints and model in BUILTIN_ROBOTS:
            raise KeyedValueError(
                "locked_joints",
                f"only a robot loaded from a .urdf takes locked_joints; the built-in {model!r} "
                "locks its own joints (see coopadapt robots): remove the key",
            )
        if self.lengths is not None and not self.lengths:
            raise KeyedValueError("lengths", "expected a non-empty list of link lengths (m)")
        if self.lengths is not None and model != "planar":
            raise KeyedValueError(
                "lengths", f"only a 'planar' robot takes link lengths, not {shown(model)}"
            )
        if self.masses is not None:
            if model not in ("planar", "ppp"):
                raise KeyedValueError(
                    "masses",
                    f"only a 'planar' or 'ppp' robot takes link masses, not {shown(model)}",
                )
            links = 3 if model == "ppp" else len(self.lengths or _PLANAR_LENGTHS)  # non-empty
            if len(self.masses) != links:
                raise KeyedValueError(
                    "masses",
                    f"expected {links} link masses, one per joint, found {len(self.masses)}",
                )
        return self


_PLANAR_LENGTHS = inspect.signature(planar_robot).parameters["lengths"].default


class InertiaSpec(StrictTable):
    """A rigid body: a box, a cylinder or explicit inertia (kg, m, kg m^2)."""

    shape: Literal["box", "cylinder", "custom"] = Field(
        "box", description="a uniform box, a uniform cylinder, or a custom inertia"
    )
    mass: Positive = Field(description="mass [kg]")
    size: Annotated[list[Positive], Field(min_length=3, max_length=3)] | None = Field(
        None, description="box only: side lengths along x, y, z [m]"
    )
    radius: Positive | None = Field(None, description="cylinder only: radius [m]")
    length: Positive | None = Field(None, description="cylinder only: length along its axis [m]")
    axis: Literal["x", "y", "z"] = Field("z", description="cylinder only: its axis")
    com: Vec3 = Field(
        [0.0, 0.0, 0.0], description="centre of mass in the load frame (inside the body) [m]"
    )
    inertia: Annotated[list[Vec3], Field(min_length=3, max_length=3)] | None = Field(
        None,
        description="custom only: 3x3 inertia about the centre of mass, load-frame axes [kg m^2]",
    )

    @model_validator(mode="after")
    def _physical(self):
        needs = {"box": ("size",), "cylinder": ("radius", "length"), "custom": ("inertia",)}
        for key in needs[self.shape]:
            if getattr(self, key) is None:
                raise KeyedValueError(key, f"a {self.shape} needs '{key}'")
        for key in ("size", "radius", "length", "inertia"):
            if key not in needs[self.shape] and getattr(self, key) is not None:
                raise KeyedValueError(
                    key, f"a {self.shape} takes no '{key}'; it needs {', '.join(needs[self.shape])}"
                )
        com = np.array(self.com)
        if self.shape == "box":
            inside = bool(np.all(np.abs(com) <= 0.5 * np.array(self.size) * (1 + 1e-9)))
            body = f"the box of size {shown(self.size)} m centred on the load frame"
        elif self.shape == "cylinder":
            along = "xyz".index(self.axis)
            radial = float(np.linalg.norm(np.delete(com, along)))
            inside = abs(com[along]) <= 0.5 * self.length * (1 + 1e-9) and radial <= (
                self.radius * (1 + 1e-9)
            )
            body = "the cylinder centred on the load frame"
        else:
            inertia = _check_inertia(np.array(self.inertia))
            reach = 2.0 * np.sqrt(1.5 * np.trace(inertia) / self.mass)
            inside = float(np.linalg.norm(com)) <= reach
            body = (
                f"{reach:.3g} m of the load frame origin (the diagonal of the uniform box of this "
                "mass and inertia)"
            )
        if not inside:
            raise KeyedValueError(
                "com", f"the centre of mass must lie within {body}, found {shown(self.com)}"
            )
        return self

    def rigid_load(self) -> RigidLoad:
        """As a :class:`RigidLoad`."""
        if self.shape == "box":
            return RigidLoad.box(self.mass, self.size, com=self.com)
        if self.shape == "cylinder":
            return RigidLoad.cylinder(self.mass, self.radius, self.length, self.axis, self.com)
        return RigidLoad(self.mass, np.array(self.com), np.array(self.inertia))


def _check_inertia(inertia: np.ndarray) -> np.ndarray:
    """A custom inertia (kg m^2, about the centre of mass) that a rigid body can have."""
    scale = float(np.abs(inertia).max())
    if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-9 * scale):
        raise KeyedValueError("inertia", f"expected a symmetric matrix, found {shown(inertia)}")
    moments = np.linalg.eigvalsh(inertia)  # principal moments, ascending
    if not moments[0] > 0.0:
        raise KeyedValueError(
            "inertia",
            f"expected a positive definite matrix; its principal moments are {shown(moments)}",
        )
    if moments[0] + moments[1] < moments[2] * (1 - 1e-9):
        raise KeyedValueError(
            "inertia",
            "the principal moments must obey the triangle inequality (I1 + I2 >= I3), found "
            f"{shown(moments)}; no rigid body has such an inertia",
        )
    return inertia


class LoadSpec(InertiaSpec):
    """The true load, its start pose and the controller's initial estimate."""

    pose: Placement | None = Field(
        None,
        description="the load frame's start pose in the world; default: midpoint of the grasps",
    )
    estimate: InertiaSpec | None = Field(
        None, description="the controller's initial guess of the load; default: the truth"
    )
    change: LoadChange | None = Field(None, description="a payload change during the run")


class LoadChange(StrictTable):
    """A payload that changes at a given time (s): new mass (kg), same geometry."""

    time: NonNegative = Field(description="when the mass changes [s]")
    mass: Positive = Field(description="the new mass [kg]")
