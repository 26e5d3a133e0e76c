"""``coopadapt view``: a results folder in the browser (viser), served on 127.0.0.1."""

from __future__ import annotations

import logging

import click

from coopadapt.cli.common import logging_options

_log = logging.getLogger("coopadapt.cli")

__all__ = ["view"]


@click.command()
@click.argument("folder", type=click.Path(file_okay=False))
@click.option(
    "--port",
    type=click.IntRange(1024, 65535),
    default=8080,
    show_default=True,
    help="port on 127.0.0.1",
)
@click.option(
    "--fps",
    type=click.FloatRange(min=1.0, max=60.0),
    default=20.0,
    show_default=True,
    help="playback frames per second",
)
@logging_options
def view(folder: str, port: int, fps: float) -> None:
    """Open the run in FOLDER in the browser: meshes, time slider, play, frames, wrenches.

    The page is served on http://127.0.0.1:PORT/ only (use an SSH tunnel from elsewhere);
    Ctrl-C stops the server.
    """
    from coopadapt.viz.scene import RunScene
    from coopadapt.viz.viewer import RunViewer

    viewer = RunViewer(RunScene.from_folder(folder), port=port, fps=fps)
    _log.info("viewing %s at %s (Ctrl-C stops)", folder, viewer.url)
    try:
        viewer.play_forever()
    except KeyboardInterrupt:  # the way to stop it: not an interruption of work
        from coopadapt.interrupts import handled

        handled()
        _log.info("viewer stopped")
    finally:
        viewer.stop()
