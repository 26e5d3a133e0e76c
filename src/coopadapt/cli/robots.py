"""``coopadapt robots [MODEL]``: the built-in robots, or what coopadapt makes of one model."""

from __future__ import annotations

import click

from coopadapt.cli.common import logging_options

__all__ = ["robots"]


def _locks(values: tuple[str, ...]) -> list[str] | dict[str, float | None] | None:
    """``--lock NAME`` (at zero) or ``--lock NAME=VALUE`` (rad or m), repeated."""
    table: dict[str, float] = {}
    plain: list[str] = []
    for text in values:
        name, sep, value = text.partition("=")
        if not sep:
            plain.append(name)
            continue
        try:
            table[name] = float(value)
        except ValueError:
            raise click.BadParameter(
                f"{text!r}: expected NAME or NAME=NUMBER", param_hint="--lock"
            ) from None
    if table and plain:  # None: the default lock position
        table.update(dict.fromkeys(plain))
    return table or plain


@click.command()
@click.argument("model", required=False)
@click.option("--root", help="chain root frame (with --tip): the arm inside a bigger URDF")
@click.option("--tip", help="chain tip frame (with --root)")
@click.option("--lock", "locks", multiple=True, metavar="JOINT[=VALUE]", help="lock a joint")
@click.option("--grasp-frame", help="the frame the load would be held by")
@logging_options
def robots(
    model: str | None,
    root: str | None,
    tip: str | None,
    locks: tuple[str, ...],
    grasp_frame: str | None,
) -> None:
    """List the built-in robots, or inspect MODEL as coopadapt would load it.

    MODEL is a built-in name, a URDF path, or erd:PATH inside example-robot-data's robots
    folder (for example erd:ur_description/urdf/ur5_robot.urdf). The inspection shows the
    joints that would move (types, limits), the locked ones, the candidate grasp frames
    (likeliest first), the masses, the degree of redundancy for the spatial and the planar
    task, and what would be refused and why.
    """
    from coopadapt.model.library import BUILTIN_ROBOTS

    if model is None:
        if root or tip or locks or grasp_frame:
            raise click.UsageError("--root, --tip, --lock and --grasp-frame need a MODEL")
        width = max(len(n) for n in BUILTIN_ROBOTS)
        for name, text in BUILTIN_ROBOTS.items():
            click.echo(f"{name:<{width}}  {text}")
        click.echo("any URDF: coopadapt robots FILE.urdf (or erd:PATH in example-robot-data)")
        return
    if (root is None) != (tip is None):
        raise click.UsageError("give --root and --tip together")
    if (root or locks) and not model.endswith(".urdf"):
        raise click.UsageError("--root, --tip and --lock apply to a URDF, not a built-in robot")
    from coopadapt.model.inspect import inspect_robot

    report = inspect_robot(
        model,
        chain=None if root is None else (root, tip),
        locked_joints=_locks(locks) if locks else None,
        grasp_frame=grasp_frame,
    )
    for line in report.lines():
        click.echo(line)
