"""``coopadapt render``: draw the animation (and the report) of an existing results folder."""

from __future__ import annotations

import click

from coopadapt.cli.common import logging_options

__all__ = ["render"]


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError as err:
        raise click.BadParameter(f"{text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from err
    return width, height


@click.command()
@click.argument("folder", type=click.Path(file_okay=False))
@click.option(
    "--fps",
    type=click.FloatRange(min=0.1, max=120.0),
    default=20.0,
    show_default=True,
    help="frames per second of simulated time",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["mp4", "gif"]),
    default="mp4",
    show_default=True,
    help="animation.mp4 (H.264) or animation.gif",
)
@click.option("--size", default="640x480", show_default=True, help="WIDTHxHEIGHT in pixels")
@click.option("--forces", is_flag=True, default=False, help="draw the internal-force arrows")
@click.option("--report", is_flag=True, default=False, help="also redraw report.png")
@logging_options
def render(folder: str, fps: float, fmt: str, size: str, forces: bool, report: bool) -> None:
    """Render FOLDER (a results folder of `coopadapt run`) as FOLDER/animation.mp4 or .gif."""
    from coopadapt.report import render_folder

    for path in render_folder(
        folder,
        report=report,
        animate=True,
        animation_format=fmt,
        fps=fps,
        size=_size(size),
        forces=forces,
    ):
        click.echo(f"wrote {path}")
