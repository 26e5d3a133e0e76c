"""What a picture of a run shows: robots, load, paths and wrenches, at each sample.

:class:`RunScene` gathers, from a scenario and a run's data, everything the renderer, the
fallback drawing and the browser viewer draw, so the three show the same scene. The robots
are rebuilt from the scenario (``scenario.toml`` of a results folder), never read from the
file's placements; the joint positions come from ``trajectory.h5``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from coopadapt.model.robot import Robot
from coopadapt.viz.robot_geometry import Part, link_segments, part_placements, urdf_parts

__all__ = ["RunScene", "LoadShape", "ROBOT_COLOURS", "frame_samples"]

# one colour a robot (from matplotlib's tab10), none close to the load's gold, the desired
# path's green or the forces' magenta
ROBOT_COLOURS = (
    (0.12, 0.47, 0.71),
    (0.84, 0.15, 0.16),
    (0.58, 0.40, 0.74),
    (0.55, 0.34, 0.29),
    (0.09, 0.75, 0.81),
    (0.50, 0.50, 0.50),
)
LOAD_COLOUR = (0.93, 0.69, 0.13)
DESIRED_COLOUR = (0.10, 0.65, 0.30)
ACTUAL_COLOUR = (0.15, 0.15, 0.15)
FORCE_COLOUR = (0.80, 0.10, 0.60)


@dataclass(frozen=True)
class LoadShape:
    """The load's body in its frame: ``kind`` "box" (half extents) or "cylinder".

    ``size`` is the box's half extents (3,), or the cylinder's (radius, half length);
    ``axis`` is the cylinder's axis in the load frame (0, 1, 2). A load given only by its
    inertia ("custom") is drawn as the uniform box of the same mass and inertia.
    """

    kind: str
    size: np.ndarray
    axis: int = 2

    @classmethod
    def of(cls, spec) -> LoadShape:
        """From a scenario's ``load`` table (:class:`coopadapt.scenario.schema.LoadSpec`)."""
        if spec.shape == "box":
            return cls("box", 0.5 * np.asarray(spec.size, dtype=float))
        if spec.shape == "cylinder":
            axis = "xyz".index(spec.axis)
            return cls("cylinder", np.array([spec.radius, 0.5 * spec.length]), axis)
        principal = np.linalg.eigvalsh(np.asarray(spec.inertia, dtype=float))
        total = principal.sum()
        edges = np.sqrt(np.maximum(6.0 * (total - 2.0 * principal) / spec.mass, 1e-6))
        return cls("box", 0.5 * edges)

    @property
    def extent(self) -> float:
        """Half the body's largest dimension (m): the scale of the scene checks."""
        return float(np.max(self.size))

    def contains(self, point_load: np.ndarray, tolerance: float) -> bool:
        """Whether a point (load frame, m) lies in the body grown by ``tolerance`` (m)."""
        p = np.asarray(point_load, dtype=float)
        if self.kind == "box":
            return bool(np.all(np.abs(p) <= self.size + tolerance))
        radial = np.linalg.norm(np.delete(p, self.axis))
        return bool(
            radial <= self.size[0] + tolerance and abs(p[self.axis]) <= self.size[1] + tolerance
        )


def frame_samples(t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices and frame times (s) of a video at ``fps`` frames per second.

    One frame every ``1/fps`` s of simulated time from the first to the last sample (so the
    frame count follows the duration), each showing the sample nearest its time.
    """
    t = np.asarray(t, dtype=float)
    count = int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    times = t[0] + np.arange(count) / fps
    index = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    earlier = np.clip(index - 1, 0, len(t) - 1)
    index = np.where(np.abs(t[earlier] - times) < np.abs(t[index] - times), earlier, index)
    return index, times


@dataclass
class RunScene:
    """Robots, load, desired and actual paths and internal forces of one run.

    Build one with :meth:`from_folder` or :meth:`from_run`.
    """

    title: str
    robots: list[Robot]
    names: list[str]
    models: list[str]  # what each robot is: a built-in name or a URDF file name
    parts: list[list[Part]]
    load: LoadShape
    planar: bool
    t: np.ndarray  # (N,) s
    q: np.ndarray  # (N, n)
    x: np.ndarray  # (N, 7) load pose, xyz + quaternion xyzw
    x_des: np.ndarray  # (N, 7)
    internal_force: np.ndarray  # (N, k, 3) force part of F_I at each grasp, world (N)
    grasp_force: np.ndarray  # (N, k, 3) force part of F_e, each robot's whole wrench (N)
    slices: list[slice]
    datas: list = field(default_factory=list)

    def __post_init__(self):
        self.datas = [r.create_data() for r in self.robots]

    @classmethod
    def from_run(cls, scenario, robots: list[Robot], data: dict) -> RunScene:
        """From a scenario, its robots (as built) and the run's data (``trajectory.h5``)."""
        robots = list(robots)
        n_i = [r.nv for r in robots]
        edges = np.cumsum([0] + n_i)
        k = len(robots)
        f_i = np.asarray(data["F_I"], dtype=float).reshape(len(data["t"]), k, 6)[:, :, :3]
        f_e = np.asarray(data["F_e"], dtype=float).reshape(len(data["t"]), k, 6)[:, :, :3]
        return cls(
            title=scenario.name,
            robots=robots,
            names=[r.name for r in robots],
            models=[Path(spec.model).name for spec in scenario.robots],
            parts=urdf_parts(robots),
            load=LoadShape.of(scenario.load),
            planar=not robots[0].task.is_full,
            t=np.asarray(data["t"], dtype=float),
            q=np.asarray(data["q"], dtype=float),
            x=np.asarray(data["x"], dtype=float),
            x_des=np.asarray(data["x_des"], dtype=float),
            internal_force=f_i,
            grasp_force=f_e,
            slices=[slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)],
        )

    @classmethod
    def from_folder(cls, folder: str | Path) -> RunScene:
        """From a results folder: ``scenario.toml`` rebuilt, ``trajectory.h5`` read."""
        from coopadapt.results import read_trajectory
        from coopadapt.scenario import build, load_scenario

        folder = Path(folder)
        scenario = load_scenario(folder / "scenario.toml")
        data = read_trajectory(folder / "trajectory.h5")
        return cls.from_run(scenario, build(scenario).system.robots, data)

    @property
    def colours(self) -> list[tuple[float, float, float]]:
        """One colour a robot, in order."""
        return [ROBOT_COLOURS[i % len(ROBOT_COLOURS)] for i in range(len(self.robots))]

    def robot_placements(self, k: int, i: int) -> list[pin.SE3]:
        """World placements of robot i's URDF parts at sample k."""
        robot, data = self.robots[i], self.datas[i]
        pin.forwardKinematics(robot.model, data, self.q[k, self.slices[i]])
        return part_placements(robot, self.parts[i], data)

    def robot_links(self, k: int, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Robot i's chain of joint origins at sample k (see :func:`link_segments`)."""
        return link_segments(self.robots[i], self.datas[i], self.q[k, self.slices[i]])

    def grasp_points(self, k: int) -> np.ndarray:
        """World positions of the grasp frames at sample k, (k, 3)."""
        out = []
        for robot, data, s in zip(self.robots, self.datas, self.slices, strict=True):
            out.append(robot.grasp_pose(data, self.q[k, s]).translation)
        return np.array(out)

    def load_pose(self, k: int, desired: bool = False) -> pin.SE3:
        """The load frame's world placement at sample k (actual, or desired)."""
        return pin.XYZQUATToSE3((self.x_des if desired else self.x)[k])

    def bounds(self, samples: int = 6) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners (m) of what is drawn, over a few samples."""
        points = [self.x[:, :3], self.x_des[:, :3]]
        for k in np.linspace(0, len(self.t) - 1, samples).astype(int):
            for i in range(len(self.robots)):
                if self.parts[i]:
                    points.append(np.array([p.translation for p in self.robot_placements(k, i)]))
                else:
                    points.append(self.robot_links(k, i)[0])
        stacked = np.concatenate(points)
        reach = self.load.extent
        return stacked.min(axis=0) - reach, stacked.max(axis=0) + reach

    def camera_heading(self) -> float:
        """Horizontal direction (deg from +x) to look at the scene from: in front of the load.

        From the robots' bases towards the load, turned by 35 deg for depth; 35 deg from +x
        when the load sits among the bases (robots all around it).
        """
        bases = np.array([r.model.jointPlacements[1].translation for r in self.robots])
        ahead = self.x[0, :2] - bases[:, :2].mean(axis=0)
        heading = np.degrees(np.arctan2(ahead[1], ahead[0])) if np.linalg.norm(ahead) > 0.05 else 0
        return float(heading + 35.0)

    def force_scale(self, length: float, whole: bool = False) -> float:
        """Metres per newton so that the largest internal (or whole) force is ``length`` long."""
        forces = self.grasp_force if whole else self.internal_force
        peak = float(np.max(np.linalg.norm(forces, axis=2), initial=0.0))
        return length / peak if peak > 1e-9 else 0.0
