"""The exception hierarchy: one root, subclasses that carry the offending values.

Every error coopadapt raises on purpose derives from :class:`CoopAdaptError`, so a caller
(and the command line) can catch them all in one place. Each message is one line, says what
was wrong and names the fix; the offending values are kept as attributes for programs.
Values echoed into a message go through :func:`shown`: numbers written plainly (``2.0``, not
``np.float64(2.0)``), strings quoted with their newlines escaped, and at most
:data:`SHOWN_LIMIT` characters of any one value, so a message stays one short line whatever
the input was.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

__all__ = [
    "SHOWN_LIMIT",
    "shown",
    "CoopAdaptError",
    "ModelError",
    "UnknownRobotError",
    "UrdfNotFoundError",
    "UnknownFrameError",
    "MissingInertiaError",
    "ShapeError",
    "as_vector",
    "ParameterError",
    "LockedJointError",
    "KinematicsError",
    "UnreachablePoseError",
    "SingularJacobianError",
    "SimulationError",
    "DivergenceError",
    "NonFiniteError",
    "QPError",
]


SHOWN_LIMIT = 80  # characters of one echoed value


def _plain(value):
    """Numpy scalars and arrays as Python numbers and lists (recursively)."""
    if hasattr(value, "tolist") and not isinstance(value, str | bytes):
        return value.tolist()  # numpy scalar or array
    if isinstance(value, list | tuple):
        return type(value)(_plain(v) for v in value)
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _text(value) -> str:
    if hasattr(value, "isoformat") and not isinstance(value, str | bytes | int | float):
        return value.isoformat()  # a TOML date or time
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # shortest round trip: 2.0, 0.1, nan, inf, 1e+308
    if isinstance(value, tuple):
        return "(" + ", ".join(_text(v) for v in value) + (",)" if len(value) == 1 else ")")
    if isinstance(value, list):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_text(v)}" for k, v in value.items()) + "}"
    return repr(value)


def shown(value: object, limit: int = SHOWN_LIMIT) -> str:
    """``value`` as a message shows it: plain numbers, quoted strings, at most ``limit`` chars.

    Booleans read as in TOML (``true``); a longer text is cut with ``...`` and, for a
    string, its length.
    """
    value = _plain(value)
    if isinstance(value, str) and len(value) > limit:
        return f"{value[: max(limit - 30, 10)]!r}... ({len(value)} characters)"
    text = _text(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _listing(names: Iterable[str], limit: int = 40) -> str:
    """Join names for a message, eliding past ``limit`` of them."""
    names = list(names)
    text = ", ".join(shown(str(n)) for n in names[:limit])
    if len(names) > limit:
        text += f", ... ({len(names) - limit} more)"
    return text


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
            f"unknown robot {shown(name)}; built-in robots are {_listing(self.available)}, "
            "or give the path of a URDF file"
        )

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


class UrdfNotFoundError(ModelError, FileNotFoundError):
    """A URDF path that does not name an existing file."""

    def __init__(self, path: str):
        self.path = str(path)
        super().__init__(
            f"URDF file {shown(self.path, 160)} does not exist; check the path (a scenario's "
            "relative paths are taken from its folder, erd:PATH from example-robot-data's "
            "robots folder) or use a built-in robot name"
        )

    def __str__(self) -> str:
        return str(self.args[0])


class UnknownFrameError(ModelError, KeyError):
    """A frame (or joint) name that the robot model does not have."""

    def __init__(self, frame: str, robot: str, available: Sequence[str], kind: str = "frame"):
        self.frame = frame
        self.robot = robot
        self.kind = kind
        self.available = tuple(available)
        super().__init__(
            f"robot {shown(robot)} has no {kind} {shown(frame)}; its {kind}s are "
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
            f"link {shown(link)} (moved by joint {shown(joint)}) in {shown(path, 160)} has no "
            "inertia; add an <inertial> element with a positive mass to it, or lock the joint"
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
        super().__init__(f"{name} must be {requirement}, got {shown(value)}")


class LockedJointError(ParameterError):
    """A locked joint's position that the joint cannot take (``joint``: its URDF name)."""

    def __init__(self, joint: str, robot: str, value: object, requirement: str):
        self.joint = joint
        self.robot = robot
        super().__init__(f"locked position of joint {joint!r} of {robot!r}", value, requirement)


class KinematicsError(CoopAdaptError):
    """A kinematic requirement of the paper (A2 reachability, A4 full rank) fails."""


class UnreachablePoseError(KinematicsError):
    """Inverse kinematics cannot close a grasp: the pose is out of reach (assumption A2)."""

    def __init__(self, robot: str, residual: float, tolerance: float):
        self.robot = robot
        self.residual = float(residual)
        self.tolerance = float(tolerance)
        super().__init__(
            f"robot {shown(robot)} cannot reach its grasp pose (residual {self.residual:.3g} > "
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
            f"robot {shown(robot)} is at a singular configuration (smallest singular value of its "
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
    """The state became non-finite or left its physical bounds.

    ``crossed`` holds the diagnosis of the gains: one message per sampled-loop stability
    limit the run's gains crossed (:func:`coopadapt.analysis.gain_limits.check_gains`),
    each naming the gain, its limit and the fix. The first one is the message's advice;
    with none, the message says that no gain was beyond its limit.
    """

    def __init__(self, time: float, what: str, crossed: Sequence[str] = ()):
        self.time = float(time)
        self.what = what
        self.crossed = tuple(crossed)
        if self.crossed:
            more = len(self.crossed) - 1
            advice = self.crossed[0] + (f" (and {more} more limit(s) crossed)" if more else "")
        else:
            advice = (
                "no gain was beyond its sampled-loop limit at the start (docs/gains.md); "
                "lower the gains or raise simulation.control_rate, and check the faults"
            )
        super().__init__(f"simulation diverged at t = {self.time:.4g} s: {what}; {advice}")


class NonFiniteError(SimulationError):
    """A computation met non-finite numbers (the plant turns it into a DivergenceError)."""


class QPError(SimulationError):
    """The task-space QP controller's problem has no solution at a sample (or none found)."""

    def __init__(self, time: float, status: str, iterations: int):
        self.time = float(time)
        self.status = status
        self.iterations = int(iterations)
        if "INFEASIBLE" in status:
            why = (
                "no motion of the load keeps every torque within its limits; raise the torque "
                "limits (faults.torque_limit_scale) or slow the trajectory"
            )
        else:
            why = (
                f"ProxQP stopped after {self.iterations} iterations; raise "
                "controller.qp.max_iterations or controller.qp.tolerance"
            )
        super().__init__(f"the task-space QP failed at t = {self.time:.4g} s ({status}): {why}")
