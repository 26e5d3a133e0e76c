"""The simpler drawing used where no OpenGL renderer works: matplotlib, clearly labelled.

Each robot is its chain of joint origins (base link to grasp) as thick lines, the load its
outline, the paths and forces, with equal axes; the title of every frame says
"simplified drawing (no OpenGL renderer)", and the legend strip is the renderer's.
"""

from __future__ import annotations

import itertools

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure  # not pyplot: no global backend, no open figure

from coopadapt.viz.scene import ACTUAL_COLOUR, DESIRED_COLOUR, LOAD_COLOUR, RunScene

__all__ = ["FallbackRenderer", "FALLBACK_NOTE"]

FALLBACK_NOTE = "simplified drawing (no OpenGL renderer)"


def _load_outline(scene: RunScene, k: int) -> list[np.ndarray]:
    """The load's edges at sample k as world polylines."""
    pose = scene.load_pose(k)
    shape = scene.load
    if shape.kind == "box":
        h = shape.size
        corners = np.array(list(itertools.product(*[(-a, a) for a in h])))
        edges = [
            (a, b)
            for a, b in itertools.combinations(range(8), 2)
            if np.count_nonzero(corners[a] != corners[b]) == 1
        ]
        lines = [np.array([corners[a], corners[b]]) for a, b in edges]
    else:
        radius, half = shape.size
        angle = np.linspace(0.0, 2.0 * np.pi, 33)
        lines = []
        for side in (-half, half):
            ring = np.zeros((angle.size, 3))
            others = [a for a in range(3) if a != shape.axis]
            ring[:, others[0]], ring[:, others[1]] = radius * np.cos(angle), radius * np.sin(angle)
            ring[:, shape.axis] = side
            lines.append(ring)
    return [(pose.rotation @ line.T).T + pose.translation for line in lines]


class FallbackRenderer:
    """Draws frames of a :class:`RunScene` with matplotlib (same interface as MuJoCo's)."""

    backend = "matplotlib"

    def __init__(self, scene: RunScene, width: int, height: int, forces: bool = False):
        self.scene = scene
        self.forces = forces
        dpi = 100
        self.fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        FigureCanvasAgg(self.fig)  # draws into memory, whatever pyplot's backend is
        planar = scene.planar
        self.ax = (
            self.fig.add_subplot(111) if planar else self.fig.add_subplot(111, projection="3d")
        )
        self.lo, self.hi = scene.bounds()
        self._scale = scene.force_scale(0.15)

    def frame(self, k: int) -> np.ndarray:
        """The picture of sample k, (height, width, 3) uint8."""
        scene, ax = self.scene, self.ax
        ax.cla()
        dims = 2 if scene.planar else 3

        def plot(points, *args, **kw):
            ax.plot(*[points[:, d] for d in range(dims)], *args, **kw)

        for i, colour in enumerate(scene.colours):
            points, _ = scene.robot_links(k, i)
            base = [p.placement.translation for p in scene.parts[i] if p.joint == 0]
            if base:  # a URDF robot: start at its base link, not at its first joint
                points = np.vstack([base[0], points])
            plot(points, "-o", color=colour, lw=4, ms=4, label=scene.names[i])
        for line in _load_outline(scene, k):
            plot(line, color=LOAD_COLOUR, lw=2)
        plot(scene.x_des[:, :3], "--", color=DESIRED_COLOUR, lw=1, label="desired load path")
        plot(scene.x[: k + 1, :3], color=ACTUAL_COLOUR, lw=1, label="actual load path")
        if self.forces and self._scale > 0.0:
            for p, f in zip(scene.grasp_points(k), scene.internal_force[k], strict=True):
                plot(np.array([p, p + self._scale * f]), color="m", lw=2)
        ax.set_xlim(self.lo[0], self.hi[0])
        ax.set_ylim(self.lo[1], self.hi[1])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        if scene.planar:
            ax.set_aspect("equal")
        else:
            ax.set_zlim(self.lo[2], self.hi[2])
            ax.set_zlabel("z (m)")
            ax.set_box_aspect(self.hi - self.lo)
        ax.set_title(FALLBACK_NOTE, fontsize=9, color="firebrick")  # the legend is added below
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[:, :, :3].copy()

    def close(self) -> None:
        """Let the figure go (it belongs to no pyplot window)."""
        self.fig.clear()
