"""The paper's Figure 1 for a run: each PPP robot's self-motion line, its minimiser q*, q(t).

For the PPP robot the kinematics are linear, ``x = b + A q`` with ``A`` (2, 3) the constant
Jacobian, so the self-motion manifold for a fixed tool position is a straight line in joint
space, ``q = q_f + s n`` with ``n`` spanning ker(A) (Figure 1 of the paper). With the
quadratic cost ``H = 1/2 |q - q_c|^2`` the minimiser on that line is the closed form
``q* = q_c + A^T (A A^T)^-1 (x_d - b - A q_c)`` (docs/findings.md). The panel draws, per robot,
the line through the final joint positions, q* and the recorded path of q.
"""

from __future__ import annotations

import numpy as np

__all__ = ["is_figure1", "figure1_panel", "minimiser", "write_figure1"]


def is_figure1(scenario) -> bool:
    """Whether every robot of the scenario is the paper's PPP robot."""
    return all(spec.model == "ppp" for spec in scenario.robots)


def _quadratic_centre(scenario, index: int, robot, q0: np.ndarray) -> np.ndarray | None:
    """q_c of robot ``index``'s quadratic cost, when that is its only cost; else None."""
    costs = scenario.controller.costs
    if len(costs) != 1 or costs[0].kind != "quadratic":
        return None
    centre = costs[0].q_c
    if centre == "initial":
        return q0
    if centre == "mid_range":
        return robot.neutral()
    return np.asarray(centre, dtype=float)


def minimiser(robot, q_final: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """q* of ``H = 1/2 |q - q_c|^2`` on the PPP robot's line through ``q_final`` (closed form)."""
    d = robot.create_data()
    a = robot.grasp_jacobian(d, q_final)  # (2, 3), constant for the PPP robot
    tip = robot.grasp_pose(d, q_final).translation[:2]
    b = tip - a @ q_final
    return centre + a.T @ np.linalg.solve(a @ a.T, tip - b - a @ centre)


def figure1_panel(ax, scenario, robots, data: dict, colours, index: int) -> None:
    """Draw Figure 1 for robot ``index`` on a 3-D axes: its line, q* and its path of q."""
    q_all = np.asarray(data["q"], dtype=float)
    start = sum(r.nv for r in robots[:index])
    robot, colour = robots[index], colours[index]
    q = q_all[:, start : start + robot.nv]
    n = np.linalg.svd(robot.grasp_jacobian(robot.create_data(), q[-1]))[2][-1]  # ker(A)
    reach = max(0.3, 1.5 * float(np.ptp(q, axis=0).max()))
    line = q[-1] + np.linspace(-reach, reach, 2)[:, None] * n
    ax.plot(*line.T, "-", color="0.4", lw=1.2, label="self-motion line at the final $x$")
    ax.plot(*q.T, color=colour, lw=2.0, label="path of $q(t)$")
    ax.scatter(*q[0], color=colour, marker="o", s=30, label="$q(0)$")
    centre = _quadratic_centre(scenario, index, robot, q[0])
    if centre is not None:
        star = minimiser(robot, q[-1], centre)
        ax.scatter(*star, color="gold", edgecolor="k", marker="*", s=220, label="minimiser $q^*$")
    points = np.vstack([line, q])
    ax.set_box_aspect(np.maximum(np.ptp(points, axis=0), 1e-3))
    ax.set_xlabel("$q_1$ (m)")
    ax.set_ylabel("$q_2$ (m)")
    ax.set_zlabel("$q_3$ (m)")
    ax.set_title(f"Figure 1, {robot.name}: joint space of a PPP robot", fontsize=10)
    ax.legend(fontsize=7, loc="upper left")


def write_figure1(path, scenario, robots, data: dict, colours) -> None:
    """Figure 1 alone (one 3-D panel a robot) as a PNG at ``path``."""
    from matplotlib.figure import Figure  # no pyplot: a notebook's backend stays as it is

    robots = list(robots)
    fig = Figure(figsize=(5.2 * len(robots), 4.6))
    for i in range(len(robots)):
        figure1_panel(
            fig.add_subplot(1, len(robots), i + 1, projection="3d"),
            scenario,
            robots,
            data,
            colours,
            i,
        )
    fig.tight_layout()
    fig.savefig(path, dpi=80)
