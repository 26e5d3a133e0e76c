"""The sweep's summary.png: a metric against the first numeric axis."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from coopadapt.results.folder import write_atomic

__all__ = ["write_summary_plot"]


def write_summary_plot(out_dir: Path, spec: dict, rows: list[dict]) -> Path | None:
    """A metric against the first numeric axis, one line per value of the second axis.

    Cases that failed are marked with a cross; with no finished case (every one failed),
    or no numeric axis, there is nothing to draw and no summary.png (None).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    frame = pd.DataFrame(rows)
    metric = spec["metrics"][0]
    if frame.empty or metric not in frame or not frame[metric].notna().any():
        (Path(out_dir) / "summary.png").unlink(missing_ok=True)  # none from an earlier run
        return None
    frame[metric] = pd.to_numeric(frame[metric], errors="coerce")
    axes = [f"param:{a['key']}" for a in spec["axes"]]
    numeric = [a for a in axes if a in frame and pd.api.types.is_numeric_dtype(frame[a])]
    if not numeric:
        (Path(out_dir) / "summary.png").unlink(missing_ok=True)
        return None
    x = numeric[0]
    group = next((a for a in axes if a != x and a in frame), None)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    groups = [(None, frame)] if group is None else list(frame.groupby(group))
    for label, part in groups:
        part = part.sort_values(x)
        ok = part["status"] == "ok"
        line = ax.plot(
            part[x][ok],
            part[metric][ok],
            "o-",
            label=f"{group.removeprefix('param:')} = {label}" if group else metric,
        )[0]
        bad = part[~ok]
        if not bad.empty:
            ax.plot(
                bad[x],
                np.full(len(bad), np.nanmax(frame[metric])),
                "x",
                color=line.get_color(),
                ms=10,
                label=f"failed ({label})",
            )
    ax.set_xlabel(x.removeprefix("param:"))
    ax.set_ylabel(metric)
    if (frame[metric].dropna() > 0).all():
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(spec.get("name", "sweep"))
    fig.tight_layout()
    path = write_atomic(Path(out_dir) / "summary.png", lambda tmp: fig.savefig(tmp, dpi=100))
    plt.close(fig)
    return path
