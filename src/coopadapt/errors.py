"""The exception hierarchy: one root, subclasses that carry the offending values.

Every error coopadapt raises on purpose derives from :class:`CoopAdaptError`, so a caller
(and the command line) can catch them all in one place. Each message is one line, says what
was wrong and names the fix; the offending values are kept as attributes for programs.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

__all__ = [
    "CoopAdaptError",
    "ModelError",
    "UnknownRobotError",
    "UrdfNotFoundError",
    "UnknownFrameError",
    "MissingInertiaError",
    "ShapeError",
    "as_vector",
    "ParameterError",
    "KinematicsError",
    "UnreachablePoseError",
    "SingularJacobianError",
    "SimulationError",
    "DivergenceError",
    "NonFiniteError",
]


def _listing(names: Iterable[str], limit: int = 40) -> str:
    """Join names for a message, eliding past ``limit`` of them."""
    names = list(names)
    shown = ", ".join(repr(n) for n in names[:limit])
    if len(names) > limit:
        shown += f", ... ({len(names) - limit} more)"
    return shown


class CoopAdaptError(Exception):
    """Root of every error raised by coopadapt."""


class ModelError(CoopAdaptError):
    """A robot, load or grasp model cannot be built as asked."""


class UnknownRobotError(ModelError, KeyError):
    """A built-in robot name that does not exist."""

    def __init__(self, name: str, available: Sequence[str]):
        self.name = name
        self.available = tuple(available)
        super().__init__(
            f"unknown robot {name!r}; built-in robots are {_listing(self.available)}, "
            "or give the path of a URDF file"
        )

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


class UrdfNotFoundError(ModelError, FileNotFoundError):
    """A URDF path that does not name an existing file."""

    def __init__(self, path: str):
        self.path = str(path)
        super().__init__(
            f"URDF file {self.path!r} does not exist; check the path (a scenario's relative "
            "paths are taken from its folder, erd:PATH from example-robot-data's robots "
            "folder) or use a built-in robot name"
        )

    def __str__(self) -> str:
        return str(self.args[0])


class UnknownFrameError(ModelError, KeyError):
    """A frame (or joint) name that the robot model does not have."""

    def __init__(self, frame: str, robot: str, available: Sequence[str], kind: str = "frame"):
        self.frame = frame
        self.robot = robot
        self.available = tuple(available)
        super().__init__(
            f"robot {robot!r} has no {kind} {frame!r}; its {kind}s are "
            f"{_listing(self.available, limit=12)}"
        )

    def __str__(self) -> str:
        return str(self.args[0])


class MissingInertiaError(ModelError):
    """A moving link of a URDF without mass or inertia: its dynamics would be singular."""

    def __init__(self, link: str, joint: str, path: str):
        self.link = link
        self.joint = joint
        self.path = path
        super().__init__(
            f"link {link!r} (moved by joint {joint!r}) in {path!r} has no inertia; add an "
            "<inertial> element with a positive mass to it, or lock the joint"
        )


class ShapeError(CoopAdaptError, ValueError):
    """An array of the wrong shape."""

    def __init__(self, name: str, expected: tuple | str, got: tuple):
        self.name = name
        self.expected = expected
        self.got = tuple(got)
        super().__init__(f"{name} must have shape {expected}, got {self.got}")


def as_vector(name: str, value, size: int):
    """``value`` as a float vector of length ``size``, or a :class:`ShapeError` naming it."""
    import numpy as np

    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ShapeError(name, (size,), arr.shape)
    return arr


class ParameterError(CoopAdaptError, ValueError):
    """A physical or numerical parameter outside its valid range."""

    def __init__(self, name: str, value: object, requirement: str):
        self.name = name
        self.value = value
        self.requirement = requirement
        super().__init__(f"{name} must be {requirement}, got {value!r}")


class KinematicsError(CoopAdaptError):
    """A kinematic requirement of the paper (A2 reachability, A4 full rank) fails."""


class UnreachablePoseError(KinematicsError):
    """Inverse kinematics cannot close a grasp: the pose is out of reach (assumption A2)."""

    def __init__(self, robot: str, residual: float, tolerance: float):
        self.robot = robot
        self.residual = float(residual)
        self.tolerance = float(tolerance)
        super().__init__(
            f"robot {robot!r} cannot reach its grasp pose (residual {self.residual:.3g} > "
            f"{self.tolerance:.1g} after inverse kinematics); move the load's start pose or the "
            "robot's base closer, or give a better initial guess"
        )


class SingularJacobianError(KinematicsError):
    """The grasp Jacobian loses rank (assumption A4)."""

    def __init__(self, robot: str, sigma_min: float, threshold: float):
        self.robot = robot
        self.sigma_min = float(sigma_min)
        self.threshold = float(threshold)
        super().__init__(
            f"robot {robot!r} is at a singular configuration (smallest singular value of its "
            f"grasp Jacobian {self.sigma_min:.3g} < {self.threshold:.1g}); choose a start pose "
            "or initial guess away from the singularity"
        )

    @classmethod
    def worst_of(cls, names, jacobians, threshold: float) -> SingularJacobianError:
        """The error for the robot whose Jacobian has the smallest singular value."""
        import numpy as np

        sigmas = [float(np.linalg.svd(j, compute_uv=False).min()) for j in jacobians]
        worst = int(np.argmin(sigmas))
        return cls(names[worst], sigmas[worst], threshold)


class SimulationError(CoopAdaptError):
    """A simulation cannot go on."""


class DivergenceError(SimulationError):
    """The state became non-finite or left its physical bounds."""

    def __init__(self, time: float, what: str):
        self.time = float(time)
        self.what = what
        super().__init__(
            f"simulation diverged at t = {self.time:.4g} s: {what}; lower the gains or the "
            "time step, or use a capped weighting"
        )


class NonFiniteError(SimulationError):
    """A computation met non-finite numbers (the plant turns it into a DivergenceError)."""
