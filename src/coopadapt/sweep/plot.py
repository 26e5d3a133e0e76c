"""The sweep's summary.png: a metric against the first numeric axis."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass

from coopadapt.sweep.store import collect

__all__ = ["write_summary_plot"]


def write_summary_plot(out_dir: Path, spec: dict) -> Path | None:
    """A metric against the first numeric axis, one line per value of the second axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    frame = pd.DataFrame(collect(out_dir))
    if frame.empty:
        return None
    axes = [f"param:{a['key']}" for a in spec["axes"]]
    numeric = [a for a in axes if pd.api.types.is_numeric_dtype(frame[a])]
    if not numeric:
        return None
    x = numeric[0]
    group = next((a for a in axes if a != x), None)
    metric = spec["metrics"][0]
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
                np.full(
                    len(bad),
                    np.nanmax(frame[metric].astype(float)) if frame[metric].notna().any() else 1.0,
                ),
                "x",
                color=line.get_color(),
                ms=10,
                label=f"failed ({label})",
            )
    ax.set_xlabel(x.removeprefix("param:"))
    ax.set_ylabel(metric)
    if (frame[metric].dropna().astype(float) > 0).all():
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(spec.get("name", "sweep"))
    fig.tight_layout()
    path = Path(out_dir) / "summary.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
