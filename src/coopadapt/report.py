"""Pictures of a run: ``report.png`` (one readable page) and ``animation.gif``.

The report shows the tracking error (log scale), the internal-force error, the load
estimates against the truth, V with its dissipation balance (Theorem 1), the redundancy
cost and ``||P_J grad H||`` (Prop. 5), the torques, and the verdict on each claim.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

__all__ = ["write_report", "write_animation"]


def _claims_text(summary: dict) -> str:
    lines = []
    for name, claim in summary.get("claims", {}).items():
        verdict = {True: "PASS", False: "FAIL", None: "n/a"}[claim["passed"]]
        lines.append(f"{name:13s} {verdict:4s}  {claim['detail']}")
    return "\n".join(lines)


def write_report(data: dict, summary: dict, path: Path, title: str = "") -> None:
    """Write the one-page report of a run to ``path`` (PNG)."""
    t = np.asarray(data["t"])
    fig, axes = plt.subplots(3, 2, figsize=(13, 11))
    ax = axes[0, 0]
    e = np.asarray(data["e"])
    ax.semilogy(t, np.maximum(np.linalg.norm(e, axis=1), 1e-14), label="||e||")
    ax.set_title("load tracking error (m, rad)")
    ax.set_xlabel("t (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax = axes[0, 1]
    ef = np.asarray(data["F_I_des"]) - np.asarray(data["F_I"])
    ax.semilogy(t, np.maximum(np.linalg.norm(ef, axis=1), 1e-14), label="||e_f||")
    ax.set_title("internal-force error ||F_Id - F_I|| (N, N m)")
    ax.set_xlabel("t (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax = axes[1, 0]
    p_hat, p_true = np.asarray(data["P_o_hat"]), np.asarray(data["P_o_true"])
    ax.plot(t, p_hat[:, 0], label="load mass estimate (kg)")
    ax.plot(t, p_true[:, 0], "k--", label="true load mass (kg)")
    pr_hat, pr_true = np.asarray(data["P_r_hat"]), np.asarray(data["P_r_true"])
    rel = np.linalg.norm(pr_hat - pr_true, axis=1) / max(np.linalg.norm(pr_true), 1e-12)
    ax2 = ax.twinx()
    ax2.plot(t, rel, color="tab:red", alpha=0.7, label="robot parameter error (relative)")
    ax2.set_ylabel("relative robot parameter error", color="tab:red")
    ax.set_title("estimates against the truth")
    ax.set_xlabel("t (s)")
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(True, alpha=0.3)
    ax = axes[1, 1]
    if "V" in data:
        ax.plot(t, data["V"], label="V(t)")
        ax.plot(t, data["V_balance"], "--", label="V(t) + int rho^T K rho")
        ax.axhline(float(np.asarray(data["V"])[0]), color="k", lw=0.8, label="V(0)")
    ax.set_title("Lyapunov function and its balance (Theorem 1)")
    ax.set_xlabel("t (s)")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    ax = axes[2, 0]
    h = np.asarray(data["H"])
    ng = np.asarray(data["null_grad"])
    for i in range(h.shape[1]):
        ax.semilogy(t, np.maximum(ng[:, i], 1e-14), label=f"||P grad H|| robot {i}")
    ax.set_title("redundancy: ||P_J grad H_i|| (log), H_i (right)")
    ax2 = ax.twinx()
    for i in range(h.shape[1]):
        ax2.plot(t, h[:, i], "--", alpha=0.6)
    ax.set_xlabel("t (s)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax = axes[2, 1]
    ax.plot(t, np.asarray(data["tau"]), lw=0.8)
    ax.set_title("joint torques (N m, N)")
    ax.set_xlabel("t (s)")
    ax.grid(True, alpha=0.3)
    status = "complete" if summary.get("complete") else f"STOPPED: {summary.get('failure')}"
    fig.suptitle(f"{title}  ({status})", fontsize=13)
    fig.text(0.01, 0.005, _claims_text(summary), family="monospace", fontsize=8, va="bottom")
    fig.tight_layout(rect=(0, 0.07, 1, 0.97))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_animation(built, data: dict, path: Path, frames: int = 60) -> None:
    """Write ``animation.gif``: the robots (joint origins joined) and the load moving."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    system = built.system
    q = np.asarray(data["q"])
    x = np.asarray(data["x"])
    index = np.linspace(0, len(q) - 1, min(frames, len(q))).astype(int)
    datas = system.create_data()
    planar = not system.task.is_full

    def chains(k):
        out = []
        for robot, d, s in zip(system.robots, datas, system.slices, strict=True):
            pin.forwardKinematics(robot.model, d, q[k, s])
            pose = robot.grasp_pose(d, q[k, s])
            pts = [d.oMi[j].translation for j in range(1, robot.model.njoints)]
            out.append(np.array(pts + [pose.translation]))
        return out

    all_pts = np.concatenate([np.concatenate(chains(k)) for k in index[:: max(1, len(index) // 5)]])
    lo, hi = all_pts.min(axis=0) - 0.1, all_pts.max(axis=0) + 0.1
    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(111) if planar else fig.add_subplot(111, projection="3d")

    def draw(i):
        ax.cla()
        k = index[i]
        for pts in chains(k):
            if planar:
                ax.plot(pts[:, 0], pts[:, 1], "o-", lw=2)
            else:
                ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "o-", lw=2)
        if planar:
            ax.plot(x[k, 0], x[k, 1], "ks", ms=10)
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[1], hi[1])
            ax.set_aspect("equal")
        else:
            ax.scatter([x[k, 0]], [x[k, 1]], [x[k, 2]], c="k", marker="s", s=80)
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[1], hi[1])
            ax.set_zlim(lo[2], hi[2])
        ax.set_title(f"t = {data['t'][k]:.2f} s")

    anim = FuncAnimation(fig, draw, frames=len(index))
    anim.save(path, writer=PillowWriter(fps=15))
    plt.close(fig)
