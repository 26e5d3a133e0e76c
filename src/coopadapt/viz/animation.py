"""``animation.mp4`` / ``animation.gif``: a run drawn frame by frame and encoded.

MuJoCo renders the robots' meshes offscreen (:mod:`coopadapt.viz.render`); where no OpenGL
backend works, :mod:`coopadapt.viz.fallback` draws a simpler, labelled matplotlib picture
and one notice says so. One frame every ``1/fps`` s of simulated time.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coopadapt.errors import ParameterError
from coopadapt.viz.fallback import FallbackRenderer
from coopadapt.viz.overlay import annotate, legend_height
from coopadapt.viz.render import RenderUnavailable, open_renderer
from coopadapt.viz.scene import (
    ACTUAL_COLOUR,
    DESIRED_COLOUR,
    FORCE_COLOUR,
    LOAD_COLOUR,
    RunScene,
    frame_samples,
)
from coopadapt.viz.video import VIDEO_FORMATS, write_video

__all__ = ["write_animation", "render_still", "AnimationInfo", "DEFAULT_FPS", "DEFAULT_SIZE"]

_log = logging.getLogger("coopadapt.viz.animation")

DEFAULT_FPS = 20.0
DEFAULT_SIZE = (640, 480)


@dataclass(frozen=True)
class AnimationInfo:
    """What :func:`write_animation` wrote: the file, frame count, renderer and seconds."""

    path: Path
    frames: int
    renderer: str
    seconds: float


def _legend(scene: RunScene, forces: bool) -> list:
    entries = [
        (colour, name if name == model else f"{name}: {model}")
        for colour, name, model in zip(scene.colours, scene.names, scene.models, strict=True)
    ]
    load = scene.load
    dims = (
        " x ".join(f"{2 * s:.3g}" for s in load.size)
        if load.kind == "box"
        else (f"r {load.size[0]:.3g}, l {2 * load.size[1]:.3g}")
    )
    entries.append((LOAD_COLOUR, f"load ({load.kind} {dims} m)"))
    entries.append((DESIRED_COLOUR, "desired load path"))
    entries.append((ACTUAL_COLOUR, "actual load path"))
    if forces:
        peak = scene.force_scale(1.0)
        entries.append(
            (
                FORCE_COLOUR,
                f"internal force (longest = {1 / peak:.3g} N)" if peak else "internal force (zero)",
            )
        )
    return entries


def _open(scene: RunScene, width: int, height: int, forces: bool):
    """The MuJoCo renderer, or the labelled fallback drawing with one notice."""
    try:
        return open_renderer(scene, width, height, forces)
    except RenderUnavailable as err:
        _log.info("%s; drew a simplified matplotlib animation instead", err)
        return FallbackRenderer(scene, width, height, forces)


def render_still(
    scene: RunScene, time_s: float, size: tuple[int, int] = DEFAULT_SIZE, forces: bool = False
):
    """One annotated frame (h, w, 3) uint8 at the sample nearest ``time_s`` (s): a still."""
    legend = _legend(scene, forces)
    width, height = int(size[0]), int(size[1])
    renderer = _open(scene, width, height - legend_height(height, len(legend)), forces)
    k = int(np.argmin(np.abs(scene.t - time_s)))
    try:
        return annotate(renderer.frame(k), scene.title, scene.t[k], legend, height)
    finally:
        renderer.close()


def write_animation(
    scene: RunScene,
    path: str | Path,
    *,
    fps: float = DEFAULT_FPS,
    size: tuple[int, int] = DEFAULT_SIZE,
    forces: bool = False,
    max_frames: int | None = None,
) -> AnimationInfo:
    """Render ``scene`` to ``path`` (``.mp4`` or ``.gif``) at ``fps`` frames per second.

    ``size`` is (width, height) in pixels, rounded up to even numbers (H.264 needs them);
    ``max_frames`` keeps only the first frames (for quick looks and tests).
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".")
    if fmt not in VIDEO_FORMATS:
        raise ParameterError("animation file suffix", path.suffix, "'.mp4' or '.gif'")
    if not fps > 0.0:
        raise ParameterError("frame rate (fps)", fps, "a positive number of frames per second")
    width, height = (int(size[0]) + 1) // 2 * 2, (int(size[1]) + 1) // 2 * 2
    if width < 64 or height < 64:
        raise ParameterError("animation size", size, "at least 64 x 64 pixels")
    start = time.perf_counter()
    index, times = frame_samples(scene.t, fps)
    if max_frames is not None:
        index, times = index[:max_frames], times[:max_frames]
    legend = _legend(scene, forces)
    strip = legend_height(height, len(legend))
    strip += strip % 2  # the picture's height stays even
    renderer = _open(scene, width, height - strip, forces)
    try:
        frames = (
            annotate(renderer.frame(k), scene.title, t, legend, height)
            for k, t in zip(index, times, strict=True)
        )
        count = write_video(frames, path, fps)
    finally:
        renderer.close()
    return AnimationInfo(path, count, renderer.backend, time.perf_counter() - start)
