"""``report.png``: one page a paper or a talk can use, from a run's data and summary."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from coopadapt.report import panels
from coopadapt.report.figure1 import figure1_panel, is_figure1
from coopadapt.report.labels import claim_lines, fault_names, torque_limits

__all__ = ["write_report"]

_STATUS_COLOURS = {"holds": "darkgreen", "fails": "firebrick"}


def _title(title: str, summary: dict, scenario) -> str:
    status = "complete" if summary.get("complete") else f"STOPPED: {summary.get('failure')}"
    lines = [f"{title}  ({status})"]
    faults = fault_names(scenario) if scenario is not None else []
    if faults:
        lines.append("fault: " + "; ".join(faults))
    return "\n".join(lines)


def write_report(
    data: dict,
    summary: dict,
    path: str | Path,
    title: str = "",
    *,
    scenario=None,
    robots=None,
) -> None:
    """Write the one-page report of a run to ``path`` (PNG).

    ``scenario`` and ``robots`` (the run's, as built) add what the file alone does not
    hold: the faults for the title, the torque limits, and the paper's Figure 1 for PPP
    robots. Without them the page still shows every recorded quantity.
    """
    limits = torque_limits(scenario, robots) if scenario is not None and robots else None
    run = panels.run_data(data, limits)
    colours = run.colours
    figure1 = scenario is not None and robots is not None and is_figure1(scenario)
    k = len(run.n_i)
    torque_rows = (k + 1) // 2
    rows = 3 + torque_rows + (1 if figure1 else 0)
    claims = claim_lines(summary)
    ratios = [1.0] * (rows - 1) + [1.8 if figure1 else 1.0]
    fig = Figure(figsize=(13, 3.1 * sum(ratios) + 0.25 * len(claims) + 0.8))  # no pyplot:
    # a notebook's backend is left as it is
    grid = fig.add_gridspec(rows, 2, height_ratios=ratios)
    for n, panel in enumerate(panels.PANELS.values()):
        panel(fig.add_subplot(grid[n // 2, n % 2]), run)
    for i in range(k):
        panels.torque_panel(fig.add_subplot(grid[3 + i // 2, i % 2]), run, i)
    if figure1:
        for i in range(min(k, 2)):
            ax = fig.add_subplot(grid[rows - 1, i], projection="3d")
            figure1_panel(ax, scenario, list(robots), data, colours, i)
    fig.suptitle(
        _title(title, summary, scenario), fontsize=13, y=1.0 - 0.1 / fig.get_figheight(), va="top"
    )
    bottom = (0.25 * len(claims) + 0.3) / fig.get_figheight()
    for n, (status, line) in enumerate(claims):
        fig.text(
            0.01,
            bottom - (n + 1) * 0.22 / fig.get_figheight(),
            line,
            family="monospace",
            fontsize=8,
            color=_STATUS_COLOURS.get(status, "dimgray"),
        )
    title_lines = _title(title, summary, scenario).count("\n") + 1
    height = fig.get_figheight()  # inches: the margins below are inches too
    fig.subplots_adjust(
        left=0.06,
        right=0.98,
        top=1.0 - (0.45 + 0.25 * title_lines) / height,
        bottom=bottom + 0.55 / height,
        hspace=0.45,
        wspace=0.2,
    )
    fig.savefig(path, dpi=80)
