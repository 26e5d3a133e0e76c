"""What coopadapt makes of a robot model before anything runs (``coopadapt robots MODEL``).

:func:`inspect_robot` loads a built-in or a URDF exactly as a scenario would
(:func:`coopadapt.load_robot`), catches the refusal if there is one, and reports the joints
that would move (types and limits), the locked ones, the candidate grasp frames (tips
first), the masses, the degree of redundancy for the spatial and the planar task, and what
would be refused and why.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import pinocchio as pin

from coopadapt.errors import CoopAdaptError
from coopadapt.model.frames import frame_candidates
from coopadapt.model.library import BUILTIN_ROBOTS, builtin_source, load_robot
from coopadapt.model.robot import GRASP_FRAME_NAME, Robot
from coopadapt.model.system import check_redundancy
from coopadapt.model.task import PLANAR, SPATIAL
from coopadapt.model.urdf import joint_kind, read_urdf, resolve_urdf_path

__all__ = ["JointRow", "RobotReport", "inspect_robot"]

CANDIDATES_SHOWN = 12
JOINTS_SHOWN = 24


@dataclass(frozen=True)
class JointRow:
    """One joint: name, type and limits (rad or m; rad/s or m/s; N m or N)."""

    name: str
    kind: str
    lower: float
    upper: float
    velocity: float
    effort: float


@dataclass(frozen=True)
class RobotReport:
    """The inspection of one robot model (see :func:`inspect_robot`)."""

    model: str
    path: str | None
    joints: tuple[JointRow, ...]  # the moving joints, or all the URDF's if it is refused
    locked: tuple[tuple[str, float], ...]
    grasp_frame: str | None
    candidates: tuple[str, ...]
    moving_mass: float | None  # kg: the moving bodies and what they carry
    total_mass: float  # kg: every body of the model file
    refused: str | None
    chain: tuple[str, str] | None = None
    continuous: tuple[str, ...] = field(default=())

    @property
    def n_joints(self) -> int:
        """Number of joints that would move."""
        return len(self.joints)

    def redundancy(self, task_dim: int) -> int:
        """``n - m`` for a task of ``task_dim`` rows."""
        return self.n_joints - task_dim

    def lines(self) -> list[str]:
        """The report as lines of text."""
        out = [f"{self.model}" + (f"  ({self.path})" if self.path else "")]
        if self.chain is not None:
            out.append(f"  chain        {self.chain[0]} -> {self.chain[1]}")
        what = "joints in the URDF (it does not load)" if self.moving_mass is None else "moving"
        out.append(
            f"  joints       {self.n_joints} {what}, {len(self.locked)} locked"
            + (f"; grasp frame {self.grasp_frame!r}" if self.grasp_frame else "")
        )
        out.append(
            f"  {'joint':<28} {'type':<19} {'lower':>9} {'upper':>9} {'velocity':>9} {'effort':>8}"
        )
        for j in self.joints[:JOINTS_SHOWN]:
            out.append(
                f"  {j.name:<28} {j.kind:<19} {j.lower:>9.4g} {j.upper:>9.4g} "
                f"{j.velocity:>9.4g} {j.effort:>8.4g}"
            )
        if self.n_joints > JOINTS_SHOWN:
            out.append(f"  ... ({self.n_joints - JOINTS_SHOWN} more joints)")
        if self.locked:  # the ones not at zero first: those are the choices
            ordered = sorted(self.locked, key=lambda item: item[1] == 0.0)
            shown = ", ".join(f"{n} = {v:.4g}" for n, v in ordered[:8])
            more = len(ordered) - 8
            out.append(f"  locked       {shown}" + (f", ... ({more} more)" if more > 0 else ""))
        if self.continuous:
            shown = ", ".join(self.continuous[:6]) + (", ..." if len(self.continuous) > 6 else "")
            out.append(
                f"  continuous   {shown} (built as unbounded revolute joints: one angle each)"
            )
        moving = "" if self.moving_mass is None else f"{self.moving_mass:.3f} kg moving, "
        out.append(f"  mass         {moving}{self.total_mass:.3f} kg in the whole model")
        parts = []
        for task in (SPATIAL, PLANAR):
            spare = self.redundancy(task.dim)
            word = "refused" if spare < 0 else ("no self-motion" if spare == 0 else "redundant")
            parts.append(f"{task.name} task ({task.dim} rows): {spare} ({word})")
        out.append("  redundancy   " + "; ".join(parts))
        shown = ", ".join(self.candidates[:CANDIDATES_SHOWN])
        more = len(self.candidates) - CANDIDATES_SHOWN
        tail = f", ... ({more} more)" if more > 0 else ""
        out.append(f"  grasp frames {shown}{tail} (likeliest first)")
        out.append("  verdict      " + (f"refused: {self.refused}" if self.refused else "accepted"))
        return out


def _rows(model: pin.Model) -> tuple[JointRow, ...]:
    rows = []
    for j in range(1, model.njoints):
        q, v = model.idx_qs[j], model.idx_vs[j]
        rows.append(
            JointRow(
                model.names[j],
                joint_kind(model, j),
                float(model.lowerPositionLimit[q]),
                float(model.upperPositionLimit[q]),
                float(model.velocityLimit[v]),
                float(model.effortLimit[v]),
            )
        )
    return tuple(rows)


def _mass(model: pin.Model) -> float:
    return float(sum(model.inertias[j].mass for j in range(1, model.njoints)))


def inspect_robot(
    model: str,
    *,
    chain: tuple[str, str] | None = None,
    locked_joints: Sequence[str] | Mapping[str, float | None] | None = None,
    grasp_frame: str | None = None,
) -> RobotReport:
    """Load ``model`` (a built-in name, a ``.urdf`` path or ``erd:<path>``) as coopadapt would.

    Raises only when the model cannot be read at all (no such robot or file, a URDF that does
    not parse); every other refusal is reported in :attr:`RobotReport.refused`.
    """
    is_urdf = model.endswith(".urdf")
    if is_urdf:
        parsed = read_urdf(resolve_urdf_path(model))
    elif model in BUILTIN_ROBOTS and model not in ("planar", "ppp"):
        parsed = read_urdf(resolve_urdf_path(builtin_source(model)[0]))
    else:
        parsed = None
    options = {"locked_joints": locked_joints, "chain": chain} if is_urdf else {}
    robot: Robot | None = None
    refused = None
    try:
        robot = load_robot(model, grasp_frame=grasp_frame, **options)
        check_redundancy(robot)
    except CoopAdaptError as err:
        if robot is None and parsed is None:
            raise
        refused = str(err)
    if robot is None:  # show the URDF as it is
        return RobotReport(
            model,
            str(parsed.path),
            _rows(parsed.model),
            (),
            grasp_frame,
            tuple(frame_candidates(parsed.model)),
            None,
            _mass(parsed.model),
            refused,
            chain,
            parsed.continuous_joints,
        )
    source = robot.source
    continuous = () if source is None else source.continuous_joints
    candidates = [c for c in frame_candidates(robot.model) if c != GRASP_FRAME_NAME]
    total = _mass(parsed.model) if parsed is not None else _mass(robot.model)
    return RobotReport(
        model,
        None if source is None else str(source.path),
        _rows(robot.model),
        () if source is None else source.locked_joints,
        robot.grasp_frame,
        tuple(candidates),
        _mass(robot.model),
        total,
        refused,
        None if source is None else source.chain,
        tuple(j for j in robot.joint_names if j in continuous),
    )
