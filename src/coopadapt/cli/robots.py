"""``coopadapt robots``: the built-in robot models."""

from __future__ import annotations

import click

__all__ = ["robots"]


@click.command()
def robots() -> None:
    """List the built-in robot models."""
    from coopadapt.model.library import BUILTIN_ROBOTS

    width = max(len(n) for n in BUILTIN_ROBOTS)
    for name, text in BUILTIN_ROBOTS.items():
        click.echo(f"{name:<{width}}  {text}")
