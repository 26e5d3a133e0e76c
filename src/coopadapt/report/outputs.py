"""The pictures a results folder gets, written by one function each way in.

:func:`write_run_pictures` is what :func:`coopadapt.simulate` calls after a run (the
report and, on request, the animation); :func:`render_folder` draws them again for an
existing results folder (``coopadapt render``), rebuilding the robots from its
``scenario.toml`` and reading ``trajectory.h5``.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

from coopadapt.errors import CoopAdaptError

__all__ = ["write_run_pictures", "render_folder", "ANIMATION_NAME"]

_log = logging.getLogger("coopadapt.report")

ANIMATION_NAME = "animation"  # animation.mp4 or animation.gif


def write_run_pictures(
    out_dir: str | Path,
    built,
    data: dict,
    summary: dict,
    *,
    report: bool = True,
    animate: bool = False,
    animation_format: str = "mp4",
    fps: float | None = None,
    size: tuple[int, int] | None = None,
    forces: bool = False,
) -> list[Path]:
    """Write ``report.png`` and/or ``animation.<format>`` into ``out_dir``; the paths written.

    ``built`` is the run's :class:`coopadapt.scenario.Built` (its scenario and robots).
    """
    from coopadapt.report.page import write_report

    out_dir = Path(out_dir)
    written = []
    scenario, robots = built.scenario, list(built.system.robots)
    if report:
        path = out_dir / "report.png"
        write_report(data, summary, path, title=scenario.name, scenario=scenario, robots=robots)
        written.append(path)
    if animate:
        from coopadapt.viz import RunScene, write_animation
        from coopadapt.viz.animation import DEFAULT_FPS, DEFAULT_SIZE

        scene = RunScene.from_run(scenario, robots, data)
        path = out_dir / f"{ANIMATION_NAME}.{animation_format}"
        info = write_animation(
            scene, path, fps=fps or DEFAULT_FPS, size=size or DEFAULT_SIZE, forces=forces
        )
        _log.info(
            "wrote %s: %d frames, %s renderer, %.1f s",
            path.name,
            info.frames,
            info.renderer,
            info.seconds,
        )
        written.append(path)
    return written


def render_folder(
    folder: str | Path,
    *,
    report: bool = False,
    animate: bool = True,
    animation_format: str = "mp4",
    fps: float | None = None,
    size: tuple[int, int] | None = None,
    forces: bool = False,
) -> list[Path]:
    """Draw the pictures of an existing results folder again (see :func:`write_run_pictures`)."""
    from coopadapt.results import read_trajectory
    from coopadapt.scenario import build, load_scenario

    folder = Path(folder)
    for name in ("scenario.toml", "trajectory.h5"):
        if not (folder / name).is_file():
            raise CoopAdaptError(
                f"{str(folder)!r} has no {name}; give a results folder of coopadapt run"
            )
    scenario = load_scenario(folder / "scenario.toml")
    data = read_trajectory(folder / "trajectory.h5")
    summary_file = folder / "summary.json"
    summary = json.loads(summary_file.read_text()) if summary_file.is_file() else {}
    return write_run_pictures(
        folder,
        build(scenario),
        data,
        summary,
        report=report,
        animate=animate,
        animation_format=animation_format,
        fps=fps,
        size=size,
        forces=forces,
    )
