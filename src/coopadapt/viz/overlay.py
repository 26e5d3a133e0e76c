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


def _metrics(height: int) -> tuple[int, int, int]:
    """Font size, line height and padding (pixels) for a picture ``height`` pixels tall."""
    size = max(10, height // 32)
    return size, int(size * 1.35), size // 2


def legend_height(height: int, entries: int) -> int:
    """Pixels of the legend strip under a picture of total ``height``: two entries a row."""
    _, line, pad = _metrics(height)
    return 2 * pad + line * ((entries + 1) // 2)


def annotate(
    frame: np.ndarray,
    title: str,
    time_s: float,
    legend: list[tuple[tuple[float, float, float], str]],
    total: int,
) -> np.ndarray:
    """The rendered ``frame`` (h, w, 3) with a title, the time and a legend strip below.

    The title is at the top left, ``t = ... s`` at the top right; the legend (a colour
    swatch and a label an entry, two a row) fills a white strip under the picture, so it
    never hides the scene. The result is ``total``
    pixels tall: render the frame ``total - legend_height(total, len(legend))`` tall.
    """
    from PIL import Image, ImageDraw

    height, width = frame.shape[:2]
    image = Image.new("RGB", (width, total), (255, 255, 255))
    image.paste(Image.fromarray(frame), (0, 0))
    draw = ImageDraw.Draw(image, "RGBA")
    size, line, pad = _metrics(total)
    font, small = _font(size), _font(max(9, int(size * 0.85)))
    draw.text((pad, pad), title, fill=(20, 20, 20), font=font)
    stamp = f"t = {time_s:5.2f} s"
    draw.text((width - pad, pad), stamp, fill=(20, 20, 20), font=font, anchor="ra")
    column = width // 2
    for n, (colour, label) in enumerate(legend):
        x, y = pad + (n % 2) * column, height + pad + (n // 2) * line
        rgb = tuple(int(255 * c) for c in colour[:3])
        draw.rectangle((x, y + 2, x + size, y + size - 2), fill=rgb)
        draw.text((x + 1.5 * size, y), label, fill=(20, 20, 20), font=small)
    return np.asarray(image)
