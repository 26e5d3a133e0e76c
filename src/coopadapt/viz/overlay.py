"""Text on a rendered frame: the title, the time and a legend, drawn with Pillow."""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["annotate"]


@functools.lru_cache(maxsize=8)
def _font(size: int):
    from matplotlib import font_manager
    from PIL import ImageFont

    try:
        return ImageFont.truetype(font_manager.findfont("DejaVu Sans"), size)
    except OSError:
        return ImageFont.load_default()


def annotate(
    frame: np.ndarray,
    title: str,
    time_s: float,
    legend: list[tuple[tuple[float, float, float], str]],
    note: str = "",
) -> np.ndarray:
    """``frame`` (h, w, 3) with a title, the time, a legend and an optional note.

    The title is at the top left, ``t = ... s`` at the top right, the legend (a colour
    swatch and a label an entry) at the bottom left, the note at the bottom right.
    """
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image, "RGBA")
    height, width = frame.shape[:2]
    size = max(10, height // 32)
    font, small = _font(size), _font(max(9, int(size * 0.85)))
    pad = size // 2
    draw.text((pad, pad), title, fill=(20, 20, 20), font=font)
    stamp = f"t = {time_s:5.2f} s"
    draw.text((width - pad, pad), stamp, fill=(20, 20, 20), font=font, anchor="ra")
    line = int(size * 1.35)
    top = height - pad - line * len(legend)
    box_w = max(draw.textlength(label, font=small) for _, label in legend) + 2.6 * size
    draw.rectangle(
        (pad // 2, top - pad // 2, pad + box_w, height - pad // 2), fill=(255, 255, 255, 200)
    )
    for n, (colour, label) in enumerate(legend):
        y = top + n * line
        rgb = tuple(int(255 * c) for c in colour[:3])
        draw.rectangle((pad, y + 2, pad + size, y + size - 2), fill=rgb)
        draw.text((pad + 1.5 * size, y), label, fill=(20, 20, 20), font=small)
    if note:
        draw.text((width - pad, height - pad), note, fill=(150, 20, 20), font=small, anchor="rd")
    return np.asarray(image)
