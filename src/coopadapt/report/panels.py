"""The report's panels, one function each: ``panel(ax, run)`` with ``run`` a :class:`RunData`.

Axes are honest: relative errors start at zero and end a little above the largest value
drawn, so a 0.1 % drift on a 30 % error stays a flat line; quantities that span decades
(tracking error, ``||P_J grad H||``) are on log axes. :func:`draw_panels` draws any of them
into a figure or axes the caller gives (``Result.plot``); ``report.png`` lays them out on a
page (:mod:`coopadapt.report.page`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "PANELS",
    "RunData",
    "run_data",
    "draw_panels",
    "load_path_panel",
    "tracking_error_panel",
    "internal_force_panel",
    "estimates_panel",
    "lyapunov_panel",
    "redundancy_panel",
    "torque_panel",
]

_TINY = 1e-14  # floor of log axes


@dataclass(frozen=True)
class RunData:
    """What the panels read: the run's arrays and the robots' names, sizes and colours."""

    data: dict
    names: list[str]
    n_i: list[int]
    colours: list
    limits: np.ndarray | None  # torque limits (n,), None when off

    @property
    def t(self) -> np.ndarray:
        """Sample times (s)."""
        return np.asarray(self.data["t"], dtype=float)

    def slices(self) -> list[slice]:
        """Each robot's columns in the joint arrays."""
        edges = np.cumsum([0] + list(self.n_i))
        return [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]

    def per_grasp(self, name: str) -> np.ndarray:
        """A wrench dataset as (N, k, 6)."""
        return np.asarray(self.data[name], dtype=float).reshape(len(self.t), len(self.n_i), 6)


def run_data(data, limits: np.ndarray | None = None) -> RunData:
    """The :class:`RunData` of a run's datasets (a mapping with ``"attrs"``, as the file's)."""
    from coopadapt.viz.scene import ROBOT_COLOURS

    attrs = data.get("attrs", {}) or {}
    n_i = [int(n) for n in attrs.get("n_i", [np.asarray(data["q"]).shape[1]])]
    names = [str(n) for n in attrs.get("robot_names", [f"robot {i}" for i in range(len(n_i))])]
    colours = [ROBOT_COLOURS[i % len(ROBOT_COLOURS)] for i in range(len(n_i))]
    return RunData(data, names, n_i, colours, limits)


def _finish(ax, title: str, ylabel: str, legend: bool = True, log: bool = False) -> None:
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("$t$ (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both" if log else "major", alpha=0.3)
    if legend:
        ax.legend(fontsize=7, loc="best")


def _log_floor(ax, curves: list[np.ndarray]) -> None:
    """Start a log axis at the smallest value after the first sample (often exactly 0)."""
    later = np.concatenate([np.asarray(c)[1:] for c in curves])
    later = later[np.isfinite(later) & (later > 0.0)]
    if later.size:
        ax.set_ylim(bottom=max(float(later.min()), float(later.max()) * 1e-9) / 2.0)


def _honest_ylim(ax, curves: list[np.ndarray], floor: float) -> None:
    """From zero to 10 % above the largest finite value, never less than ``floor``.

    A diverged run's last values may be inf or near the float limit: the axis ends at the
    largest finite value drawn (matplotlib refuses an infinite limit).
    """
    finite = [np.asarray(c, dtype=float) for c in curves]
    finite = [c[np.isfinite(c)] for c in finite]
    peak = max([float(c.max()) for c in finite if c.size] + [floor])
    ax.set_ylim(0.0, min(1.1 * peak, np.finfo(float).max))


def load_path_panel(ax, run: RunData) -> None:
    """The load frame's position: desired (dashed) and actual (solid), per axis."""
    x, x_des = np.asarray(run.data["x"]), np.asarray(run.data["x_des"])
    for j, (axis, colour) in enumerate(
        zip("xyz", ("tab:blue", "tab:orange", "tab:green"), strict=True)
    ):
        if np.ptp(x_des[:, j]) < 1e-12 and np.ptp(x[:, j]) < 1e-6:
            continue  # a coordinate that never moves (the planar z)
        ax.plot(run.t, x[:, j], color=colour, lw=1.4, label=f"${axis}$ actual")
        ax.plot(run.t, x_des[:, j], "--", color="k", lw=0.8, alpha=0.7)
    ax.plot([], [], "--", color="k", lw=0.8, label="desired")
    _finish(ax, "load position: desired and actual", "position (m)")


def tracking_error_panel(ax, run: RunData) -> None:
    """Position and orientation parts of the task error e (log)."""
    e = np.asarray(run.data["e"], dtype=float)
    m = e.shape[1]
    lin = np.linalg.norm(e[:, : min(3, m) if m == 6 else 2], axis=1)
    ax.semilogy(run.t, np.maximum(lin, _TINY), label=r"$\|e_p\|$ position (m)")
    curves = [lin]
    if m in (3, 6):
        ang = np.linalg.norm(e[:, 3:] if m == 6 else e[:, 2:], axis=1)
        ax.semilogy(run.t, np.maximum(ang, _TINY), label=r"$\|e_\theta\|$ orientation (rad)")
        curves.append(ang)
    _log_floor(ax, curves)
    _finish(ax, "load tracking error $e = x - x_d$", "error (m, rad)", log=True)


def internal_force_panel(ax, run: RunData) -> None:
    """Each grasp's internal force against its target, and the error ``||F_Id - F_I||``."""
    f_i, f_d = run.per_grasp("F_I"), run.per_grasp("F_I_des")
    curves = []
    for i, (name, colour) in enumerate(zip(run.names, run.colours, strict=True)):
        actual = np.linalg.norm(f_i[:, i, :3], axis=1)
        target = np.linalg.norm(f_d[:, i, :3], axis=1)
        ax.plot(run.t, actual, color=colour, lw=1.2, label=rf"$\|f_{{I}}\|$ {name}")
        ax.plot(run.t, target, "--", color=colour, lw=1.0, label=rf"target $\|f_{{Id}}\|$ {name}")
        curves += [actual, target]
    error = np.linalg.norm(np.asarray(run.data["F_I_des"]) - np.asarray(run.data["F_I"]), axis=1)
    ax.plot(run.t, error, color="k", lw=1.0, label=r"error $\|F_{Id} - F_I\|$")
    _honest_ylim(ax, curves + [error], 1.0)
    _finish(ax, "internal force at each grasp and its target", "force (N)")


def _relative(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """``|estimate - truth| / |truth|`` row by row (norms over the last axis)."""
    scale = np.maximum(np.linalg.norm(truth, axis=-1), 1e-12)
    return np.linalg.norm(estimate - truth, axis=-1) / scale


def estimates_panel(ax, run: RunData) -> None:
    """Relative errors (%) of the load mass, the load inertia and each robot's parameters."""
    p_hat, p_true = np.asarray(run.data["P_o_hat"]), np.asarray(run.data["P_o_true"])
    curves = {
        r"load mass $|\hat m - m| / m$": _relative(p_hat[:, :1], p_true[:, :1]),
        r"load inertia $\|\hat I - I\| / \|I\|$": _relative(p_hat[:, 4:], p_true[:, 4:]),
    }
    pr_hat, pr_true = np.asarray(run.data["P_r_hat"]), np.asarray(run.data["P_r_true"])
    start = 0
    for name, n in zip(run.names, run.n_i, strict=True):
        block = slice(start, start + 10 * n)
        start += 10 * n
        key = rf"{name} $\|\hat P_r - P_r\| / \|P_r\|$"
        curves[key] = _relative(pr_hat[:, block], pr_true[block][None, :])
    styles = ["-", "--"] + ["-."] * len(run.names)
    colours = ["tab:orange", "tab:brown"] + list(run.colours)
    for (label, values), style, colour in zip(curves.items(), styles, colours, strict=True):
        ax.plot(run.t, 100.0 * values, style, color=colour, lw=1.3, label=label)
    _honest_ylim(ax, [100.0 * v for v in curves.values()], 1.0)
    _finish(ax, "parameter estimates: relative error", "relative error (%)")


def lyapunov_panel(ax, run: RunData) -> None:
    """V(t), V plus the dissipated energy (constant when Theorem 1's balance holds), V(0)."""
    if "V" not in run.data:
        ax.set_axis_off()
        return
    v = np.asarray(run.data["V"], dtype=float)
    ax.plot(run.t, v, label="$V(t)$")
    ax.plot(run.t, run.data["V_balance"], "--", label=r"$V(t) + \int_0^t \rho^T K \rho\, d\tau$")
    ax.axhline(float(v[0]), color="k", lw=0.8, label="$V(0)$")
    _honest_ylim(ax, [v, np.asarray(run.data["V_balance"])], 1e-9)
    _finish(ax, "Lyapunov function and its balance (Theorem 1)", "$V$ (J)")


def redundancy_panel(ax, run: RunData) -> None:
    """``||P_J grad H_i||`` per robot (log), which Prop. 5 drives to zero."""
    ng = np.asarray(run.data["null_grad"], dtype=float)
    for i, (name, colour) in enumerate(zip(run.names, run.colours, strict=True)):
        ax.semilogy(run.t, np.maximum(ng[:, i], _TINY), color=colour, label=name)
    _log_floor(ax, list(ng.T))
    _finish(ax, r"redundancy: $\|P_J \nabla H_i\|$ (Prop. 5)", r"$\|P_J \nabla H_i\|$", log=True)


def torque_panel(ax, run: RunData, index: int) -> None:
    """Robot ``index``'s joint torques; with limits, the limits and the applied torques."""
    s = run.slices()[index]
    tau = np.asarray(run.data["tau"], dtype=float)[:, s]
    colours = [f"C{j}" for j in range(tau.shape[1])]
    for j in range(tau.shape[1]):
        ax.plot(run.t, tau[:, j], color=colours[j], lw=0.9, label=f"joint {j + 1}")
    if run.limits is not None:
        applied = np.asarray(run.data["tau_applied"], dtype=float)[:, s]
        for j in range(tau.shape[1]):
            ax.plot(run.t, applied[:, j], ":", color=colours[j], lw=1.4)
            for sign in (1.0, -1.0):
                ax.axhline(sign * run.limits[s][j], color=colours[j], lw=0.7, ls="--", alpha=0.8)
        ax.plot([], [], ":", color="k", label="applied")
        ax.plot([], [], "--", color="k", lw=0.7, label="limits")
        peak = max(float(np.abs(tau).max()), float(run.limits[s].max()))
        ax.set_ylim(-1.15 * peak, 1.15 * peak)
    ax.legend(fontsize=6, ncol=2, loc="upper right")
    _finish(ax, f"joint torques: {run.names[index]}", r"$\tau$ (N m, N)", legend=False)


#: the panels by name, in the report's order (``torque:<i>``: robot i's joint torques)
PANELS = {
    "load_path": load_path_panel,
    "tracking_error": tracking_error_panel,
    "internal_force": internal_force_panel,
    "estimates": estimates_panel,
    "lyapunov": lyapunov_panel,
    "redundancy": redundancy_panel,
}


def _panel(name: str, run: RunData):
    if name in PANELS:
        return PANELS[name]
    robot = name.removeprefix("torque:")
    if robot != name and robot.isdigit() and int(robot) < len(run.names):
        return lambda ax, run: torque_panel(ax, run, int(robot))
    choices = list(PANELS) + [f"torque:{i}" for i in range(len(run.names))]
    raise ValueError(f"unknown panel {name!r}; the panels are {', '.join(choices)}")


def draw_panels(target, run: RunData, names=None) -> list:
    """Draw panels ``names`` (default: those of :data:`PANELS`) into ``target``; the axes.

    ``target`` is None (a new pyplot figure), a matplotlib ``Figure`` (a grid of two
    columns is added to it), an ``Axes`` (one panel) or a sequence of ``Axes`` (one each).
    """
    names = list(PANELS) if names is None else [names] if isinstance(names, str) else list(names)
    draw = [_panel(name, run) for name in names]  # refuses an unknown name before drawing
    if target is None:
        import matplotlib.pyplot as plt

        target = plt.figure(figsize=(12, 2.8 * ((len(names) + 1) // 2) + 0.4))
    if hasattr(target, "add_subplot"):  # a Figure
        rows, columns = (len(names) + 1) // 2, min(2, len(names))
        axes = [target.add_subplot(rows, columns, i + 1) for i in range(len(names))]
        target.subplots_adjust(hspace=0.55, wspace=0.22)
    elif hasattr(target, "plot"):  # one Axes
        axes = [target]
    else:
        axes = list(np.ravel(np.asarray(target, dtype=object)))
    if len(axes) != len(names):
        raise ValueError(f"{len(names)} panels need {len(names)} axes, got {len(axes)}")
    for ax, panel in zip(axes, draw, strict=True):
        panel(ax, run)
    return axes
