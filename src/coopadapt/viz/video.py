"""Writing frames as an MP4 (H.264, imageio-ffmpeg's own ffmpeg) or a GIF (Pillow)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

__all__ = ["write_video", "VIDEO_FORMATS"]

VIDEO_FORMATS = ("mp4", "gif")


def write_video(frames: Iterable[np.ndarray], path: Path, fps: float) -> int:
    """Write ``frames`` (each (h, w, 3) uint8) to ``path`` (.mp4 or .gif); the frame count.

    MP4 goes through imageio-ffmpeg (which ships its ffmpeg binary) one frame at a time, so
    a long run does not hold every frame in memory; ``yuv420p`` so that every player reads
    it. A GIF is written by Pillow with one shared palette per frame.
    """
    path = Path(path)
    if path.suffix == ".mp4":
        import imageio_ffmpeg

        writer = None
        count = 0
        for frame in frames:
            if writer is None:
                height, width = frame.shape[:2]
                writer = imageio_ffmpeg.write_frames(
                    str(path),
                    (width, height),
                    fps=fps,
                    codec="libx264",
                    pix_fmt_out="yuv420p",
                    quality=7,
                    macro_block_size=2,
                    ffmpeg_log_level="error",
                )
                writer.send(None)
            writer.send(np.ascontiguousarray(frame))
            count += 1
        if writer is not None:
            writer.close()
        return count
    from PIL import Image

    images = [
        Image.fromarray(f).quantize(colors=128, method=Image.Quantize.MEDIANCUT) for f in frames
    ]
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=int(round(1000.0 / fps)),
        loop=0,
        optimize=True,
    )
    return len(images)
